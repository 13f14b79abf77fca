// Measurement.cc: the benchmarks' and -compare's shared measurement harness.
#include <bccvdb/analysis/Measurement.h>

#include <malloc.h>

#include <algorithm>
#include <cstdarg>
#include <cstdlib>
#include <cstring>
#include <fstream>

namespace bccvdb {

double secondsSince(MeasureClock::time_point t0)
{
    return std::chrono::duration<double>(MeasureClock::now() - t0).count();
}

double median(std::vector<double> v)
{
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double medianSeconds(int runs, const std::function<void()>& fn)
{
    fn(); // warm-up: caches, page faults of the allocator's first use, TBB's threads
    std::vector<double> t;
    for (int r = 0; r < runs; ++r) {
        const auto t0 = MeasureClock::now();
        fn();
        t.push_back(secondsSince(t0));
    }
    return median(t);
}

long long procStatusKiB(const char* field)
{
    std::ifstream in("/proc/self/status");
    std::string line;
    const size_t len = std::strlen(field);
    while (std::getline(in, line)) {
        if (line.compare(0, len, field) == 0) return std::atoll(line.c_str() + len + 1);
    }
    return -1;
}

double peakResidentGrowthMiB(const std::function<void()>& fn)
{
    malloc_trim(0);
    bool reset = false;
    {
        std::ofstream f("/proc/self/clear_refs");
        if (f) {
            f << "5"; // reset the peak resident set size (VmHWM) to the current size
            f.close();
            reset = bool(f);
        }
    }
    const long long before = procStatusKiB("VmRSS:");
    fn();
    const long long peak = procStatusKiB("VmHWM:");
    return reset && before >= 0 && peak >= 0 ? double(peak - before) / 1024.0 : -1.0;
}

std::uint64_t meshBytes(const PolygonMesh& m)
{
    return m.points.size() * sizeof(openvdb::Vec3s) + m.triangles.size() * sizeof(openvdb::Vec3I) +
           m.quads.size() * sizeof(openvdb::Vec4I);
}

std::string TextTable::str() const
{
    std::vector<size_t> width(mHeader.size(), 0);
    auto measure = [&](const std::vector<std::string>& row) {
        if (row.size() > width.size()) width.resize(row.size(), 0);
        for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    };
    measure(mHeader);
    for (const auto& r : mRows) measure(r);
    std::string out;
    auto line = [&](const std::vector<std::string>& row) {
        for (size_t c = 0; c < width.size(); ++c) {
            const std::string cell = c < row.size() ? row[c] : std::string();
            const std::string pad(width[c] - cell.size(), ' ');
            if (c > 0) out += "  ";
            out += c == 0 ? cell + pad : pad + cell;
        }
        while (!out.empty() && out.back() == ' ') out.pop_back();
        out += '\n';
    };
    line(mHeader);
    for (const auto& r : mRows) line(r);
    return out;
}

std::string TextTable::cell(const char* format, ...)
{
    char buf[256];
    va_list args;
    va_start(args, format);
    std::vsnprintf(buf, sizeof buf, format, args);
    va_end(args);
    return buf;
}

} // namespace bccvdb

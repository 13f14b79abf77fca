// resample_timing.cc: wall time, CPU time and peak memory of Cartesian ↔ BCC resampling of a
// dense N³ volume (default 256³ → 181×181×362, the paper's Skull and Vessels), per filter.
//
// usage: resample_timing [N] [filter...]     filters: kaiser linear nearest (default: all)
//
// The input is 8-bit Marschner–Lobb (integers 0…255 stored as float, like the paper's data);
// building it is not timed. Peak RSS is the process's high-water mark (getrusage), so it
// includes the input and every earlier run: read the increase over the line before.
#include <bccvdb/resample/Resample.h>
#include <bccvdb/core/Synthetic.h>

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

struct Clock {
    std::chrono::steady_clock::time_point wall = std::chrono::steady_clock::now();
    double cpu = cpuSeconds();

    static double cpuSeconds()
    {
        rusage u{};
        getrusage(RUSAGE_SELF, &u);
        return double(u.ru_utime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec) +
               double(u.ru_stime.tv_sec) + 1e-6 * double(u.ru_stime.tv_usec);
    }
    double wallSince() const
    {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
    }
    double cpuSince() const { return cpuSeconds() - cpu; }
};

double peakRssMiB()
{
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0; // kilobytes on Linux
}

bccvdb::ResampleFilter parseFilter(const char* s)
{
    bccvdb::ResampleFilter f;
    if (bccvdb::parseResampleFilter(s, f)) return f;
    std::fprintf(stderr, "unknown filter '%s' (%s)\n", s, bccvdb::resampleFilterNames().c_str());
    std::exit(2);
}

const char* filterName(bccvdb::ResampleFilter f)
{
    return bccvdb::resampleFilterName(f);
}

} // namespace

int main(int argc, char** argv)
{
    openvdb::initialize();
    const int n = argc > 1 ? std::atoi(argv[1]) : 256;
    std::vector<bccvdb::ResampleFilter> filters;
    for (int i = 2; i < argc; ++i)
        filters.push_back(parseFilter(argv[i]));
    if (filters.empty()) {
        filters = {bccvdb::ResampleFilter::Kaiser, bccvdb::ResampleFilter::Linear,
            bccvdb::ResampleFilter::Nearest};
    }

    Clock build;
    const openvdb::FloatGrid::Ptr input = bccvdb::createCartesianMarschnerLobb(n, true);
    std::printf("input     %d^3 dense, %llu voxels, %.1f MiB; built in %.2f s; peak RSS %.0f MiB\n",
        n, static_cast<unsigned long long>(input->activeVoxelCount()),
        double(input->memUsage()) / (1 << 20), build.wallSince(), peakRssMiB());

    for (bccvdb::ResampleFilter f : filters) {
        bccvdb::ResampleOptions options;
        options.filter = f;
        Clock toBcc;
        const bccvdb::BccFloatGrid bcc = bccvdb::resampleToBcc(*input, options);
        const double wall = toBcc.wallSince(), cpu = toBcc.cpuSince();
        const openvdb::Coord pdim = bcc.activeIndexBBox(bccvdb::Lattice::Primary).dim();
        const openvdb::Coord sdim = bcc.activeIndexBBox(bccvdb::Lattice::Secondary).dim();
        std::printf("%-8s  Cartesian->BCC  %dx%dx%d (primary %dx%dx%d + secondary %dx%dx%d), "
                    "%llu samples, %.1f MiB: wall %.2f s, cpu %.2f s; peak RSS %.0f MiB\n",
            filterName(f), pdim.x(), pdim.y(), pdim.z() + sdim.z(), pdim.x(), pdim.y(), pdim.z(),
            sdim.x(), sdim.y(), sdim.z(), static_cast<unsigned long long>(bcc.activeSampleCount()),
            double(bcc.memUsage()) / (1 << 20), wall, cpu, peakRssMiB());

        Clock toCart;
        const openvdb::FloatGrid::Ptr back = bccvdb::resampleToCartesian(bcc, options);
        const double wall2 = toCart.wallSince(), cpu2 = toCart.cpuSince();
        const openvdb::Coord cdim = back->evalActiveVoxelBoundingBox().dim();
        std::printf("%-8s  BCC->Cartesian  %dx%dx%d, %llu voxels: wall %.2f s, cpu %.2f s; "
                    "peak RSS %.0f MiB\n",
            filterName(f), cdim.x(), cdim.y(), cdim.z(),
            static_cast<unsigned long long>(back->activeVoxelCount()), wall2, cpu2, peakRssMiB());
    }
    return 0;
}

// sweep_bench.cc: what the one-pass isovalue sweep costs against one single-isovalue extraction
// of the same volume (issue 4's target: a sweep costs at most 3× one mmh extraction).
//
// usage: sweep_bench [data folder] [runs]      (defaults: ../shared/data beside the checkout, 5)
//
// Volumes as in `vdb_bcc -paper`: Marschner–Lobb sampled independently on both lattices (8-bit,
// 40³ and 28×28×56) and every .raw volume in the data folder, Kaiser-resampled to BCC. Per
// volume and method it prints the median wall time of the sweep over 0.5, 1.5, …, 254.5 and of
// one extraction at each of three isovalues (the quartiles of the isovalues that have a
// surface), then the ratio sweep / extraction. Every figure is the median of `runs` runs after a
// warm-up, all in this process, at the default thread count; the ratios are what to read.
#include <bccvdb/analysis/Measurement.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/io/RawIO.h>
#include <bccvdb/resample/Resample.h>
#include <bccvdb/extract/Sweep.h>
#include <bccvdb/core/Synthetic.h>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace bccvdb;

namespace {

struct Volume {
    std::string name;
    openvdb::FloatGrid::Ptr cartesian;
    BccFloatGrid bcc;
};

/// The three quartile isovalues among those where `counts` has triangles.
std::vector<double> quartileIsovalues(const SweepCounts& counts)
{
    std::vector<double> withSurface;
    for (size_t k = 0; k < counts.isovalues.size(); ++k) {
        if (counts.triangles[k] > 0) withSurface.push_back(counts.isovalues[k]);
    }
    if (withSurface.empty()) return {};
    const size_t n = withSurface.size();
    return {withSurface[n / 4], withSurface[n / 2], withSurface[(3 * n) / 4]};
}

void benchVolume(const Volume& v, int runs, std::vector<double>& mmhRatios, std::vector<double>& allRatios,
    std::vector<double>& meshEverySpeedups)
{
    const std::vector<double> isos = byteIsovalues();
    const SweepCounts mmhCounts = sweepIsovalues(v.bcc, Method::MMH, isos);
    const std::vector<double> probe = quartileIsovalues(mmhCounts);
    if (probe.empty()) {
        std::printf("%-8s no isovalue in 0.5…254.5 has a surface; skipped\n", v.name.c_str());
        return;
    }
    // One mmh extraction at each probe isovalue: the unit the target is measured in.
    std::vector<double> mmhExtract;
    for (double iso : probe) {
        mmhExtract.push_back(1e3 * medianSeconds(runs, [&] { (void)extractIsosurface(v.bcc, iso, Method::MMH); }));
    }
    const double unit = median(mmhExtract);
    double allSweeps = 0.0;
    for (Method m : {Method::MC, Method::MT, Method::MMO, Method::MMH, Method::MO}) {
        const bool cart = m == Method::MC;
        const double sweep = 1e3 * medianSeconds(runs, [&] {
            if (cart) (void)sweepIsovaluesCartesian(*v.cartesian, isos);
            else (void)sweepIsovalues(v.bcc, m, isos);
        });
        std::vector<double> extract;
        for (double iso : probe) {
            extract.push_back(1e3 * medianSeconds(runs, [&] {
                if (cart) (void)marchingCubes(*v.cartesian, iso);
                else (void)extractIsosurface(v.bcc, iso, m);
            }));
        }
        const double own = median(extract);
        allSweeps += sweep;
        std::printf("%-8s %-4s %10.1f %10.1f %10.1f %10.1f %9.2f %9.2f\n", v.name.c_str(), methodName(m),
            sweep, extract[0], extract[1], extract[2], sweep / own, sweep / unit);
        if (m == Method::MMH) mmhRatios.push_back(sweep / unit);
    }
    allRatios.push_back(allSweeps / unit);
    // What the sweep replaces: one mmh extraction at every isovalue (timed once each).
    double perIsovalue = 0.0;
    for (double iso : isos) {
        const auto t0 = std::chrono::steady_clock::now();
        (void)extractIsosurface(v.bcc, iso, Method::MMH);
        perIsovalue += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    }
    const double mmhSweep = mmhRatios.back() * unit;
    std::printf("%-8s mmh extracted at all %zu isovalues: %.1f ms, %.1f× the mmh sweep\n", v.name.c_str(),
        isos.size(), perIsovalue, perIsovalue / mmhSweep);
    meshEverySpeedups.push_back(perIsovalue / mmhSweep);
    std::printf("%-8s all  %10.1f %43s %9.2f   (the whole -paper sweep of this volume, one convention)\n",
        v.name.c_str(), allSweeps, "", allSweeps / unit);
}

} // namespace

int main(int argc, char** argv)
{
    openvdb::initialize();
    const fs::path data = argc > 1 ? fs::path(argv[1]) : fs::path(BCCVDB_SHARED_DATA_DIR);
    const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;

    std::vector<Volume> volumes;
    volumes.push_back({"mlobb", createCartesianMarschnerLobb(40, true), createBccMarschnerLobb(28, true)});
    std::vector<fs::path> raws;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(data, ec)) {
        if (e.path().extension() == ".raw" && rawFormatFromFileName(e.path().string())) raws.push_back(e.path());
    }
    if (ec) std::fprintf(stderr, "sweep_bench: note: %s: %s; Marschner–Lobb only\n", data.c_str(), ec.message().c_str());
    std::sort(raws.begin(), raws.end());
    for (const fs::path& p : raws) {
        const auto fmt = rawFormatFromFileName(p.string());
        Volume v;
        const std::string stem = p.stem().string();
        v.name = stem.substr(0, stem.find('_'));
        v.cartesian = readRawCartesian(p.string(), fmt->dims, fmt->type);
        ResampleOptions opt;
        opt.integerValues = IntegerValues::Yes;
        v.bcc = resampleToBcc(*v.cartesian, opt);
        volumes.push_back(std::move(v));
    }

    std::printf("sweep over the 255 isovalues 0.5…254.5 against single-isovalue extractions (ms, median of %d "
                "runs after a warm-up)\n",
        runs);
    std::printf("extraction isovalues: the quartiles of those where mmh has a surface; 'own' = the same "
                "method's extraction, 'mmh' = mmh's extraction (the target's unit)\n\n");
    std::printf("%-8s %-4s %10s %10s %10s %10s %9s %9s\n", "volume", "meth", "sweep", "ext q1", "ext q2",
        "ext q3", "/own", "/mmh");
    std::vector<double> mmhRatios, allRatios, meshEverySpeedups;
    for (const Volume& v : volumes) benchVolume(v, runs, mmhRatios, allRatios, meshEverySpeedups);
    if (!mmhRatios.empty()) {
        std::printf("\nmmh sweep / one mmh extraction: median %.2f, max %.2f over %zu volumes (target <= 3)\n",
            median(mmhRatios), *std::max_element(mmhRatios.begin(), mmhRatios.end()), mmhRatios.size());
        std::printf("all five sweeps of a volume / one mmh extraction: median %.2f, max %.2f\n", median(allRatios),
            *std::max_element(allRatios.begin(), allRatios.end()));
        std::printf("mmh at every isovalue / the mmh sweep: median %.1f×, min %.1f×\n", median(meshEverySpeedups),
            *std::min_element(meshEverySpeedups.begin(), meshEverySpeedups.end()));
    }
    return 0;
}

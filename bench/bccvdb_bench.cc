// bccvdb_bench.cc: bccvdb's extractors side by side with OpenVDB's volumeToMesh, measured in one
// run so that the ratios are fair on a noisy machine (issue 5).
//
// usage: bccvdb_bench [-w W1,W2,W3,scaling,snap] [-r REPS] [-m mc,mt,mmo,mmh] [-radii 100,200,400,800]
//                     [-check] [-targets]
//
// -targets runs what the README's promises need (W1, W2 with mt, mmo, mmh; scaling over radii
// 100 to 1200 with every BCC method; snap), prints one line per promise, e.g.
//   target W2 mmh time<=0.50x volumeToMesh: 0.41 ok
// and exits 1 when one is missed. A change to an extraction or resampling hot path reruns it.
//
// Workloads
//   W1 dense    Marschner–Lobb, Cartesian 256³ against BCC 181×181×362 sampled independently,
//               isovalue 0.5 (volumeToMesh with adaptivity 0; our mc; mt, mmo, mmh).
//   W2 sparse   narrow-band level-set sphere, radius 400 voxels, half-width 3 voxels
//               (tools::createLevelSetSphere) against the BCC level set with T = √2·h and the
//               same band in world units (createBccLevelSetSphereWorldBand), isovalue 0.
//   W3 real     the largest volume in BCCVDB_SHARED_DATA_DIR at three isovalues, Cartesian
//               against its Kaiser-resampled BCC (resampleToBcc).
//   scaling     W2 at radii 100, 200, 400, 800 voxels, 2 threads: exponents of time against
//               output size (triangles) and against active samples, fitted in log-log.
//   snap        W2 with mt and mmh, snap=0.3 against no snap, 2 threads (issue 19: at most
//               1.15x the time; docs/snapping.md).
//
// Measurement
//   Every time is the median of REPS (default 5) runs after one warm-up. The rows of a table
//   are timed round-robin (rep 1 of every row at 1 and 2 threads, then rep 2, ...), so that a
//   change in the machine's load hits every row alike; ratios are taken within the table.
//   Threads: ExtractionOptions::threads for bccvdb, a tbb::task_arena for volumeToMesh.
//   Peak memory is measured in one extra run per row (2 threads), two ways:
//     heap  peak of live bytes allocated through operator new (all of OpenVDB's and bccvdb's
//           containers and trees) above the level when the extraction starts, counted by a
//           replacement operator new/delete in this program (malloc_usable_size of each block);
//     rss   VmHWM − VmRSS: /proc/self/status after `echo 5 > /proc/self/clear_refs` resets the
//           high-water mark (after malloc_trim). Coarser (pages, allocator caching) but it sees
//           every allocation, TBB's included.
//   Both include the output mesh. The target compares heap peaks.
//   Input bytes: the leaf buffers of the grids the extractor reads (values + value mask), for BCC
//   both lattices; every extractor here reads each leaf at least once. Effective bandwidth is
//   those bytes over the 2-thread wall time, beside a memcpy of as many bytes (1 and 2 threads,
//   median of 5, timed in the same run) as the practical limit.
//   Output bytes: points·12 + triangles·12 + quads·16 (a quad counts as two triangles).
//   -check compares the 1- and 2-thread meshes of every bccvdb row (hash of points and faces).
#include <bccvdb/analysis/Measurement.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/io/RawIO.h>
#include <bccvdb/resample/Resample.h>
#include <bccvdb/core/Synthetic.h>

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <new>
#include <sstream>
#include <thread>
#include <string>
#include <vector>

#ifndef BCCVDB_SHARED_DATA_DIR
#define BCCVDB_SHARED_DATA_DIR "../shared/data"
#endif

// ---------------------------------------------------------------------------------------------
// Counting allocator: replaces the global operator new/delete of the whole program (OpenVDB's
// shared library included), counting only while gCounting is set.

namespace {

std::atomic<bool> gCounting{false};
std::atomic<long long> gLive{0};
std::atomic<long long> gPeak{0};

inline void noteAlloc(void* p)
{
    if (!p || !gCounting.load(std::memory_order_relaxed)) return;
    const long long n = (long long)malloc_usable_size(p);
    const long long now = gLive.fetch_add(n, std::memory_order_relaxed) + n;
    long long peak = gPeak.load(std::memory_order_relaxed);
    while (now > peak && !gPeak.compare_exchange_weak(peak, now, std::memory_order_relaxed)) {
    }
}

inline void noteFree(void* p)
{
    if (!p || !gCounting.load(std::memory_order_relaxed)) return;
    gLive.fetch_sub((long long)malloc_usable_size(p), std::memory_order_relaxed);
}

void* allocate(std::size_t n)
{
    void* p = std::malloc(n ? n : 1);
    if (!p) throw std::bad_alloc();
    noteAlloc(p);
    return p;
}

void* allocateAligned(std::size_t n, std::size_t align)
{
    void* p = nullptr;
    if (align < sizeof(void*)) align = sizeof(void*);
    if (posix_memalign(&p, align, n ? n : 1) != 0) throw std::bad_alloc();
    noteAlloc(p);
    return p;
}

void release(void* p)
{
    noteFree(p);
    std::free(p);
}

} // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept
{
    try {
        return allocate(n);
    } catch (...) {
        return nullptr;
    }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept
{
    try {
        return allocate(n);
    } catch (...) {
        return nullptr;
    }
}
void* operator new(std::size_t n, std::align_val_t a) { return allocateAligned(n, std::size_t(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return allocateAligned(n, std::size_t(a)); }
void operator delete(void* p) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t) noexcept { release(p); }
void operator delete(void* p, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { release(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { release(p); }

namespace {

using namespace bccvdb;
using Clock = MeasureClock;

// ---------------------------------------------------------------------------------------------
// What one run of an extractor gives back (the mesh is dropped after the clock stops).

struct MeshSummary {
    std::uint64_t triangles = 0; ///< a quad counts as two
    std::uint64_t points = 0;
    std::uint64_t outputBytes = 0;
    std::uint64_t hash = 0; ///< FNV-1a of points and faces, when asked for
};

std::uint64_t fnv(const void* data, size_t bytes, std::uint64_t h)
{
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

MeshSummary summarise(const std::vector<openvdb::Vec3s>& points,
    const std::vector<openvdb::Vec3I>& tris, const std::vector<openvdb::Vec4I>& quads, bool hash)
{
    MeshSummary s;
    s.triangles = tris.size() + 2 * quads.size();
    s.points = points.size();
    s.outputBytes = points.size() * sizeof(openvdb::Vec3s) + tris.size() * sizeof(openvdb::Vec3I) +
                    quads.size() * sizeof(openvdb::Vec4I);
    if (hash) {
        std::uint64_t h = 1469598103934665603ull;
        h = fnv(points.data(), points.size() * sizeof(openvdb::Vec3s), h);
        h = fnv(tris.data(), tris.size() * sizeof(openvdb::Vec3I), h);
        h = fnv(quads.data(), quads.size() * sizeof(openvdb::Vec4I), h);
        s.hash = h;
    }
    return s;
}

/// One row of a table: an extractor on one input, run at a given thread count.
struct Row {
    std::string label;  ///< e.g. "volumeToMesh", "mmh"
    std::string input;  ///< e.g. "cart 256^3"
    std::uint64_t inputBytes = 0;
    std::uint64_t activeSamples = 0;
    bool reference = false; ///< volumeToMesh: the row the ratios divide by
    bool ours = false;
    std::function<MeshSummary(int threads, bool hash)> run;

    std::vector<double> t1, t2;
    MeshSummary out;
    double heapMiB = 0.0, rssMiB = -1.0;
    bool deterministic = true;
    bool checked = false;
};

Row volumeToMeshRow(const std::string& input, openvdb::FloatGrid::ConstPtr grid, double iso)
{
    Row r;
    r.label = "volumeToMesh";
    r.input = input;
    r.inputBytes = leafBytes(grid->tree());
    r.activeSamples = grid->activeVoxelCount();
    r.reference = true;
    r.run = [grid, iso](int threads, bool hash) {
        std::vector<openvdb::Vec3s> points;
        std::vector<openvdb::Vec3I> tris;
        std::vector<openvdb::Vec4I> quads;
        tbb::task_arena arena(threads);
        arena.execute(
            [&] { openvdb::tools::volumeToMesh(*grid, points, tris, quads, iso, /*adaptivity=*/0.0); });
        return summarise(points, tris, quads, hash);
    };
    return r;
}

Row marchingCubesRow(const std::string& input, openvdb::FloatGrid::ConstPtr grid, double iso)
{
    Row r;
    r.label = "mc";
    r.input = input;
    r.inputBytes = leafBytes(grid->tree());
    r.activeSamples = grid->activeVoxelCount();
    r.ours = true;
    r.run = [grid, iso](int threads, bool hash) {
        ExtractionOptions opt;
        opt.threads = threads;
        const PolygonMesh m = marchingCubes(*grid, iso, opt).mesh;
        return summarise(m.points, m.triangles, m.quads, hash);
    };
    return r;
}

Row bccRow(const std::string& input, std::shared_ptr<const BccFloatGrid> grid, double iso, Method method,
    double snap = 0.0)
{
    Row r;
    r.label = methodName(method);
    if (snap > 0.0) {
        char label[64];
        std::snprintf(label, sizeof label, "%s snap=%g", methodName(method), snap);
        r.label = label;
    }
    r.input = input;
    r.inputBytes = leafBytes(grid->primary().tree()) + leafBytes(grid->secondary().tree());
    r.activeSamples = grid->activeSampleCount();
    r.ours = true;
    r.run = [grid, iso, method, snap](int threads, bool hash) {
        ExtractionOptions opt;
        opt.threads = threads;
        opt.snap = snap;
        const PolygonMesh m = extractIsosurface(*grid, iso, method, opt).mesh;
        return summarise(m.points, m.triangles, m.quads, hash);
    };
    return r;
}

struct Settings {
    int reps = 5;
    bool check = false;
    bool oneThread = true; ///< also time at 1 thread (the scaling tables skip it)
    std::vector<Method> methods = {Method::MT, Method::MMO, Method::MMH};
    bool mc = true;
    bool targets = false; ///< -targets: the rows the README's promises need, then the verdicts
};

/// The README's promises, checked against a run: each a measured figure and its bound.
struct Target {
    std::string name;
    double value = 0.0, limit = 0.0;
    bool atLeast = false; ///< the figure must reach the limit (speed-ups), not stay below it
    bool met() const { return atLeast ? value >= limit : value <= limit; }
};
std::vector<Target> gTargets;

/// Bounds per method against volumeToMesh at 2 threads (time, peak heap) and speed-ups.
struct MethodTargets {
    double time = 0.0, heap = 0.0, speedUp = 0.0; ///< 0: no promise
};
MethodTargets targetsFor(const std::string& method)
{
    if (method == "mmh") return {0.50, 1.00, 1.80};
    if (method == "mmo") return {0.80, 1.00, 0.0};
    if (method == "mt") return {1.00, 1.20, 1.80};
    return {};
}

double timeOnce(Row& r, int threads, MeshSummary* out = nullptr)
{
    const auto t0 = Clock::now();
    const MeshSummary s = r.run(threads, false);
    const double t = secondsSince(t0);
    if (out) *out = s;
    return t;
}

void measureMemory(Row& r)
{
    r.rssMiB = peakResidentGrowthMiB([&] {
        gLive.store(0);
        gPeak.store(0);
        gCounting.store(true);
        r.run(2, false);
        gCounting.store(false);
    });
    r.heapMiB = double(gPeak.load()) / (1 << 20);
}

void measure(std::vector<Row>& rows, const Settings& s)
{
    for (Row& r : rows) { // warm-up (tables, page faults, TBB's workers)
        timeOnce(r, 2, &r.out);
        if (s.check && r.ours) {
            const MeshSummary a = r.run(1, true), b = r.run(2, true);
            r.deterministic = a.hash == b.hash && a.points == b.points && a.triangles == b.triangles;
            r.checked = true;
        }
    }
    for (int rep = 0; rep < s.reps; ++rep) {
        for (Row& r : rows) {
            if (s.oneThread) r.t1.push_back(timeOnce(r, 1));
            r.t2.push_back(timeOnce(r, 2));
        }
    }
    for (Row& r : rows) measureMemory(r);
}

// memcpy of n bytes at 1 and 2 threads (median of 5), in GB/s.
std::pair<double, double> memcpyBandwidth(std::uint64_t n)
{
    static std::map<std::uint64_t, std::pair<double, double>> cache;
    auto it = cache.find(n);
    if (it != cache.end()) return it->second;
    std::vector<char> src(n, 1), dst(n, 0);
    std::vector<double> one, two;
    std::memcpy(dst.data(), src.data(), n); // fault the pages in
    for (int i = 0; i < 5; ++i) {
        auto t0 = Clock::now();
        std::memcpy(dst.data(), src.data(), n);
        one.push_back(secondsSince(t0));
        t0 = Clock::now();
        tbb::task_arena arena(2);
        arena.execute([&] {
            tbb::task_group g;
            const size_t half = n / 2;
            g.run([&] { std::memcpy(dst.data(), src.data(), half); });
            g.run([&] { std::memcpy(dst.data() + half, src.data() + half, n - half); });
            g.wait();
        });
        two.push_back(secondsSince(t0));
    }
    const auto r = std::make_pair(double(n) / median(one) * 1e-9, double(n) / median(two) * 1e-9);
    cache[n] = r;
    return r;
}

void printTable(const std::string& title, const std::vector<Row>& rows, const Settings& s)
{
    const Row* ref = nullptr;
    for (const Row& r : rows) {
        if (r.reference) ref = &r;
    }
    std::printf("\n%s  (median of %d runs after a warm-up; ratios against volumeToMesh in this run)\n",
        title.c_str(), s.reps);
    std::vector<std::string> header = {"method", "input", "t1 ms", "t2 ms", "t1/t2", "r1", "r2", "triangles",
        "points", "heap MiB", "rss MiB", "mem r", "out MiB", "in MiB", "GB/s", "memcpy GB/s"};
    if (s.check) header.push_back("det");
    TextTable table(header);
    using C = TextTable;
    for (const Row& r : rows) {
        const double t1 = median(r.t1), t2 = median(r.t2);
        const double rt1 = ref && !ref->t1.empty() ? t1 / median(ref->t1) : 0.0;
        const double rt2 = ref ? t2 / median(ref->t2) : 0.0;
        const double rm = ref && ref->heapMiB > 0 ? r.heapMiB / ref->heapMiB : 0.0;
        const auto mc = memcpyBandwidth(r.inputBytes);
        const bool one = !r.t1.empty();
        std::vector<std::string> row = {r.label, r.input, one ? C::cell("%.1f", 1e3 * t1) : "-",
            C::cell("%.1f", 1e3 * t2), one ? C::cell("%.2f", t1 / t2) : "-", one ? C::cell("%.2f", rt1) : "-",
            C::cell("%.2f", rt2), C::cell("%llu", (unsigned long long)r.out.triangles),
            C::cell("%llu", (unsigned long long)r.out.points), C::cell("%.1f", r.heapMiB), C::cell("%.1f", r.rssMiB),
            C::cell("%.2f", rm), C::cell("%.1f", double(r.out.outputBytes) / (1 << 20)),
            C::cell("%.1f", double(r.inputBytes) / (1 << 20)), C::cell("%.2f", double(r.inputBytes) / t2 * 1e-9),
            C::cell("%.1f/%.1f", mc.first, mc.second)};
        if (s.check) row.push_back(!r.checked ? "-" : (r.deterministic ? "yes" : "NO"));
        table.add(std::move(row));
    }
    table.print();
    std::fflush(stdout);
}

/// The promises one table's rows carry (workload @a tag: "W1", "W2" or "r1200"): time for every
/// method; with @a timeOnly (the scaling rows) nothing else, else peak heap and speed-up too.
void addTargets(const std::string& tag, const std::vector<Row>& rows, bool timeOnly)
{
    const Row* ref = nullptr;
    for (const Row& r : rows) {
        if (r.reference) ref = &r;
    }
    if (!ref) return;
    char name[160];
    for (const Row& r : rows) {
        if (!r.ours) continue;
        const MethodTargets t = targetsFor(r.label);
        if (t.time > 0) {
            std::snprintf(name, sizeof name, "%s %s time<=%.2fx volumeToMesh", tag.c_str(), r.label.c_str(), t.time);
            gTargets.push_back({name, median(r.t2) / median(ref->t2), t.time});
        }
        if (timeOnly) continue;
        if (t.heap > 0 && ref->heapMiB > 0) {
            std::snprintf(name, sizeof name, "%s %s peak heap<=%.2fx volumeToMesh", tag.c_str(), r.label.c_str(), t.heap);
            gTargets.push_back({name, r.heapMiB / ref->heapMiB, t.heap});
        }
        if (t.speedUp > 0 && !r.t1.empty()) {
            std::snprintf(name, sizeof name, "%s %s speed-up 1->2 threads>=%.2f", tag.c_str(), r.label.c_str(), t.speedUp);
            gTargets.push_back({name, median(r.t1) / median(r.t2), t.speedUp, true});
        }
    }
}

/// Print every target; false if one is missed.
bool reportTargets()
{
    bool all = true;
    std::printf("\n");
    for (const Target& t : gTargets) {
        std::printf("target %s: %.2f %s\n", t.name.c_str(), t.value, t.met() ? "ok" : "MISSED");
        all = all && t.met();
    }
    std::printf("%zu targets, %s\n", gTargets.size(), all ? "all met" : "some missed");
    std::fflush(stdout);
    return all;
}

std::vector<Row> bccRows(const std::string& input, std::shared_ptr<const BccFloatGrid> g, double iso,
    const Settings& s)
{
    std::vector<Row> rows;
    for (Method m : s.methods) rows.push_back(bccRow(input, g, iso, m));
    return rows;
}

std::string dimsOf(const openvdb::CoordBBox& box)
{
    const openvdb::Coord d = box.dim();
    return std::to_string(d.x()) + "x" + std::to_string(d.y()) + "x" + std::to_string(d.z());
}

// ---------------------------------------------------------------------------------------------
// Workloads

void workloadDense(const Settings& s)
{
    const auto t0 = Clock::now();
    openvdb::FloatGrid::ConstPtr cart = createCartesianMarschnerLobb(256);
    auto bcc = std::make_shared<const BccFloatGrid>(createBccMarschnerLobb(181));
    std::printf("\n[W1] Marschner-Lobb, built in %.1f s: Cartesian 256^3 (%llu voxels), BCC "
                "181x181x362 (%llu samples)\n",
        secondsSince(t0), (unsigned long long)cart->activeVoxelCount(),
        (unsigned long long)bcc->activeSampleCount());
    std::vector<Row> rows = {volumeToMeshRow("cart 256^3", cart, 0.5)};
    if (s.mc) rows.push_back(marchingCubesRow("cart 256^3", cart, 0.5));
    for (Row& r : bccRows("bcc 181x181x362", bcc, 0.5, s)) rows.push_back(std::move(r));
    measure(rows, s);
    printTable("W1 dense: Marschner-Lobb, iso 0.5", rows, s);
    addTargets("W1", rows, false);
}

struct Spheres {
    openvdb::FloatGrid::ConstPtr cart;
    std::shared_ptr<const BccFloatGrid> bcc;
};

Spheres makeSpheres(double radius)
{
    Spheres sp;
    sp.cart = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        float(radius), openvdb::Vec3f(0.0f), 1.0f, 3.0f);
    sp.bcc = std::make_shared<const BccFloatGrid>(createBccLevelSetSphereWorldBand(
        radius, openvdb::Vec3d(0.0), std::sqrt(2.0), /*worldHalfWidth=*/3.0));
    return sp;
}

void workloadSparse(const Settings& s)
{
    const auto t0 = Clock::now();
    const Spheres sp = makeSpheres(400.0);
    std::printf("\n[W2] level-set sphere r = 400 voxels, half-width 3, built in %.1f s: Cartesian "
                "%llu active voxels, BCC (T = sqrt2 h) %llu active samples\n",
        secondsSince(t0), (unsigned long long)sp.cart->activeVoxelCount(),
        (unsigned long long)sp.bcc->activeSampleCount());
    std::vector<Row> rows = {volumeToMeshRow("cart r400", sp.cart, 0.0)};
    if (s.mc) rows.push_back(marchingCubesRow("cart r400", sp.cart, 0.0));
    for (Row& r : bccRows("bcc r400", sp.bcc, 0.0, s)) rows.push_back(std::move(r));
    measure(rows, s);
    printTable("W2 sparse: level-set sphere r 400, iso 0", rows, s);
    addTargets("W2", rows, false);
}

/// Snapping (issue 19): W2's sphere meshed with and without snap=0.3 by mt and mmh, at 2
/// threads; the promise is the snapped extraction's time against the unsnapped one's.
void workloadSnap(const Settings& s)
{
    const Spheres sp = makeSpheres(400.0);
    std::printf("\n[snap] W2's sphere, snap=0.3 against none\n");
    std::vector<Row> rows = {volumeToMeshRow("cart r400", sp.cart, 0.0)};
    for (Method m : {Method::MT, Method::MMH}) {
        rows.push_back(bccRow("bcc r400", sp.bcc, 0.0, m));
        rows.push_back(bccRow("bcc r400", sp.bcc, 0.0, m, 0.3));
    }
    Settings two = s;
    two.oneThread = false;
    measure(rows, two);
    printTable("snap: level-set sphere r 400, iso 0, snap=0.3", rows, two);
    for (size_t i = 1; i + 1 < rows.size(); i += 2) {
        const double ratio = median(rows[i + 1].t2) / median(rows[i].t2);
        std::printf("%s over %s: time %.2fx, peak heap %.2fx, triangles %.2fx\n", rows[i + 1].label.c_str(),
            rows[i].label.c_str(), ratio, rows[i + 1].heapMiB / rows[i].heapMiB,
            double(rows[i + 1].out.triangles) / double(rows[i].out.triangles));
        gTargets.push_back({"W2 " + rows[i + 1].label + " time<=1.15x " + rows[i].label, ratio, 1.15});
    }
}

void workloadReal(const Settings& s)
{
    namespace fs = std::filesystem;
    std::string best;
    std::uintmax_t bestSize = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(BCCVDB_SHARED_DATA_DIR, ec)) {
        if (e.path().extension() != ".raw" || !rawFormatFromFileName(e.path().string())) continue;
        if (e.file_size() > bestSize) {
            bestSize = e.file_size();
            best = e.path().string();
        }
    }
    if (best.empty()) {
        std::printf("\n[W3] no .raw volume in %s: skipped\n", BCCVDB_SHARED_DATA_DIR);
        return;
    }
    const auto fmt = *rawFormatFromFileName(best);
    const auto t0 = Clock::now();
    openvdb::FloatGrid::ConstPtr cart = readRawCartesian(best, fmt.dims, fmt.type);
    auto bcc = std::make_shared<const BccFloatGrid>(resampleToBcc(*cart));
    const std::string name = fs::path(best).stem().string();
    const std::string cdims = dimsOf(cart->evalActiveVoxelBoundingBox());
    const openvdb::CoordBBox pb = bcc->activeIndexBBox(Lattice::Primary);
    const std::string bdims = std::to_string(pb.dim().x()) + "x" + std::to_string(pb.dim().y()) + "x" +
                              std::to_string(2 * pb.dim().z());
    float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
    for (auto it = cart->cbeginValueOn(); it; ++it) {
        lo = std::min(lo, *it);
        hi = std::max(hi, *it);
    }
    std::printf("\n[W3] %s: Cartesian %s, Kaiser-resampled BCC %s (%llu samples), values [%g, %g], "
                "read and resampled in %.1f s\n",
        name.c_str(), cdims.c_str(), bdims.c_str(), (unsigned long long)bcc->activeSampleCount(), lo,
        hi, secondsSince(t0));
    // Three isovalues at a quarter, half and three quarters of the range, on the paper's k + 0.5.
    for (double f : {0.25, 0.5, 0.75}) {
        const double iso = std::floor(lo + f * (hi - lo)) + 0.5;
        std::vector<Row> rows = {volumeToMeshRow("cart " + cdims, cart, iso)};
        if (s.mc) rows.push_back(marchingCubesRow("cart " + cdims, cart, iso));
        for (Row& r : bccRows("bcc " + bdims, bcc, iso, s)) rows.push_back(std::move(r));
        measure(rows, s);
        char title[128];
        std::snprintf(title, sizeof title, "W3 real: %s, iso %.1f", name.c_str(), iso);
        printTable(title, rows, s);
    }
}

/// Least-squares slope of log(y) against log(x).
double logLogSlope(const std::vector<double>& x, const std::vector<double>& y)
{
    const size_t n = x.size();
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t i = 0; i < n; ++i) {
        const double lx = std::log(x[i]), ly = std::log(y[i]);
        sx += lx;
        sy += ly;
        sxx += lx * lx;
        sxy += lx * ly;
    }
    const double d = double(n) * sxx - sx * sx;
    return d != 0 ? (double(n) * sxy - sx * sy) / d : 0.0;
}

void workloadScaling(const Settings& s, const std::vector<int>& radii)
{
    Settings sc = s;
    sc.oneThread = false;
    sc.mc = false;
    // mt and mmh bracket the BCC methods; mmo would add a minute at r = 800 (-targets keeps it).
    if (!s.targets) {
        sc.methods.erase(std::remove(sc.methods.begin(), sc.methods.end(), Method::MMO), sc.methods.end());
    }
    std::map<std::string, std::vector<double>> times, tris, samples;
    std::vector<std::string> order;
    for (int radius : radii) {
        const auto t0 = Clock::now();
        const Spheres sp = makeSpheres(double(radius));
        const std::string tag = "r" + std::to_string(radius);
        std::printf("\n[scaling] sphere r = %d voxels built in %.1f s\n", radius, secondsSince(t0));
        std::vector<Row> rows = {volumeToMeshRow("cart " + tag, sp.cart, 0.0)};
        for (Row& r : bccRows("bcc " + tag, sp.bcc, 0.0, sc)) rows.push_back(std::move(r));
        measure(rows, sc);
        printTable("scaling: level-set sphere " + tag + ", iso 0, 2 threads", rows, sc);
        addTargets(tag, rows, true);
        for (const Row& r : rows) {
            if (!times.count(r.label)) order.push_back(r.label);
            times[r.label].push_back(median(r.t2));
            tris[r.label].push_back(double(std::max<std::uint64_t>(r.out.triangles, 1)));
            samples[r.label].push_back(double(std::max<std::uint64_t>(r.activeSamples, 1)));
        }
    }
    if (radii.size() < 2) return;
    std::printf("\nscaling exponents (log-log least squares over radii");
    for (int r : radii) std::printf(" %d", r);
    std::printf("; a surface-following extractor has time ~ triangles^1 ~ samples^1, the volume "
                "would give samples^1.5)\n");
    std::printf("%-13s %16s %16s %18s\n", "method", "time~tris^b", "time~samples^b", "tris~samples^b");
    for (const std::string& m : order) {
        std::printf("%-13s %16.3f %16.3f %18.3f\n", m.c_str(), logLogSlope(tris[m], times[m]),
            logLogSlope(samples[m], times[m]), logLogSlope(samples[m], tris[m]));
        if (m != "volumeToMesh") {
            gTargets.push_back({"scaling " + m + " exponent time~triangles^b, b<=1.10",
                logLogSlope(tris[m], times[m]), 1.10});
        }
    }
    std::fflush(stdout);
}

std::vector<std::string> split(const std::string& text)
{
    std::vector<std::string> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (!item.empty()) out.push_back(item);
    }
    return out;
}

int usage(const char* argv0)
{
    std::fprintf(stderr,
        "usage: %s [-w W1,W2,W3,scaling,snap] [-r REPS (>= 1, default 5)] [-m mc,mt,mmo,mmh]\n"
        "          [-radii 100,200,400,800] [-check] [-targets]\n",
        argv0);
    return 2;
}

} // namespace

int main(int argc, char** argv)
{
    openvdb::initialize();
    Settings s;
    std::vector<std::string> workloads = {"W1", "W2", "W3", "scaling"};
    std::vector<int> radii = {100, 200, 400, 800};
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool hasValue = i + 1 < argc;
        if (a == "-w" && hasValue) {
            workloads = split(argv[++i]);
        } else if (a == "-r" && hasValue) {
            s.reps = std::atoi(argv[++i]);
            if (s.reps < 1) return usage(argv[0]);
        } else if (a == "-m" && hasValue) {
            s.methods.clear();
            s.mc = false;
            for (const std::string& name : split(argv[++i])) {
                Method m;
                if (!parseMethod(name, m)) return usage(argv[0]);
                if (m == Method::MC) s.mc = true; else s.methods.push_back(m);
            }
        } else if (a == "-radii" && hasValue) {
            radii.clear();
            for (const std::string& r : split(argv[++i])) radii.push_back(std::atoi(r.c_str()));
        } else if (a == "-check") {
            s.check = true;
        } else if (a == "-targets") {
            s.targets = true;
            s.mc = false;
            s.methods = {Method::MT, Method::MMO, Method::MMH};
            // (snap beside W2, whose sphere it meshes: after scaling's radius-1200 runs, its
            // unsnapped mt row took 502-546 ms against W2's 421-446 in the same runs.)
            workloads = {"W1", "W2", "snap", "scaling"};
            radii = {100, 200, 400, 800, 1200};
        } else {
            return usage(argv[0]);
        }
    }
    const auto t0 = Clock::now();
    char host[256] = "?";
    if (FILE* f = std::fopen("/proc/cpuinfo", "r")) {
        char line[512];
        while (std::fgets(line, sizeof line, f)) {
            if (std::strncmp(line, "model name", 10) == 0) {
                const char* c = std::strchr(line, ':');
                if (c) std::snprintf(host, sizeof host, "%s", c + 2);
                host[std::strcspn(host, "\n")] = 0;
                break;
            }
        }
        std::fclose(f);
    }
    double load = -1;
    if (FILE* f = std::fopen("/proc/loadavg", "r")) {
        if (std::fscanf(f, "%lf", &load) != 1) load = -1;
        std::fclose(f);
    }
    std::printf("bccvdb_bench: %s, %u hardware threads, load average %.2f at start\n", host,
        std::thread::hardware_concurrency(), load);
    std::printf("columns: t1/t2 = median wall time at 1/2 threads; t1/t2 speed-up; r1, r2 = time "
                "over volumeToMesh's at 1, 2 threads;\n  heap = peak operator-new bytes of the "
                "extraction (output included), rss = VmHWM-VmRSS delta; mem r = heap over "
                "volumeToMesh's;\n  in = leaf bytes read, GB/s = in / t2; memcpy = the same bytes "
                "copied at 1/2 threads\n");
    for (const std::string& w : workloads) {
        if (w == "W1") workloadDense(s);
        else if (w == "W2") workloadSparse(s);
        else if (w == "W3") workloadReal(s);
        else if (w == "scaling") workloadScaling(s, radii);
        else if (w == "snap") workloadSnap(s);
        else return usage(argv[0]);
    }
    if (FILE* f = std::fopen("/proc/loadavg", "r")) {
        if (std::fscanf(f, "%lf", &load) != 1) load = -1;
        std::fclose(f);
    }
    std::printf("\ntotal %.1f s, load average %.2f at the end\n", secondsSince(t0), load);
    if (s.targets) return reportTargets() ? 0 : 1;
    return 0;
}

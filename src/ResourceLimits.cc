// ResourceLimits.cc: what the machine has (/proc, cgroups, rlimits), the process-wide bound, and
// the estimators each refusal is based on. Each estimator counts what its step allocates, from
// the same node and table sizes the step uses, so that it stays an upper bound when those change
// size; tests/TestResourceLimits.cc holds them against measured peaks.
#include <bccvdb/ResourceLimits.h>

#include <bccvdb/CaseTables.h>
#include <bccvdb/Sweep.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

namespace bccvdb {

namespace {

using openvdb::Coord;
using openvdb::CoordBBox;
using openvdb::Vec3d;
using U64 = std::uint64_t;
constexpr U64 kMax = std::numeric_limits<U64>::max();
constexpr double kSqrt2 = 1.41421356237309504880;
constexpr double kPi = 3.14159265358979323846;

std::atomic<U64> sMaxMemory{0};

// Saturating arithmetic: an estimate that overflows is "more than any machine has".
U64 satAdd(U64 a, U64 b)
{
    return a > kMax - b ? kMax : a + b;
}
U64 satMul(U64 a, U64 b)
{
    return (a != 0 && b > kMax / a) ? kMax : a * b;
}
U64 fromDouble(double v)
{
    return v >= 1.8e19 ? kMax : (v > 0.0 ? U64(std::ceil(v)) : 0);
}

// ----- system

/// The start of a small file (/proc and /sys files), without iostreams: the checks run before
/// every extraction, and should cost microseconds.
std::string readStart(const char* path, size_t most = 4096)
{
    std::string text(most, '\0');
    const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) return {};
    size_t done = 0;
    while (done < most) {
        const ssize_t n = ::read(fd, &text[done], most - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        done += size_t(n);
    }
    ::close(fd);
    text.resize(done);
    return text;
}

/// The number after @a key in @a text (or at its start for an empty key); false if none, e.g.
/// for cgroup v2's "max".
bool numberAfter(const std::string& text, const char* key, U64& out)
{
    const size_t at = *key ? text.find(key) : 0;
    if (at == std::string::npos) return false;
    const char* p = text.c_str() + at + std::strlen(key);
    while (*p == ' ' || *p == '\t')
        ++p;
    if (!std::isdigit(static_cast<unsigned char>(*p))) return false;
    out = U64(std::strtoull(p, nullptr, 10));
    return true;
}

bool readNumber(const std::string& path, U64& out)
{
    return numberAfter(readStart(path.c_str(), 64), "", out);
}

U64 memAvailableFromProc()
{
    U64 kb = 0;
    if (!numberAfter(readStart("/proc/meminfo"), "MemAvailable:", kb)) return kMax;
    return satMul(kb, 1024);
}

/// Headroom of a cgroup directory: limit − usage, or kMax when it has no limit.
U64 cgroupHeadroom(const std::string& dir, bool v2)
{
    U64 limit = 0, usage = 0;
    const bool hasLimit = readNumber(dir + (v2 ? "/memory.max" : "/memory.limit_in_bytes"), limit);
    // cgroup v1 writes "no limit" as a huge number (PAGE_COUNTER_MAX pages).
    if (!hasLimit || limit >= (U64(1) << 62)) return kMax;
    if (!readNumber(dir + (v2 ? "/memory.current" : "/memory.usage_in_bytes"), usage)) usage = 0;
    return limit > usage ? limit - usage : 0;
}

/// The least headroom of the memory cgroups this process is in, from its own up to the root.
U64 cgroupAvailable()
{
    U64 best = kMax;
    std::istringstream is(readStart("/proc/self/cgroup"));
    std::string line;
    while (std::getline(is, line)) {
        // "0::/path" (v2) or "N:memory:/path" / "N:cpu,memory:/path" (v1).
        const size_t a = line.find(':');
        const size_t b = a == std::string::npos ? a : line.find(':', a + 1);
        if (b == std::string::npos) continue;
        const std::string controllers = line.substr(a + 1, b - a - 1);
        std::string rel = line.substr(b + 1);
        const bool v2 = controllers.empty();
        std::string base = "/sys/fs/cgroup";
        if (!v2) {
            std::stringstream ss(controllers);
            std::string c;
            bool memory = false;
            while (std::getline(ss, c, ','))
                memory |= c == "memory";
            if (!memory) continue;
            base += "/memory";
        }
        // Inside a container the path may name the host's hierarchy, which is not mounted here;
        // walking up always reaches the namespace's root, whose files are those of our cgroup.
        while (true) {
            best = std::min(best, cgroupHeadroom(base + rel, v2));
            if (rel.empty() || rel == "/") break;
            const size_t slash = rel.find_last_of('/');
            rel = slash == std::string::npos || slash == 0 ? std::string() : rel.substr(0, slash);
        }
    }
    return best;
}

U64 pageSize()
{
    return U64(::sysconf(_SC_PAGESIZE));
}

/// RLIMIT_AS less the address space in use, when the limit is finite.
U64 addressSpaceAvailable()
{
    rlimit r{};
    if (::getrlimit(RLIMIT_AS, &r) != 0 || r.rlim_cur == RLIM_INFINITY) return kMax;
    U64 pages = 0;
    if (!numberAfter(readStart("/proc/self/statm", 64), "", pages)) return kMax;
    const U64 used = satMul(pages, pageSize());
    return U64(r.rlim_cur) > used ? U64(r.rlim_cur) - used : 0;
}

// ----- trees

/// glibc's chunk header and alignment, per allocation.
constexpr U64 kMallocOverhead = 16;

/// Heap bytes of the nodes of a tree of type TreeT (a leaf is two allocations: node and buffer).
template <typename TreeT> struct NodeSizes {
    using Leaf = typename TreeT::LeafNodeType;
    using Upper = typename TreeT::RootNodeType::ChildNodeType; // InternalNode<..., 5>: 4096³
    using Lower = typename Upper::ChildNodeType;               // InternalNode<..., 4>: 128³
    static_assert(Leaf::TOTAL == 3 && Lower::TOTAL == 7 && Upper::TOTAL == 12, "a 5-4-3 tree");
    static constexpr U64 leaf =
        sizeof(Leaf) + Leaf::SIZE * sizeof(typename TreeT::ValueType) + 2 * kMallocOverhead;
    static constexpr U64 lower = sizeof(Lower) + kMallocOverhead;
    static constexpr U64 upper = sizeof(Upper) + kMallocOverhead + 64; // + the root's map entry
};

/// Leaves, lower and upper internal nodes of one tree.
struct NodeCounts {
    U64 leaves = 0, lowers = 0, uppers = 0;
};

/// The grid, tree, transform and metadata objects, and what TBB allocates on first use.
constexpr U64 kGridOverhead = U64(64) << 10;

template <typename TreeT> U64 treeBytes(const NodeCounts& n)
{
    using S = NodeSizes<TreeT>;
    return satAdd(satAdd(satAdd(satMul(n.leaves, S::leaf), satMul(n.lowers, S::lower)),
                      satMul(n.uppers, S::upper)),
        kGridOverhead);
}

std::int64_t floorDiv(std::int64_t a, std::int64_t b) // b > 0
{
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/// Aligned blocks of 2^log2 voxels per side that the index box [lo, hi] meets.
U64 blocksInBox(const std::int64_t lo[3], const std::int64_t hi[3], int log2)
{
    U64 n = 1;
    for (int a = 0; a < 3; ++a) {
        if (hi[a] < lo[a]) return 0;
        n = satMul(n, U64((hi[a] >> log2) - (lo[a] >> log2) + 1));
    }
    return n;
}

NodeCounts denseNodes(const CoordBBox& box)
{
    if (box.empty()) return {};
    const std::int64_t lo[3] = {box.min().x(), box.min().y(), box.min().z()};
    const std::int64_t hi[3] = {box.max().x(), box.max().y(), box.max().z()};
    return {blocksInBox(lo, hi, 3), blocksInBox(lo, hi, 7), blocksInBox(lo, hi, 12)};
}

// ----- sphere bands

/// @brief Aligned boxes [b·B, b·B + B − 1]³ (index space) that meet the open shell
/// r − w < |p − c| < r + w: a superset of the blocks holding an active sample of a narrow band
/// of half-width w. Exact per column of blocks for up to 4M columns; past that a volume bound
/// (every such block lies in the shell widened by its diagonal).
U64 shellBlocks(const Vec3d& c, double r, double w, int B)
{
    const double ro = r + w, ri = r - w;
    const double lo[3] = {std::floor(c.x() - ro), std::floor(c.y() - ro), std::floor(c.z() - ro)};
    const double hi[3] = {std::ceil(c.x() + ro), std::ceil(c.y() + ro), std::ceil(c.z() + ro)};
    const double span = (hi[0] - lo[0]) / B + 2.0;
    if (span * span > double(1 << 22)) {
        const double d = std::sqrt(3.0) * B;
        const double inner = std::max(0.0, ri - d);
        const double v = 4.0 / 3.0 * kPi * (std::pow(ro + d, 3) - std::pow(inner, 3));
        return fromDouble(v / (double(B) * B * B));
    }
    // Distances of the voxel range [b·B, b·B + B − 1] from t along one axis: nearest, farthest.
    auto near = [B](std::int64_t b, double t) {
        return std::max({0.0, double(b * B) - t, t - double(b * B + B - 1)});
    };
    auto far = [B](std::int64_t b, double t) {
        return std::max(std::abs(double(b * B) - t), std::abs(double(b * B + B - 1) - t));
    };
    // Rounding goes towards more blocks, by more than the float arithmetic of OpenVDB's sphere.
    const double eps = 1e-6 * (ro + 1.0);
    U64 total = 0;
    for (std::int64_t bx = floorDiv(std::int64_t(lo[0]), B); bx <= floorDiv(std::int64_t(hi[0]), B);
         ++bx) {
        for (std::int64_t by = floorDiv(std::int64_t(lo[1]), B);
             by <= floorDiv(std::int64_t(hi[1]), B); ++by) {
            const double qNear =
                near(bx, c.x()) * near(bx, c.x()) + near(by, c.y()) * near(by, c.y());
            const double qFar = far(bx, c.x()) * far(bx, c.x()) + far(by, c.y()) * far(by, c.y());
            if (qNear >= ro * ro + eps) continue;
            // z blocks whose nearest point lies within the outer sphere...
            const double hz = std::sqrt(std::max(0.0, ro * ro - qNear)) + eps;
            const std::int64_t z0 = std::int64_t(std::floor((c.z() - hz - B + 1) / B)) + 1;
            const std::int64_t z1 = std::int64_t(std::ceil((c.z() + hz) / B)) - 1;
            if (z1 < z0) continue;
            U64 n = U64(z1 - z0 + 1);
            // ...less those whose farthest point lies within the inner one.
            if (ri > 0.0 && qFar < ri * ri) {
                const double hi2 = std::sqrt(ri * ri - qFar) - eps;
                const std::int64_t i0 = std::int64_t(std::ceil((c.z() - hi2) / B));
                const std::int64_t i1 = std::int64_t(std::floor((c.z() + hi2 - B + 1) / B));
                if (i1 >= i0) n -= std::min<U64>(n, U64(i1 - i0 + 1));
            }
            total = satAdd(total, n);
        }
    }
    return total;
}

NodeCounts shellNodes(const Vec3d& c, double r, double w)
{
    return {shellBlocks(c, r, w, 8), shellBlocks(c, r, w, 128), shellBlocks(c, r, w, 4096)};
}

bool sphereArgumentsValid(double radius, double spacing, double halfWidth)
{
    return radius > 0.0 && spacing > 0.0 && halfWidth > 0.0 && std::isfinite(radius) &&
           std::isfinite(spacing) && std::isfinite(halfWidth);
}

U64 workerThreads()
{
    return U64(std::max(1, tbb::this_task_arena::max_concurrency()));
}

// ----- resampling

/// @brief The resampler's candidate output leaves (Resample.cc, candidateLeaves) on one output
/// lattice: per active input region (a leaf's active box, or an active tile) the output indices
/// whose kernel support may meet it, clipped, rounded out to leaves. Counts them with
/// repetition (the resampler's list before it removes duplicates) and without (a bit per leaf
/// of the union's box, up to 2^27 leaves; past that the box or the repeated count, the less).
template <typename TreeT> struct CandidateCounter {
    double radius = 3.0, ratio = 1.0, outOffset = 0.0;
    const CoordBBox* clip = nullptr;
    std::vector<std::pair<const TreeT*, double>> inputs; ///< trees and their index offsets

    struct Result {
        U64 regions = 0, repeated = 0, unique = 0;
        NodeCounts nodes; ///< of the unique leaves, internal nodes bounded by their box
        U64 span = 0;     ///< output indices along the three axes together (weight tables)
    };

    Result count() const
    {
        Result res;
        std::int64_t lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::numeric_limits<std::int64_t>::max();
            hi[a] = std::numeric_limits<std::int64_t>::min();
        }
        forEachRange(
            [&](const std::int64_t* l, const std::int64_t* h) {
                U64 n = 1;
                for (int a = 0; a < 3; ++a) {
                    lo[a] = std::min(lo[a], l[a] >> 3);
                    hi[a] = std::max(hi[a], h[a] >> 3);
                    n = satMul(n, U64((h[a] >> 3) - (l[a] >> 3) + 1));
                }
                res.repeated = satAdd(res.repeated, n);
            },
            &res.regions);
        if (res.repeated == 0) return res;
        U64 box = 1;
        for (int a = 0; a < 3; ++a) {
            box = satMul(box, U64(hi[a] - lo[a] + 1));
            res.span = satAdd(res.span, 8 * U64(hi[a] - lo[a] + 1));
        }
        res.unique = std::min(box, res.repeated);
        if (box <= (U64(1) << 27)) {
            const U64 nx = U64(hi[0] - lo[0] + 1), ny = U64(hi[1] - lo[1] + 1);
            std::vector<std::uint64_t> bits((box + 63) / 64, 0);
            forEachRange([&](const std::int64_t* l, const std::int64_t* h) {
                for (std::int64_t z = l[2] >> 3; z <= h[2] >> 3; ++z) {
                    for (std::int64_t y = l[1] >> 3; y <= h[1] >> 3; ++y) {
                        for (std::int64_t x = l[0] >> 3; x <= h[0] >> 3; ++x) {
                            const U64 i =
                                U64(x - lo[0]) + nx * (U64(y - lo[1]) + ny * U64(z - lo[2]));
                            bits[i / 64] |= std::uint64_t(1) << (i % 64);
                        }
                    }
                }
            });
            res.unique = 0;
            for (std::uint64_t w : bits)
                res.unique += U64(__builtin_popcountll(w));
        }
        // Internal nodes: as many as the leaves' box holds, but never more than the leaves.
        const std::int64_t l8[3] = {8 * lo[0], 8 * lo[1], 8 * lo[2]};
        const std::int64_t h8[3] = {8 * hi[0] + 7, 8 * hi[1] + 7, 8 * hi[2] + 7};
        res.nodes.leaves = res.unique;
        res.nodes.lowers = std::min(res.unique, blocksInBox(l8, h8, 7));
        res.nodes.uppers = std::min(res.unique, blocksInBox(l8, h8, 12));
        return res;
    }

private:
    /// The clipped output index range of every active region, as Resample.cc's activeRegions
    /// and outputRange take them.
    template <typename Fn> void forEachRange(Fn&& fn, U64* regions = nullptr) const
    {
        auto visit = [&](const CoordBBox& b, double inOffset) {
            if (regions) ++*regions;
            std::int64_t l[3], h[3];
            for (int a = 0; a < 3; ++a) {
                l[a] =
                    std::int64_t(std::floor((b.min()[a] - radius + inOffset) / ratio - outOffset)) -
                    1;
                h[a] =
                    std::int64_t(std::ceil((b.max()[a] + radius + inOffset) / ratio - outOffset)) +
                    1;
                if (clip) {
                    l[a] = std::max<std::int64_t>(l[a], clip->min()[a]);
                    h[a] = std::min<std::int64_t>(h[a], clip->max()[a]);
                }
                if (l[a] > h[a]) return;
            }
            fn(l, h);
        };
        for (const auto& [tree, inOffset] : inputs) {
            for (auto it = tree->cbeginLeaf(); it; ++it) {
                if (it->isEmpty()) continue;
                CoordBBox b;
                it->evalActiveBoundingBox(b, /*visitVoxels=*/true);
                if (!b.empty()) visit(b, inOffset);
            }
            auto it = tree->cbeginValueOn();
            it.setMaxDepth(TreeT::ValueOnCIter::LEAF_DEPTH - 1);
            for (; it; ++it) {
                CoordBBox b;
                it.getBoundingBox(b);
                visit(b, inOffset);
            }
        }
    }
};

/// @brief Peak of one output lattice of the resampler besides its leaves: the input's region
/// boxes and leaf list, the candidate list (12-byte origins grown by doubling, repeats included
/// until they are removed), the leaf pointers, and the 1D weight tables (16 doubles and 5
/// scalars per index and axis).
template <typename Result> U64 resampleTransientBytes(const Result& r, int tableSets)
{
    U64 bytes = satMul(r.regions, 2 * sizeof(CoordBBox) + 2 * sizeof(void*));
    bytes = satAdd(bytes, satMul(r.repeated, 2 * sizeof(Coord)));
    bytes = satAdd(bytes, satMul(r.unique, sizeof(void*)));
    return satAdd(bytes, satMul(r.span, U64(tableSets) * (16 * sizeof(double) + 32)));
}

/// Per worker thread: the gathered input block, the three passes' buffers and a leaf's sums,
/// about 60 KiB for the widest kernel, and what TBB keeps per task.
U64 resampleScratchBytes()
{
    return satMul(workerThreads(), U64(256) << 10);
}

double supportRadius(const ResampleOptions& o)
{
    switch (o.filter) {
    case ResampleFilter::Nearest:
        return 0.5;
    case ResampleFilter::Linear:
        return 1.0;
    case ResampleFilter::Kaiser:
        return o.kaiserRadius;
    }
    return 8.0;
}

// ----- extraction

/// Cells per anchor that have a vertex on each lattice, counted with multiplicity, and the most
/// triangles any case of any cell of the method gives.
struct MethodShape {
    U64 incidences[2] = {0, 0};
    U64 maxTriangles = 0;
};

MethodShape computeMethodShape(Method m)
{
    MethodShape s;
    const MethodCells& mc = methodCells(m);
    for (size_t c = 0; c < mc.cells.size(); ++c) {
        for (const Sample& v : mc.cells[c].vertices)
            ++s.incidences[int(v.lattice)];
        const CaseTable& t = mc.tables[c];
        for (int k = 0; k < t.caseCount(); ++k) {
            s.maxTriangles = std::max<U64>(s.maxTriangles, U64(t.triangleCount(k)));
        }
    }
    return s;
}

const MethodShape& methodShape(Method m)
{
    static const std::vector<MethodShape> shapes = [] {
        std::vector<MethodShape> v(allMethods().size());
        for (Method x : allMethods())
            v[size_t(x)] = computeMethodShape(x);
        return v;
    }();
    return shapes[size_t(m)];
}

/// @brief At least the active samples of @a tree: every sample of its leaves, and its active
/// tiles. Not activeVoxelCount(), whose parallel reduction costs more than a small extraction.
template <typename TreeT> U64 activeSampleBound(const TreeT& tree)
{
    U64 n = satMul(U64(tree.leafCount()), TreeT::LeafNodeType::NUM_VOXELS);
    auto it = tree.cbeginValueOn();
    it.setMaxDepth(TreeT::ValueOnCIter::LEAF_DEPTH - 1);
    for (; it; ++it)
        n = satAdd(n, U64(it.getVoxelCount()));
    return n;
}

std::string meshingWhat(const char* method, double iso, U64 triangles)
{
    std::ostringstream os;
    os << "meshing with " << method << " at isovalue " << iso << " (" << triangles << " triangles)";
    return os.str();
}

/// The counting pass's numbers are needed only when the value-blind bound does not fit.
template <typename CountFn>
U64 checkMeshing(U64 leaves, U64 maxTriangles, const char* method, double iso, CountFn&& count)
{
    if (!std::isfinite(iso)) return 0;
    ExtractionSize blind;
    blind.triangles = maxTriangles;
    blind.leaves = leaves;
    blind.blocks = satMul(leaves, 27);
    blind.blocksVisited = blind.blocks;
    const U64 bound = estimateExtractionBytes(blind);
    if (bound <= memoryHeadroomBytes()) return bound;
    const ExtractionSize size = extractionSizeOf(count(), leaves);
    const U64 bytes = estimateExtractionBytes(size);
    checkAllocation(bytes, meshingWhat(method, iso, size.triangles));
    return bytes;
}

} // namespace

// ---------------------------------------------------------------------------------------------

std::uint64_t availableMemoryBytes()
{
    U64 best = memAvailableFromProc();
    if (best == kMax) {
        const long pages = ::sysconf(_SC_AVPHYS_PAGES);
        if (pages > 0) best = satMul(U64(pages), pageSize());
    }
    best = std::min(best, cgroupAvailable());
    best = std::min(best, addressSpaceAvailable());
    return best;
}

std::uint64_t currentMemoryUsageBytes()
{
    // statm: "size resident shared ..." in pages.
    const std::string statm = readStart("/proc/self/statm", 128);
    const size_t space = statm.find(' ');
    U64 resident = 0;
    if (space == std::string::npos || !numberAfter(statm.substr(space), "", resident)) return 0;
    return satMul(resident, pageSize());
}

void setMaxMemory(std::uint64_t bytes)
{
    sMaxMemory.store(bytes);
}

std::uint64_t maxMemory()
{
    return sMaxMemory.load();
}

std::uint64_t memoryHeadroomBytes()
{
    const U64 bound = maxMemory();
    if (bound == 0) return availableMemoryBytes();
    const U64 used = currentMemoryUsageBytes();
    return bound > used ? bound - used : 0;
}

std::uint64_t parseMemorySize(const std::string& text)
{
    auto bad = [&](const char* why) {
        OPENVDB_THROW(openvdb::ValueError, "bad memory size '"
                                               << text << "': " << why
                                               << " (expected e.g. 4G, 512M, 1.5G or bytes)");
    };
    std::string s;
    for (char c : text) {
        if (!std::isspace(static_cast<unsigned char>(c))) {
            s += char(std::tolower(static_cast<unsigned char>(c)));
        }
    }
    if (s.empty() || s == "auto" || s == "0") return 0;
    size_t i = 0;
    while (i < s.size() && (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.'))
        ++i;
    if (i == 0) bad("no number");
    const std::string number = s.substr(0, i), unit = s.substr(i);
    if (std::count(number.begin(), number.end(), '.') > 1 || number == ".") bad("not a number");
    const double value = std::strtod(number.c_str(), nullptr);
    double scale = 1.0;
    static const char* const kUnits = "kmgtp";
    if (!unit.empty()) {
        const char* p = std::strchr(kUnits, unit[0]);
        if (!p) {
            if (unit != "b") bad("unknown unit");
        } else {
            const std::string rest = unit.substr(1);
            if (!(rest.empty() || rest == "b" || rest == "ib")) bad("unknown unit");
            scale = std::pow(1024.0, double(p - kUnits + 1));
        }
    }
    const double bytes = value * scale;
    if (!std::isfinite(bytes) || bytes >= 1.8446744073709552e19) bad("too large");
    return U64(std::floor(bytes));
}

std::string formatBytes(std::uint64_t bytes)
{
    if (bytes == kMax) return "more than 16 EiB";
    if (bytes < 1024) return std::to_string(bytes) + (bytes == 1 ? " byte" : " bytes");
    static const char* const kNames[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
    double v = double(bytes);
    int k = -1;
    while (v >= 1024.0 && k < 5) {
        v /= 1024.0;
        ++k;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f %s", v, kNames[k]);
    return buf;
}

void checkAllocation(std::uint64_t bytes, const std::string& what)
{
    const U64 bound = maxMemory();
    const U64 headroom = memoryHeadroomBytes();
    if (bytes <= headroom) return;
    std::ostringstream os;
    os << "not enough memory for " << what << ": it needs about " << formatBytes(bytes)
       << ", but only " << formatBytes(headroom) << " may be used (";
    if (bound != 0) {
        os << "max_memory=" << formatBytes(bound) << ", of which this process already uses "
           << formatBytes(currentMemoryUsageBytes()) << ")";
    } else {
        os << "what this machine has available; max_memory= sets another bound)";
    }
    OPENVDB_THROW(openvdb::ValueError, os.str());
}

// ---------------------------------------------------------------------------------------------

std::uint64_t estimateDenseFloatGridBytes(const openvdb::CoordBBox& box)
{
    if (box.empty()) return 0;
    const NodeCounts nodes = denseNodes(box);
    return satAdd(treeBytes<openvdb::FloatTree>(nodes), satMul(nodes.leaves, sizeof(void*)));
}

std::uint64_t estimateRawImportBytes(const openvdb::Coord& dims, RawType type, RawImport into)
{
    if (dims.x() <= 0 || dims.y() <= 0 || dims.z() <= 0) return 0;
    const U64 n = satMul(satMul(U64(dims.x()), U64(dims.y())), U64(dims.z()));
    const U64 file = satMul(n, rawTypeBytes(type));
    const U64 floats = satMul(n, sizeof(float));
    if (into == RawImport::Array) return satAdd(file, floats);
    U64 grids = 0;
    auto addGrid = [&](int planes) {
        if (planes <= 0) return;
        grids = satAdd(grids, estimateDenseFloatGridBytes(CoordBBox(
                                  Coord(0), Coord(dims.x() - 1, dims.y() - 1, planes - 1))));
    };
    if (into == RawImport::Bcc) {
        addGrid((dims.z() + 1) / 2);
        addGrid(dims.z() / 2);
    } else {
        addGrid(dims.z());
    }
    // Reading holds the file's bytes and the floats; building, the floats and the grids.
    return satAdd(floats, std::max(file, grids));
}

std::uint64_t estimateCartesianLevelSetSphereBytes(
    double radius, const openvdb::Vec3d& center, double voxelSize, double halfWidth)
{
    if (!sphereArgumentsValid(radius, voxelSize, halfWidth)) return 0;
    const double r = radius / voxelSize;
    if (r > 1e12) return kMax;
    const NodeCounts band = shellNodes(center / voxelSize, r, halfWidth);
    // Each thread fills a tree of its own over chunks of 65 to 128 voxels in x (the grain of
    // OpenVDB's parallel_for), which the merge then steals from: a leaf lies in one chunk or
    // straddles two (at most one leaf layer in eight holds a chunk's edge, and a shell has about
    // as many leaves in each layer), a lower node (128 wide) meets at most three chunks, and each
    // tree may hold every upper node.
    const U64 chunks = fromDouble((2.0 * (r + halfWidth) + 2.0) / 64.0);
    const U64 trees = std::max<U64>(1, std::min(workerThreads(), chunks));
    NodeCounts peak;
    peak.leaves = satAdd(band.leaves, band.leaves / 4);
    peak.lowers = std::min(satMul(band.lowers, 3), satMul(band.lowers, trees));
    peak.uppers = satMul(band.uppers, trees);
    return satAdd(treeBytes<openvdb::FloatTree>(peak), satMul(band.leaves, sizeof(void*)));
}

std::uint64_t estimateBccLevelSetSphereBytes(double radius, const openvdb::Vec3d& center,
    double spacing, double halfWidth, const openvdb::Vec3d& origin)
{
    if (!sphereArgumentsValid(radius, spacing, halfWidth)) return 0;
    const double r = radius / spacing;
    if (r > 1e12) return kMax;
    U64 bytes = 0;
    for (double offset : {0.0, 0.5}) {
        // The sphere's centre in each lattice's index space, as Synthetic.cc places it.
        const NodeCounts band =
            shellNodes((center - origin) / spacing - Vec3d(offset), r, halfWidth);
        bytes = satAdd(bytes, treeBytes<openvdb::FloatTree>(band));
        // Leaf lists: a vector per 8×8 column of leaves over the sphere's box, and a pointer
        // per leaf in it and in the flood fill's leaf list.
        const U64 columns = fromDouble(std::pow(2.0 * (r + halfWidth) / 8.0 + 2.0, 2.0));
        bytes = satAdd(bytes,
            satAdd(satMul(columns, 3 * sizeof(void*)), satMul(band.leaves, 2 * sizeof(void*))));
    }
    return bytes;
}

template <typename TreeT>
std::uint64_t estimateResampleToBccBytes(
    const openvdb::Grid<TreeT>& input, const ResampleOptions& options)
{
    const CoordBBox active = input.evalActiveVoxelBoundingBox();
    if (active.empty()) return 0;
    const BccBox box = bccBoxForCartesianBox(active);
    U64 trees = 0, transient = 0;
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        const CoordBBox& latticeBox = l == Lattice::Primary ? box.primary : box.secondary;
        if (options.clipToBox && latticeBox.empty()) continue;
        CandidateCounter<TreeT> c;
        c.radius = supportRadius(options);
        c.ratio = kSqrt2;
        c.outOffset = l == Lattice::Primary ? 0.0 : 0.5;
        c.clip = options.clipToBox ? &latticeBox : nullptr;
        c.inputs = {{&input.tree(), 0.0}};
        const auto r = c.count();
        // The first lattice's output is kept while the second is computed.
        trees = satAdd(trees, treeBytes<TreeT>(r.nodes));
        transient = std::max(transient, resampleTransientBytes(r, 1));
    }
    return satAdd(satAdd(trees, transient), resampleScratchBytes());
}

template <typename TreeT>
std::uint64_t estimateResampleToCartesianBytes(
    const BccGrid<TreeT>& input, const ResampleOptions& options)
{
    const BccBox in{
        input.activeIndexBBox(Lattice::Primary), input.activeIndexBBox(Lattice::Secondary)};
    if (in.primary.empty() && in.secondary.empty()) return 0;
    CoordBBox clipBox = options.cartesianBox;
    if (clipBox.empty()) clipBox = cartesianBoxForBccBox(in);
    // Both lattices feed one set of output leaves.
    CandidateCounter<TreeT> c;
    c.radius = options.filter == ResampleFilter::Kaiser ? options.kaiserRadius : 1.0;
    c.ratio = 1.0 / kSqrt2;
    c.clip = options.clipToBox ? &clipBox : nullptr;
    c.inputs = {{&input.primary().tree(), 0.0}, {&input.secondary().tree(), 0.5}};
    const auto r = c.count();
    return satAdd(
        satAdd(treeBytes<TreeT>(r.nodes), resampleTransientBytes(r, 2)), resampleScratchBytes());
}

std::uint64_t estimateExtractionBytes(const ExtractionSize& size)
{
    const U64 points = size.points ? size.points : size.triangles;
    const U64 visited = size.blocksVisited;
    // The mesh, allocated once at its exact size, and the owned-edge ids (2 bytes per point,
    // in per-thread chunks that double).
    U64 bytes = satAdd(
        satMul(size.triangles, sizeof(openvdb::Vec3I)), satMul(points, sizeof(openvdb::Vec3s)));
    bytes = satAdd(bytes, satMul(points, 2 * sizeof(std::uint16_t)));
    // Scan (CellBlocks.h): per leaf its value pointer, range, bits and key, and the sort order;
    // per candidate block its key, 27 neighbours, region and range, and the dilation's copies.
    bytes = satAdd(bytes, satMul(size.leaves, 8 + 8 + 128 + 8 + 16 + 4 + 8));
    bytes = satAdd(bytes, satMul(size.blocks, 8 + 27 * 4 + 20 + 8 + 3 * 8 + 1 + 4));
    // Per visited block: keys and candidate (and their copies), row offsets (65 × 2) and row
    // starts (64 × 4), counts and triangle base.
    bytes = satAdd(bytes, satMul(visited, 4 * 16 + 8 + 130 + 256 + 16 + 8));
    // Per thread: the block scratch (~210 KiB) and the first chunk of ids (128 KiB).
    return satAdd(bytes, satMul(workerThreads(), U64(512) << 10));
}

ExtractionSize extractionSizeOf(const SweepCounts& counts, std::uint64_t inputLeaves)
{
    ExtractionSize s;
    s.triangles = counts.triangles.empty() ? 0 : counts.triangles[0];
    s.leaves = inputLeaves;
    s.blocks = counts.blocks;
    s.blocksVisited = counts.blocksVisited;
    return s;
}

template <typename TreeT>
std::uint64_t maxExtractionTriangles(const BccGrid<TreeT>& grid, Method method)
{
    const MethodShape& s = methodShape(method);
    U64 cells = 0;
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        cells = satAdd(cells, satMul(activeSampleBound(grid.grid(l).tree()), s.incidences[int(l)]));
    }
    return satMul(cells, s.maxTriangles);
}

std::uint64_t maxMarchingCubesTriangles(const openvdb::FloatGrid& grid)
{
    const MethodShape& s = methodShape(Method::MC);
    return satMul(satMul(activeSampleBound(grid.tree()), s.incidences[0]), s.maxTriangles);
}

template <typename TreeT>
std::uint64_t checkExtractionMemory(
    const BccGrid<TreeT>& grid, double isovalue, Method method, const ExtractionOptions& options)
{
    const U64 leaves = U64(grid.primary().tree().leafCount()) + grid.secondary().tree().leafCount();
    return checkMeshing(leaves, maxExtractionTriangles(grid, method), methodName(method), isovalue,
        [&] { return sweepIsovalues(grid, method, {isovalue}, options); });
}

std::uint64_t checkMarchingCubesMemory(
    const openvdb::FloatGrid& grid, double isovalue, const ExtractionOptions& options)
{
    return checkMeshing(U64(grid.tree().leafCount()), maxMarchingCubesTriangles(grid), "mc",
        isovalue, [&] { return sweepIsovaluesCartesian(grid, {isovalue}, options); });
}

template std::uint64_t estimateResampleToBccBytes<openvdb::FloatTree>(
    const openvdb::FloatGrid&, const ResampleOptions&);
template std::uint64_t estimateResampleToBccBytes<openvdb::DoubleTree>(
    const openvdb::DoubleGrid&, const ResampleOptions&);
template std::uint64_t estimateResampleToCartesianBytes<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, const ResampleOptions&);
template std::uint64_t estimateResampleToCartesianBytes<openvdb::DoubleTree>(
    const BccGrid<openvdb::DoubleTree>&, const ResampleOptions&);
template std::uint64_t maxExtractionTriangles<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, Method);
template std::uint64_t checkExtractionMemory<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, double, Method, const ExtractionOptions&);

} // namespace bccvdb

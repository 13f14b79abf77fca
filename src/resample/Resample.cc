// Resample.cc: Cartesian ↔ BCC resampling. Both lattices are tensor-product grids, so every
// kernel that factors per axis is applied as three 1D passes over leaf-sized blocks, with the 1D
// weights of every output index precomputed once per axis. Work and memory follow the active
// input: only output leaves within a kernel radius of active input are visited.
#include <bccvdb/resample/Resample.h>
#include <bccvdb/resample/BccLeafResampler.h>

#include <bccvdb/core/DelaunayTetrahedron.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/core/Synthetic.h> // signedFloodFill of a BCC volume
#include <bccvdb/core/TreeMemory.h>
#include <bccvdb/core/Vocabulary.h>

#include <openvdb/tree/LeafManager.h>
#include <openvdb/tree/ValueAccessor.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <sstream>
#include <vector>

namespace bccvdb {

namespace {

using openvdb::Coord;
using openvdb::CoordBBox;
using openvdb::Vec3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kSqrt2 = 1.41421356237309504880;
constexpr int kMaxTaps = 16; // 2·τ for the largest allowed radius τ = 8
constexpr int kLeafDim = 8;
constexpr int kLeafSize = kLeafDim * kLeafDim * kLeafDim;

// ---------------------------------------------------------------------------------------------
// Exact floor/ceil of x·√2 and x/√2 for integers (the paper's dimensions must not depend on
// rounding: 256/√2 = 181.02 and 256·√2 = 362.04 are close to integers).

std::uint64_t isqrt(std::uint64_t n)
{
    auto r = std::uint64_t(std::sqrt(static_cast<long double>(n)));
    while (static_cast<unsigned __int128>(r) * r > n)
        --r;
    while (static_cast<unsigned __int128>(r + 1) * (r + 1) <= n)
        ++r;
    return r;
}

std::int64_t floorDiv(std::int64_t a, std::int64_t b) // b > 0
{
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/// floor(x·√2); 2x² is never a perfect square for x ≠ 0, so √(2x²) is never an integer.
std::int64_t floorMulSqrt2(std::int64_t x)
{
    if (x == 0) return 0;
    const auto ax = std::uint64_t(x < 0 ? -x : x);
    const auto r = std::int64_t(isqrt(2 * ax * ax));
    return x > 0 ? r : -(r + 1);
}
/// floor(x/√2) = floor(floor(x·√2)/2).
std::int64_t floorDivSqrt2(std::int64_t x)
{
    return floorDiv(floorMulSqrt2(x), 2);
}

/// floor(v) where v = x·s is computed in double: a v within 1e-9 (relative) of an integer is
/// that integer, so that exact multiples (scale 1, 2, 0.5) land on their integers.
std::int64_t tolerantFloor(double v)
{
    const double r = std::round(v);
    if (std::abs(v - r) <= 1e-9 * std::max(1.0, std::abs(v))) return std::int64_t(r);
    return std::int64_t(std::floor(v));
}

/// A ratio of spacings the resampler accepts: in [kMinBccScale, kMaxBccScale].
double checkedScale(double s)
{
    if (!(s >= kMinBccScale && s <= kMaxBccScale)) {
        std::ostringstream os;
        os << "the BCC spacing must be between h/8 and 8h (scale in [0.125, 8]), got scale " << s;
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    return s;
}

/// The ratio s = T/h of the two lattices' spacings, with the floors and ceilings of x·s and x/s
/// the index boxes need: in exact integer arithmetic for s = √2 (the paper's density, and the
/// default), in tolerant double arithmetic for any other s.
struct LatticeScale {
    double s;
    bool sqrt2;
    explicit LatticeScale(double scale) : s(scale), sqrt2(scale == kSqrt2) {}
    std::int64_t floorTimes(std::int64_t x) const { return sqrt2 ? floorMulSqrt2(x) : tolerantFloor(double(x) * s); }
    std::int64_t ceilTimes(std::int64_t x) const { return -floorTimes(-x); }
    std::int64_t floorOver(std::int64_t x) const { return sqrt2 ? floorDivSqrt2(x) : tolerantFloor(double(x) / s); }
    std::int64_t ceilOver(std::int64_t x) const { return -floorOver(-x); }
};

// ---------------------------------------------------------------------------------------------
// Kernels and 1D weight tables

double besselI0(double x)
{
    // Power series Σ ((x/2)^k / k!)²; converges quickly for the arguments used (|x| ≲ 30).
    const double q = 0.25 * x * x;
    double term = 1.0, sum = 1.0;
    for (int k = 1; k < 500; ++k) {
        term *= q / (double(k) * double(k));
        sum += term;
        if (term < 1e-17 * sum) break;
    }
    return sum;
}

struct Kernel {
    ResampleFilter filter = ResampleFilter::Kaiser;
    double radius = 3.0;
    double alpha = 8.93;

    /// Half-width of the support in input spacings (a superset for nearest).
    double supportRadius() const
    {
        switch (filter) {
        case ResampleFilter::Nearest:
            return 0.5;
        case ResampleFilter::Linear:
            return 1.0;
        case ResampleFilter::Kaiser:
            return radius;
        }
        return radius;
    }
};

/// @brief The 1D taps of every output index o in [first, first+size) along one axis, where
/// output o lies at input index position u(o) = (o + outOffset)·ratio − inOffset.
struct AxisTable {
    int first = 0;
    int size = 0;
    std::vector<int> start;           ///< input index of the first tap
    std::vector<int> count;           ///< number of taps (all inside the kernel's support)
    std::vector<double> weight;       ///< kMaxTaps per entry, summing to 1

    int entry(int o) const { return o - first; }
    const double* weights(int e) const { return &weight[size_t(e) * kMaxTaps]; }
};

AxisTable makeAxisTable(
    int first, int last, double ratio, double outOffset, double inOffset, const Kernel& kernel)
{
    AxisTable t;
    t.first = first;
    t.size = last - first + 1;
    t.start.resize(size_t(t.size));
    t.count.resize(size_t(t.size));
    t.weight.assign(size_t(t.size) * kMaxTaps, 0.0);
    for (int e = 0; e < t.size; ++e) {
        const double u = (double(first + e) + outOffset) * ratio - inOffset;
        double* w = &t.weight[size_t(e) * kMaxTaps];
        const int n = int(std::floor(u + 0.5));
        switch (kernel.filter) {
        case ResampleFilter::Nearest:
            t.start[size_t(e)] = n;
            t.count[size_t(e)] = 1;
            w[0] = 1.0;
            break;
        case ResampleFilter::Linear: {
            const int n0 = int(std::floor(u));
            const double f = u - n0;
            t.start[size_t(e)] = n0;
            if (f == 0.0) {
                t.count[size_t(e)] = 1;
                w[0] = 1.0;
            } else {
                t.count[size_t(e)] = 2;
                w[0] = 1.0 - f;
                w[1] = f;
            }
            break;
        }
        case ResampleFilter::Kaiser: {
            // Taps n with |u − n| < τ.
            const int n0 = int(std::floor(u - kernel.radius)) + 1;
            const int n1 = int(std::ceil(u + kernel.radius)) - 1;
            t.start[size_t(e)] = n0;
            t.count[size_t(e)] = n1 - n0 + 1;
            double sum = 0.0;
            for (int m = n0; m <= n1; ++m) {
                w[m - n0] = kaiserWindowedSinc(u - m, kernel.radius, kernel.alpha);
                sum += w[m - n0];
            }
            for (int m = 0; m < t.count[size_t(e)]; ++m)
                w[m] /= sum;
            break;
        }
        }
    }
    return t;
}

// ---------------------------------------------------------------------------------------------
// Per-leaf accumulation

/// What one output leaf gathers before it is written: the weighted sum, whether any active
/// input was read, and (pointwise BCC → Cartesian only) the nearest sample's value and distance.
struct LeafAccum {
    std::array<double, kLeafSize> sum;
    std::array<std::uint8_t, kLeafSize> active;
    std::array<double, kLeafSize> nearestValue;
    std::array<double, kLeafSize> nearestDist2;

    void reset()
    {
        sum.fill(0.0);
        active.fill(0);
        nearestValue.fill(0.0);
        nearestDist2.fill(std::numeric_limits<double>::max());
    }
};

/// Scratch space of one task, reused for all its leaves.
template <typename ValueT> struct Scratch {
    std::vector<ValueT> values;
    std::vector<std::uint8_t> on;
    std::vector<double> c1, c2;
    std::vector<std::uint8_t> a1, a2;
};

/// @brief Copy the input values and active states of an index box into dense arrays
/// (x-major, z fastest), reading whole leaves where they exist and tile or background values
/// where they do not.
template <typename AccessorT, typename ValueT>
void gatherBlock(AccessorT& acc, const CoordBBox& box, std::vector<ValueT>& values,
    std::vector<std::uint8_t>& on)
{
    const Coord dim = box.dim();
    const int ny = dim.y(), nz = dim.z();
    values.resize(size_t(dim.x()) * ny * nz);
    on.resize(values.size());
    const Coord lo = box.min(), hi = box.max();
    for (int lx = lo.x() & ~7; lx <= hi.x(); lx += 8) {
        for (int ly = lo.y() & ~7; ly <= hi.y(); ly += 8) {
            for (int lz = lo.z() & ~7; lz <= hi.z(); lz += 8) {
                const Coord origin(lx, ly, lz);
                const int x0 = std::max(lx, lo.x()), x1 = std::min(lx + 7, hi.x());
                const int y0 = std::max(ly, lo.y()), y1 = std::min(ly + 7, hi.y());
                const int z0 = std::max(lz, lo.z()), z1 = std::min(lz + 7, hi.z());
                const auto* leaf = acc.probeConstLeaf(origin);
                if (leaf) {
                    const ValueT* data = leaf->buffer().data();
                    const auto& mask = leaf->getValueMask();
                    for (int x = x0; x <= x1; ++x) {
                        for (int y = y0; y <= y1; ++y) {
                            size_t dst = (size_t(x - lo.x()) * ny + size_t(y - lo.y())) * nz +
                                         size_t(z0 - lo.z());
                            for (int z = z0; z <= z1; ++z, ++dst) {
                                const openvdb::Index n = ((x & 7) << 6) | ((y & 7) << 3) | (z & 7);
                                values[dst] = data[n];
                                on[dst] = mask.isOn(n) ? 1 : 0;
                            }
                        }
                    }
                } else {
                    const ValueT v = acc.getValue(origin);
                    const std::uint8_t a = acc.isValueOn(origin) ? 1 : 0;
                    for (int x = x0; x <= x1; ++x) {
                        for (int y = y0; y <= y1; ++y) {
                            size_t dst = (size_t(x - lo.x()) * ny + size_t(y - lo.y())) * nz +
                                         size_t(z0 - lo.z());
                            for (int z = z0; z <= z1; ++z, ++dst) {
                                values[dst] = v;
                                on[dst] = a;
                            }
                        }
                    }
                }
            }
        }
    }
}

/// @brief Add `scale ×` the separable resampling of one cubic input lattice to the output
/// leaf at @a origin: x pass, y pass, z pass over the gathered block. Activity is propagated
/// through the same passes (an output is active when any tap of its support is).
template <typename AccessorT, typename ValueT>
void accumulateSeparable(AccessorT& acc, const std::array<const AxisTable*, 3>& tables,
    const Coord& origin, double scale, LeafAccum& out, Scratch<ValueT>& s)
{
    std::array<int, 3> e0{}, lo{}, hi{}, n{};
    for (int a = 0; a < 3; ++a) {
        const AxisTable& t = *tables[a];
        e0[a] = t.entry(origin[a]);
        lo[a] = t.start[size_t(e0[a])];
        hi[a] = lo[a];
        for (int q = 0; q < kLeafDim; ++q) {
            const size_t e = size_t(e0[a] + q);
            lo[a] = std::min(lo[a], t.start[e]);
            hi[a] = std::max(hi[a], t.start[e] + t.count[e] - 1);
        }
        n[a] = hi[a] - lo[a] + 1;
    }
    gatherBlock(
        acc, CoordBBox(Coord(lo[0], lo[1], lo[2]), Coord(hi[0], hi[1], hi[2])), s.values, s.on);
    const size_t ny = size_t(n[1]), nz = size_t(n[2]), nyz = ny * nz;

    // x pass: c1[q][y][z] for the 8 output x of the leaf.
    const AxisTable& tx = *tables[0];
    s.c1.assign(kLeafDim * nyz, 0.0);
    s.a1.assign(kLeafDim * nyz, 0);
    for (int q = 0; q < kLeafDim; ++q) {
        const size_t e = size_t(e0[0] + q);
        const double* w = tx.weights(int(e));
        double* c = &s.c1[size_t(q) * nyz];
        std::uint8_t* ca = &s.a1[size_t(q) * nyz];
        for (int t = 0; t < tx.count[e]; ++t) {
            const size_t src = size_t(tx.start[e] + t - lo[0]) * nyz;
            const ValueT* v = &s.values[src];
            const std::uint8_t* va = &s.on[src];
            const double wt = w[t];
            for (size_t i = 0; i < nyz; ++i) {
                c[i] += wt * double(v[i]);
                ca[i] |= va[i];
            }
        }
    }
    // y pass: c2[q][r][z].
    const AxisTable& ty = *tables[1];
    s.c2.assign(kLeafDim * kLeafDim * nz, 0.0);
    s.a2.assign(kLeafDim * kLeafDim * nz, 0);
    for (int q = 0; q < kLeafDim; ++q) {
        for (int r = 0; r < kLeafDim; ++r) {
            const size_t e = size_t(e0[1] + r);
            const double* w = ty.weights(int(e));
            double* c = &s.c2[(size_t(q) * kLeafDim + r) * nz];
            std::uint8_t* ca = &s.a2[(size_t(q) * kLeafDim + r) * nz];
            for (int t = 0; t < ty.count[e]; ++t) {
                const size_t src = size_t(q) * nyz + size_t(ty.start[e] + t - lo[1]) * nz;
                const double wt = w[t];
                for (size_t i = 0; i < nz; ++i) {
                    c[i] += wt * s.c1[src + i];
                    ca[i] |= s.a1[src + i];
                }
            }
        }
    }
    // z pass, straight into the leaf's offset order (x << 6 | y << 3 | z).
    const AxisTable& tz = *tables[2];
    for (int q = 0; q < kLeafDim; ++q) {
        for (int r = 0; r < kLeafDim; ++r) {
            const size_t row = (size_t(q) * kLeafDim + r) * nz;
            for (int p = 0; p < kLeafDim; ++p) {
                const size_t e = size_t(e0[2] + p);
                const double* w = tz.weights(int(e));
                const size_t src = row + size_t(tz.start[e] - lo[2]);
                double v = 0.0;
                std::uint8_t a = 0;
                for (int t = 0; t < tz.count[e]; ++t) {
                    v += w[t] * s.c2[src + size_t(t)];
                    a |= s.a2[src + size_t(t)];
                }
                const int offset = (q << 6) | (r << 3) | p;
                out.sum[size_t(offset)] += scale * v;
                out.active[size_t(offset)] |= a;
            }
        }
    }
}

/// @brief BCC → Cartesian, linear on the Delaunay tetrahedra or nearest sample, one leaf.
/// Positions are in primary index space: voxel j lies at x = j/s (s = T/h).
template <typename AccessorT>
void accumulateBccPointwise(AccessorT& primary, AccessorT& secondary, ResampleFilter filter, double scale,
    const Coord& origin, LeafAccum& out)
{
    for (int q = 0; q < kLeafDim; ++q) {
        for (int r = 0; r < kLeafDim; ++r) {
            for (int p = 0; p < kLeafDim; ++p) {
                const int offset = (q << 6) | (r << 3) | p;
                const Vec3d x(double(origin.x() + q) / scale, double(origin.y() + r) / scale,
                    double(origin.z() + p) / scale);
                // Nearest sample of either lattice (also the value of inactive outputs).
                const Coord np(int(std::floor(x.x() + 0.5)), int(std::floor(x.y() + 0.5)),
                    int(std::floor(x.z() + 0.5)));
                const Coord ns(
                    int(std::floor(x.x())), int(std::floor(x.y())), int(std::floor(x.z())));
                const double dp = (x - np.asVec3d()).lengthSqr();
                const double ds = (x - ns.asVec3d() - Vec3d(0.5)).lengthSqr();
                const bool primaryNearer = dp <= ds;
                out.nearestDist2[size_t(offset)] = std::min(dp, ds);
                out.nearestValue[size_t(offset)] =
                    primaryNearer ? double(primary.getValue(np)) : double(secondary.getValue(ns));
                if (filter == ResampleFilter::Nearest) {
                    out.sum[size_t(offset)] = out.nearestValue[size_t(offset)];
                    out.active[size_t(offset)] =
                        primaryNearer ? primary.isValueOn(np) : secondary.isValueOn(ns);
                    continue;
                }
                // The Delaunay tetrahedron holding x, and x's barycentric weights in it.
                const DelaunayTetrahedron t = containingTetrahedron(x);
                double v = 0.0;
                bool on = false;
                for (int n = 0; n < 4; ++n) {
                    AccessorT& acc = t.vertices[size_t(n)].lattice == Lattice::Primary ? primary : secondary;
                    v += t.weights[size_t(n)] * double(acc.getValue(t.vertices[size_t(n)].ijk));
                    on = on || acc.isValueOn(t.vertices[size_t(n)].ijk);
                }
                out.sum[size_t(offset)] = v;
                out.active[size_t(offset)] = on ? 1 : 0;
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Input statistics, candidate leaves, output assembly

template <typename TreeT> struct InputStats {
    using ValueT = typename TreeT::ValueType;
    bool allInteger = true;
    double min = std::numeric_limits<double>::max();
    double max = std::numeric_limits<double>::lowest();
    bool any = false;

    void add(ValueT v)
    {
        const double d = double(v);
        if (std::isfinite(d) && d != std::floor(d)) allInteger = false;
        if (!std::isfinite(d)) allInteger = false;
        min = std::min(min, d);
        max = std::max(max, d);
        any = true;
    }
    void join(const InputStats& o)
    {
        allInteger = allInteger && o.allInteger;
        min = std::min(min, o.min);
        max = std::max(max, o.max);
        any = any || o.any;
    }
};

template <typename TreeT> InputStats<TreeT> activeValueStats(const TreeT& tree, bool threaded)
{
    using LeafT = typename TreeT::LeafNodeType;
    std::vector<const LeafT*> leaves;
    tree.getNodes(leaves);
    auto body = [&](const tbb::blocked_range<size_t>& r, InputStats<TreeT> st) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
            for (auto it = leaves[i]->cbeginValueOn(); it; ++it)
                st.add(*it);
        }
        return st;
    };
    InputStats<TreeT> stats;
    if (threaded) {
        stats = tbb::parallel_reduce(tbb::blocked_range<size_t>(0, leaves.size(), 64), stats, body,
            [](InputStats<TreeT> a, const InputStats<TreeT>& b) {
                a.join(b);
                return a;
            });
    } else {
        stats = body(tbb::blocked_range<size_t>(0, leaves.size()), stats);
    }
    // Active tiles above the leaf level.
    auto it = tree.cbeginValueOn();
    it.setMaxDepth(TreeT::ValueOnCIter::LEAF_DEPTH - 1);
    for (; it; ++it)
        stats.add(*it);
    return stats;
}

/// Index boxes of the active input: one per leaf with active voxels, one per active tile.
template <typename TreeT> void activeRegions(const TreeT& tree, std::vector<CoordBBox>& boxes)
{
    using LeafT = typename TreeT::LeafNodeType;
    std::vector<const LeafT*> leaves;
    tree.getNodes(leaves);
    for (const LeafT* leaf : leaves) {
        if (leaf->isEmpty()) continue;
        CoordBBox b;
        leaf->evalActiveBoundingBox(b, /*visitVoxels=*/true);
        if (!b.empty()) boxes.push_back(b);
    }
    auto it = tree.cbeginValueOn();
    it.setMaxDepth(TreeT::ValueOnCIter::LEAF_DEPTH - 1);
    for (; it; ++it) {
        CoordBBox b;
        it.getBoundingBox(b);
        boxes.push_back(b);
    }
}

/// Output indices o with u(o) = (o + outOffset)·ratio − inOffset within [lo − R, hi + R], padded
/// by one: a superset, the exact support test is done per sample.
std::pair<int, int> outputRange(
    int lo, int hi, double R, double ratio, double outOffset, double inOffset)
{
    const double o0 = (lo - R + inOffset) / ratio - outOffset;
    const double o1 = (hi + R + inOffset) / ratio - outOffset;
    return {int(std::floor(o0)) - 1, int(std::ceil(o1)) + 1};
}

/// Origins of the output leaves that may hold active samples (sorted, unique).
std::vector<Coord> candidateLeaves(const std::vector<CoordBBox>& regions, double R, double ratio,
    double outOffset, double inOffset, const CoordBBox* clip)
{
    std::vector<Coord> origins;
    for (const CoordBBox& b : regions) {
        Coord lo, hi;
        for (int a = 0; a < 3; ++a) {
            const auto r = outputRange(b.min()[a], b.max()[a], R, ratio, outOffset, inOffset);
            lo[a] = r.first;
            hi[a] = r.second;
            if (clip) {
                lo[a] = std::max(lo[a], clip->min()[a]);
                hi[a] = std::min(hi[a], clip->max()[a]);
            }
        }
        if (lo.x() > hi.x() || lo.y() > hi.y() || lo.z() > hi.z()) continue;
        for (int x = lo.x() & ~7; x <= hi.x(); x += 8) {
            for (int y = lo.y() & ~7; y <= hi.y(); y += 8) {
                for (int z = lo.z() & ~7; z <= hi.z(); z += 8)
                    origins.emplace_back(x, y, z);
            }
        }
    }
    std::sort(origins.begin(), origins.end());
    origins.erase(std::unique(origins.begin(), origins.end()), origins.end());
    return origins;
}

/// Index range of the candidate leaves along one axis (for the weight tables).
std::pair<int, int> leafSpan(const std::vector<Coord>& origins, int axis)
{
    int lo = std::numeric_limits<int>::max(), hi = std::numeric_limits<int>::lowest();
    for (const Coord& c : origins) {
        lo = std::min(lo, c[axis]);
        hi = std::max(hi, c[axis] + kLeafDim - 1);
    }
    return {lo, hi};
}

struct Rounding {
    bool enabled = false;
    double min = 0.0, max = 0.0;
};

/// @brief Build the output leaf from an accumulated leaf, or nullptr if no sample is active.
/// Its inactive samples hold the background: a value that looks like data there would be read by
/// every cell that reaches the leaf's edge (an extractor reads inactive vertices' values), and
/// would leave the surface of an object that meets the box open there.
template <typename LeafT>
LeafT* makeLeaf(const Coord& origin, const LeafAccum& acc, const CoordBBox* clip,
    const Rounding& rounding, typename LeafT::ValueType background)
{
    using ValueT = typename LeafT::ValueType;
    LeafT* leaf = nullptr;
    for (int n = 0; n < kLeafSize; ++n) {
        const Coord ijk = origin + Coord(n >> 6, (n >> 3) & 7, n & 7);
        if (!acc.active[size_t(n)] || (clip && !clip->isInside(ijk))) continue;
        if (!leaf) leaf = new LeafT(origin, background, false);
        double v = acc.sum[size_t(n)];
        if (rounding.enabled) v = std::min(rounding.max, std::max(rounding.min, std::round(v)));
        leaf->setValueOn(openvdb::Index(n), ValueT(v));
    }
    return leaf;
}

template <typename BodyT> void forEachIndex(size_t count, bool threaded, const BodyT& body)
{
    if (threaded) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 4), body);
    } else {
        // In pieces, as the threaded loop, so that progress is reported as it goes.
        for (size_t b = 0; b < count; b += 64) body(tbb::blocked_range<size_t>(b, std::min(count, b + 64)));
    }
}

/// The output leaves of one pass, owned until they are inserted (so that an interrupted or
/// failed pass frees what it made).
template <typename LeafT> using OutputLeaves = std::vector<std::unique_ptr<LeafT>>;

template <typename TreeT>
void insertLeaves(TreeT& tree, OutputLeaves<typename TreeT::LeafNodeType>& leaves)
{
    for (auto& leaf : leaves) {
        if (!leaf) continue;
        tree.addLeaf(leaf.get()); // the tree owns it from here (addLeaf may throw bad_alloc first)
        leaf.release();
    }
    leaves.clear();
}

/// @brief Copy what describes the data from @a src to @a dst: its grid class, units, vector
/// type and user metadata; not its name, OpenVDB's per-file statistics (file_*), nor BCC tags.
void copyDescription(const openvdb::GridBase& src, openvdb::GridBase& dst)
{
    for (auto it = src.beginMeta(); it != src.endMeta(); ++it) {
        const std::string& key = it->first;
        if (key == openvdb::GridBase::META_GRID_NAME || key.compare(0, 5, "file_") == 0 ||
            key == kBccLatticeMeta || key == kBccVolumeMeta) {
            continue;
        }
        dst.insertMeta(key, *it->second);
    }
}

// ---------------------------------------------------------------------------------------------
// The plan: which output leaves each output tree may get, computed once, then checked against the
// memory bound (MemoryBudget.h) and executed. Its estimate counts what executing it allocates.

/// Distinct aligned blocks of 2^log2 voxels per side among leaf origins.
std::uint64_t distinctBlocks(const std::vector<Coord>& origins, int log2)
{
    std::vector<Coord> b;
    b.reserve(origins.size());
    for (const Coord& c : origins) b.emplace_back(c.x() >> log2, c.y() >> log2, c.z() >> log2);
    std::sort(b.begin(), b.end());
    return std::uint64_t(std::unique(b.begin(), b.end()) - b.begin());
}

/// @brief Peak heap of building one output tree from its candidate leaves: every candidate
/// may become a leaf, under the internal nodes the candidates need; the leaf pointers; and
/// @a tableSets weight tables (AxisTable) over the candidates' span on each axis.
template <typename TreeT>
std::uint64_t outputTreeBytes(const std::vector<Coord>& origins, int tableSets)
{
    using LeafT = typename TreeT::LeafNodeType;
    if (origins.empty()) return 0;
    const TreeNodeCounts nodes{origins.size(), distinctBlocks(origins, 7), distinctBlocks(origins, 12)};
    std::uint64_t bytes = saturatingAdd(treeBytes<TreeT>(nodes), saturatingMul(origins.size(), sizeof(LeafT*)));
    std::uint64_t span = 0;
    for (int a = 0; a < 3; ++a) {
        const auto r = leafSpan(origins, a);
        span += std::uint64_t(r.second - r.first + 1);
    }
    const std::uint64_t perEntry = 2 * sizeof(int) + kMaxTaps * sizeof(double);
    return saturatingAdd(bytes, saturatingMul(span, std::uint64_t(tableSets) * perEntry));
}

/// @brief Per worker thread: its LeafAccum and the Scratch of accumulateSeparable, whose
/// gathered block spans a leaf of outputs plus the kernel's support on each axis.
template <typename ValueT> std::uint64_t workerBytes(double ratio, double radius)
{
    const std::uint64_t side = std::uint64_t(std::ceil(kLeafDim * ratio + 2.0 * radius)) + 2;
    const std::uint64_t block = side * side * side;
    const std::uint64_t perThread = sizeof(LeafAccum) + sizeof(Scratch<ValueT>) +
                                    block * (sizeof(ValueT) + 1) + // values, on
                                    2 * kLeafDim * side * side * (sizeof(double) + 1); // c1/a1, c2/a2
    return saturatingMul(std::uint64_t(std::max(1, tbb::this_task_arena::max_concurrency())), perThread);
}

/// The BCC spacing over the Cartesian one for resampleToBcc: spacing/h when spacing= is given,
/// else scale.
double bccScale(const ResampleOptions& options, double h)
{
    if (options.spacing < 0.0 || std::isnan(options.spacing)) {
        OPENVDB_THROW(openvdb::ValueError, "the BCC spacing must be positive (or 0 for scale=)");
    }
    return checkedScale(options.spacing > 0.0 ? options.spacing / h : options.scale);
}

/// The same ratio for resampleToCartesian, from the BCC spacing T.
double cartesianScale(const ResampleOptions& options, double T)
{
    if (options.spacing < 0.0 || std::isnan(options.spacing)) {
        OPENVDB_THROW(openvdb::ValueError, "the Cartesian spacing must be positive (or 0 for scale=)");
    }
    return checkedScale(options.spacing > 0.0 ? T / options.spacing : options.scale);
}

Kernel checkedKernel(const ResampleOptions& options)
{
    Kernel k;
    k.filter = options.filter;
    k.radius = options.kaiserRadius;
    k.alpha = options.kaiserAlpha;
    if (k.filter == ResampleFilter::Kaiser) {
        if (!(k.radius >= 1.0 && k.radius <= kMaxTaps / 2)) {
            std::ostringstream os;
            os << "Kaiser window radius must lie in [1, " << kMaxTaps / 2 << "] samples, got "
               << k.radius;
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
        if (!(k.alpha > 0.0) || !std::isfinite(k.alpha)) {
            std::ostringstream os;
            os << "Kaiser window alpha must be positive, got " << k.alpha;
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
    }
    return k;
}

/// Voxel size of a uniform, axis-aligned linear transform; throws otherwise.
double axisAlignedVoxelSize(const openvdb::math::Transform& xform, const char* what)
{
    const Vec3d o = xform.indexToWorld(Vec3d(0.0));
    const double h = (xform.indexToWorld(Vec3d(1, 0, 0)) - o).length();
    bool ok = xform.isLinear() && h > 0.0 && std::isfinite(h);
    for (int a = 0; ok && a < 3; ++a) {
        Vec3d e(0.0), expect(0.0);
        e[a] = 1.0;
        expect[a] = h;
        ok = (xform.indexToWorld(e) - o - expect).length() <= 1e-9 * h;
    }
    if (!ok) {
        std::ostringstream os;
        os << "resampling needs a uniform, axis-aligned linear transform on the " << what
           << " grid; its voxel size is " << xform.voxelSize();
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    return h;
}

/// "'name' (AxBxC voxels)" for messages.
std::string gridText(const std::string& name, const CoordBBox& box, const char* unit)
{
    std::ostringstream os;
    os << "'" << (name.empty() ? "unnamed" : name) << "' (";
    if (box.empty()) {
        os << "empty)";
    } else {
        os << box.dim().x() << "x" << box.dim().y() << "x" << box.dim().z() << " " << unit << ")";
    }
    return os.str();
}

Rounding roundingFor(const ResampleOptions& options, bool detectedInteger, double lo, double hi)
{
    Rounding r;
    r.enabled = options.integerValues == IntegerValues::Yes ||
                (options.integerValues == IntegerValues::Detect && detectedInteger);
    r.min = lo;
    r.max = hi;
    return r;
}

} // namespace

const std::vector<ResampleFilter>& allResampleFilters()
{
    static const std::vector<ResampleFilter> all = {
        ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser};
    return all;
}

const char* resampleFilterName(ResampleFilter f)
{
    switch (f) {
    case ResampleFilter::Nearest: return "nearest";
    case ResampleFilter::Linear: return "linear";
    case ResampleFilter::Kaiser: return "kaiser";
    }
    return "?";
}

bool parseResampleFilter(const std::string& name, ResampleFilter& out)
{
    return parseName(allResampleFilters(), resampleFilterName, name, out);
}

std::string resampleFilterNames()
{
    std::string out;
    for (const std::string& n : namesOf(allResampleFilters(), resampleFilterName)) out += (out.empty() ? "" : ", ") + n;
    return out;
}

double kaiserWindowedSinc(double d, double radius, double alpha)
{
    const double ad = std::abs(d);
    if (ad >= radius) return 0.0;
    const double sinc = ad < 1e-12 ? 1.0 : std::sin(kPi * ad) / (kPi * ad);
    const double q = ad / radius;
    return sinc * besselI0(alpha * std::sqrt(1.0 - q * q)) / besselI0(alpha);
}

openvdb::Coord bccDimensions(const openvdb::Coord& d, double scale)
{
    const LatticeScale sc(checkedScale(scale));
    // Planes are T/2 apart: floor(2Z/s) of them (floor(Z·√2) at the default).
    return openvdb::Coord(int(sc.floorOver(d.x())), int(sc.floorOver(d.y())), int(sc.floorOver(2 * std::int64_t(d.z()))));
}

BccBox bccBoxForCartesianBox(const openvdb::CoordBBox& box, double scale)
{
    const LatticeScale sc(checkedScale(scale));
    BccBox out;
    if (box.empty()) return out;
    const Coord a = box.min(), b = box.max();
    const int x0 = int(sc.ceilOver(a.x())), x1 = int(sc.floorOver(std::int64_t(b.x()) + 1)) - 1;
    const int y0 = int(sc.ceilOver(a.y())), y1 = int(sc.floorOver(std::int64_t(b.y()) + 1)) - 1;
    const std::int64_t kk0 = sc.ceilOver(2 * std::int64_t(a.z()));
    const std::int64_t kk1 = sc.floorOver(2 * (std::int64_t(b.z()) + 1)) - 1;
    // Plane kk: primary k = kk/2 (kk even), secondary k = (kk−1)/2 (kk odd).
    const int p0 = int(-floorDiv(-kk0, 2)), p1 = int(floorDiv(kk1, 2));
    const int s0 = int(-floorDiv(-(kk0 - 1), 2)), s1 = int(floorDiv(kk1 - 1, 2));
    if (x0 <= x1 && y0 <= y1 && p0 <= p1)
        out.primary = CoordBBox(Coord(x0, y0, p0), Coord(x1, y1, p1));
    if (x0 <= x1 && y0 <= y1 && s0 <= s1) {
        out.secondary = CoordBBox(Coord(x0, y0, s0), Coord(x1, y1, s1));
    }
    return out;
}

openvdb::CoordBBox cartesianBoxForBccBox(const BccBox& box, double scale)
{
    const LatticeScale sc(checkedScale(scale));
    const bool hp = !box.primary.empty(), hs = !box.secondary.empty();
    if (!hp && !hs) return CoordBBox();
    Coord lo, hi;
    for (int a = 0; a < 2; ++a) {
        const int i0 = std::min(hp ? box.primary.min()[a] : std::numeric_limits<int>::max(),
            hs ? box.secondary.min()[a] : std::numeric_limits<int>::max());
        const int i1 = std::max(hp ? box.primary.max()[a] : std::numeric_limits<int>::lowest(),
            hs ? box.secondary.max()[a] : std::numeric_limits<int>::lowest());
        lo[a] = int(sc.ceilTimes(i0));
        hi[a] = int(sc.ceilTimes(std::int64_t(i1) + 1)) - 1;
    }
    std::int64_t kk0 = std::numeric_limits<std::int64_t>::max();
    std::int64_t kk1 = std::numeric_limits<std::int64_t>::lowest();
    if (hp) {
        kk0 = std::min<std::int64_t>(kk0, 2 * std::int64_t(box.primary.min().z()));
        kk1 = std::max<std::int64_t>(kk1, 2 * std::int64_t(box.primary.max().z()));
    }
    if (hs) {
        kk0 = std::min<std::int64_t>(kk0, 2 * std::int64_t(box.secondary.min().z()) + 1);
        kk1 = std::max<std::int64_t>(kk1, 2 * std::int64_t(box.secondary.max().z()) + 1);
    }
    // Plane kk lies at kk·s/2 voxels: ceil(kk·s/2) = ceil(ceil(kk·s)/2).
    lo[2] = int(-floorDiv(-sc.ceilTimes(kk0), 2));
    hi[2] = int(-floorDiv(-sc.ceilTimes(kk1 + 1), 2)) - 1;
    return CoordBBox(lo, hi);
}

// ---------------------------------------------------------------------------------------------
// BccLeafResampler (BccLeafResampler.h): the leaves of resampleToBcc, from any part of the input

void ResampleInputSummary::join(const ResampleInputSummary& o)
{
    if (!o.any) return;
    if (!any) {
        *this = o;
        return;
    }
    activeBox.expand(o.activeBox);
    allInteger = allInteger && o.allInteger;
    min = std::min(min, o.min);
    max = std::max(max, o.max);
}

template <typename TreeT> ResampleInputSummary summarizeResampleInput(const TreeT& tree, bool threaded)
{
    const InputStats<TreeT> stats = activeValueStats(tree, threaded);
    ResampleInputSummary s;
    if (!stats.any) return s;
    s.any = true;
    s.allInteger = stats.allInteger;
    s.min = stats.min;
    s.max = stats.max;
    tree.evalActiveVoxelBoundingBox(s.activeBox);
    return s;
}

template <typename TreeT>
BccLeafResampler<TreeT>::BccLeafResampler(const ResampleOptions& options, const openvdb::math::Transform& input,
    ValueT background, const ResampleInputSummary& whole)
    : mOptions(options), mBackground(background)
{
    checkedKernel(options);
    mVoxelSize = axisAlignedVoxelSize(input, "Cartesian input");
    mScale = bccScale(options, mVoxelSize);
    if (whole.any) {
        const BccBox box = bccBoxForCartesianBox(whole.activeBox, mScale);
        mClip[0] = box.primary;
        mClip[1] = box.secondary;
    }
    const double bg = double(background);
    const Rounding r = roundingFor(options, whole.allInteger && bg == std::floor(bg), whole.min, whole.max);
    mRound = r.enabled;
    mMin = r.min;
    mMax = r.max;
}

template <typename TreeT> BccGrid<TreeT> BccLeafResampler<TreeT>::emptyOutput(const openvdb::GridBase& input) const
{
    BccGrid<TreeT> out(mScale * mVoxelSize, input.transform().indexToWorld(Vec3d(0.0)), mBackground);
    if (!input.getName().empty()) out.setName(input.getName());
    copyDescription(input, out.primary());
    copyDescription(input, out.secondary());
    return out;
}

template <typename TreeT> const CoordBBox* BccLeafResampler<TreeT>::clip(Lattice l) const
{
    return mOptions.clipToBox ? &mClip[l == Lattice::Primary ? 0 : 1] : nullptr;
}

template <typename TreeT> bool BccLeafResampler<TreeT>::hasSamples(Lattice l) const
{
    return !mOptions.clipToBox || !mClip[l == Lattice::Primary ? 0 : 1].empty();
}

template <typename TreeT>
std::vector<Coord> BccLeafResampler<TreeT>::candidates(const TreeT& input, Lattice l) const
{
    if (!hasSamples(l)) return {};
    std::vector<CoordBBox> regions;
    activeRegions(input, regions);
    return candidateLeaves(regions, checkedKernel(mOptions).supportRadius(), mScale,
        l == Lattice::Primary ? 0.0 : 0.5, 0.0, clip(l));
}

template <typename TreeT>
std::pair<int, int> BccLeafResampler<TreeT>::inputReach(Lattice l, int x0, int x1) const
{
    // Output o lies at input position u = (o + offset)·s; its taps lie within the support radius
    // R of u (nearest: the voxel within ½; linear: floor(u) and floor(u) + 1), padded by one.
    const double offset = l == Lattice::Primary ? 0.0 : 0.5;
    const double R = checkedKernel(mOptions).supportRadius();
    const double u0 = (double(x0) + offset) * mScale, u1 = (double(x1 + kLeafDim - 1) + offset) * mScale;
    return {int(std::floor(u0 - R)) - 1, int(std::ceil(u1 + R)) + 1};
}

template <typename TreeT>
std::uint64_t BccLeafResampler<TreeT>::leavesBytes(const std::vector<Coord>& origins) const
{
    return saturatingAdd(outputTreeBytes<TreeT>(origins, 1),
        workerBytes<ValueT>(1.0 / mScale, checkedKernel(mOptions).supportRadius()));
}

template <typename TreeT>
void BccLeafResampler<TreeT>::makeLeaves(const TreeT& input, Lattice l, const std::vector<Coord>& origins,
    std::vector<std::unique_ptr<LeafT>>& out, Progress* progress) const
{
    out.clear();
    if (origins.empty()) return;
    const Kernel kernel = checkedKernel(mOptions);
    const double outOffset = l == Lattice::Primary ? 0.0 : 0.5;
    std::array<AxisTable, 3> tables;
    for (int a = 0; a < 3; ++a) {
        const auto span = leafSpan(origins, a);
        tables[a] = makeAxisTable(span.first, span.second, mScale, outOffset, 0.0, kernel);
    }
    const std::array<const AxisTable*, 3> t{&tables[0], &tables[1], &tables[2]};
    Rounding rounding;
    rounding.enabled = mRound;
    rounding.min = mMin;
    rounding.max = mMax;
    const CoordBBox* box = clip(l);
    out.resize(origins.size());
    forEachIndex(origins.size(), mOptions.threaded, [&](const tbb::blocked_range<size_t>& r) {
        openvdb::tree::ValueAccessor<const TreeT> acc(input);
        Scratch<ValueT> scratch;
        LeafAccum accum;
        for (size_t i = r.begin(); i != r.end(); ++i) {
            accum.reset();
            accumulateSeparable(acc, t, origins[i], 1.0, accum, scratch);
            out[i].reset(makeLeaf<LeafT>(origins[i], accum, box, rounding, mBackground));
        }
        if (progress) progress->advance(r.size());
    });
}

template class BccLeafResampler<openvdb::FloatTree>;
template class BccLeafResampler<openvdb::DoubleTree>;
template ResampleInputSummary summarizeResampleInput<openvdb::FloatTree>(const openvdb::FloatTree&, bool);
template ResampleInputSummary summarizeResampleInput<openvdb::DoubleTree>(const openvdb::DoubleTree&, bool);

namespace {

/// @brief What resampleToBcc will make: per output lattice the candidate leaves (clipped as
/// the output will be), and the peak heap of building both trees from them.
struct BccPlan {
    std::array<std::vector<Coord>, 2> origins; ///< per lattice, sorted
    std::uint64_t peakBytes = 0;
};

template <typename TreeT>
BccPlan planResampleToBcc(const openvdb::Grid<TreeT>& input, const BccLeafResampler<TreeT>& resampler)
{
    BccPlan plan;
    std::uint64_t trees = 0;
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        const size_t li = l == Lattice::Primary ? 0 : 1;
        plan.origins[li] = resampler.candidates(input.tree(), l);
        // Both trees are held at the end (with one lattice's tables, pointers and scratch, counted
        // twice).
        if (!plan.origins[li].empty()) trees = saturatingAdd(trees, resampler.leavesBytes(plan.origins[li]));
    }
    plan.peakBytes = trees;
    return plan;
}

/// The summary that fixes the clip box, without the values' pass (for the estimate alone).
ResampleInputSummary boxOnlySummary(const openvdb::GridBase& input)
{
    ResampleInputSummary s;
    s.activeBox = input.evalActiveVoxelBoundingBox();
    s.any = !s.activeBox.empty();
    return s;
}

} // namespace

template <typename TreeT>
std::uint64_t estimateResampleToBccBytes(const openvdb::Grid<TreeT>& input, const ResampleOptions& options)
{
    const BccLeafResampler<TreeT> resampler(options, input.transform(), input.background(), boxOnlySummary(input));
    return planResampleToBcc(input, resampler).peakBytes;
}

template <typename TreeT>
BccGrid<TreeT> resampleToBcc(const openvdb::Grid<TreeT>& input, const ResampleOptions& options)
{
    using LeafT = typename TreeT::LeafNodeType;
    const TreeT& in = input.tree();
    // The plan needs only the clip box; the values' pass waits until the plan fits.
    ResampleInputSummary whole = boxOnlySummary(input);
    BccLeafResampler<TreeT> resampler(options, input.transform(), in.background(), whole);
    const BccPlan plan = planResampleToBcc(input, resampler);
    checkAllocation(plan.peakBytes,
        "resampling " + gridText(input.getName(), input.evalActiveVoxelBoundingBox(), "voxels") +
            " to BCC");

    Progress progress(options.interrupter, "resampling to BCC");
    // The values' part of the summary (the box is the plan's).
    const InputStats<TreeT> stats = activeValueStats(in, options.threaded);
    whole.any = whole.any && stats.any;
    whole.allInteger = stats.allInteger;
    whole.min = stats.min;
    whole.max = stats.max;
    BccGrid<TreeT> out = resampler.emptyOutput(input);
    if (!whole.any) return out;
    resampler = BccLeafResampler<TreeT>(options, input.transform(), in.background(), whole);

    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        const size_t li = l == Lattice::Primary ? 0 : 1;
        const std::vector<Coord>& origins = plan.origins[li];
        if (origins.empty()) continue;
        progress.beginStage(li ? 0.5 : 0.05, li ? 0.95 : 0.5, origins.size());
        OutputLeaves<LeafT> leaves;
        resampler.makeLeaves(in, l, origins, leaves, &progress);
        insertLeaves(out.grid(l).tree(), leaves);
    }
    progress.beginStage(0.95, 1.0, 1);
    if (input.getGridClass() == openvdb::GRID_LEVEL_SET) signedFloodFill(out);
    return out;
}

namespace {

/// @brief What resampleToCartesian will make: the candidate leaves of its one output tree,
/// from both input lattices, and the peak heap of building it.
struct CartesianPlan {
    std::vector<Coord> origins;
    CoordBBox clip;
    std::uint64_t peakBytes = 0;
};

template <typename TreeT>
CartesianPlan planResampleToCartesian(const BccGrid<TreeT>& input, const ResampleOptions& options, const Kernel& kernel,
    double scale)
{
    CartesianPlan plan;
    const BccBox in{input.activeIndexBBox(Lattice::Primary), input.activeIndexBBox(Lattice::Secondary)};
    if (in.primary.empty() && in.secondary.empty()) return plan;
    plan.clip = options.cartesianBox.empty() ? cartesianBoxForBccBox(in, scale) : options.cartesianBox;
    // Positions in primary index units are u = j/s (primary) and u = j/s − ½ (secondary).
    // Linear and nearest read within one spacing of the point.
    const double R = kernel.filter == ResampleFilter::Kaiser ? kernel.radius : 1.0;
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        std::vector<CoordBBox> regions;
        activeRegions(input.grid(l).tree(), regions);
        const double inOffset = l == Lattice::Primary ? 0.0 : 0.5;
        std::vector<Coord> o = candidateLeaves(
            regions, R, 1.0 / scale, 0.0, inOffset, options.clipToBox ? &plan.clip : nullptr);
        plan.origins.insert(plan.origins.end(), o.begin(), o.end());
    }
    std::sort(plan.origins.begin(), plan.origins.end());
    plan.origins.erase(std::unique(plan.origins.begin(), plan.origins.end()), plan.origins.end());
    plan.peakBytes = saturatingAdd(outputTreeBytes<TreeT>(plan.origins, 2),
        workerBytes<typename TreeT::ValueType>(scale, R));
    return plan;
}

} // namespace

template <typename TreeT>
std::uint64_t estimateResampleToCartesianBytes(const BccGrid<TreeT>& input, const ResampleOptions& options)
{
    const double T = axisAlignedVoxelSize(input.primary().transform(), "BCC primary");
    return planResampleToCartesian(input, options, checkedKernel(options), cartesianScale(options, T)).peakBytes;
}

template <typename TreeT>
typename openvdb::Grid<TreeT>::Ptr resampleToCartesian(
    const BccGrid<TreeT>& input, const ResampleOptions& options)
{
    using GridT = openvdb::Grid<TreeT>;
    using ValueT = typename TreeT::ValueType;
    using LeafT = typename TreeT::LeafNodeType;
    const Kernel kernel = checkedKernel(options);
    const double T = axisAlignedVoxelSize(input.primary().transform(), "BCC primary");
    const double scale = cartesianScale(options, T);
    const CartesianPlan plan = planResampleToCartesian(input, options, kernel, scale);
    checkAllocation(plan.peakBytes,
        "resampling " +
            gridText(input.name(), input.activeIndexBBox(Lattice::Primary), "primary samples") +
            " to Cartesian");
    const double h = T / scale;
    const TreeT& inP = input.primary().tree();
    const TreeT& inS = input.secondary().tree();

    auto out = GridT::create(inP.background());
    auto xform = openvdb::math::Transform::createLinearTransform(h);
    xform->postTranslate(input.origin());
    out->setTransform(xform);
    out->setName(input.name());

    Progress progress(options.interrupter, "resampling to Cartesian");
    InputStats<TreeT> stats = activeValueStats(inP, options.threaded);
    stats.join(activeValueStats(inS, options.threaded));
    if (!stats.any) return out;
    const double bg = double(inP.background());
    const bool integral = stats.allInteger && bg == std::floor(bg);
    const Rounding rounding = roundingFor(options, integral, stats.min, stats.max);
    const CoordBBox* clip = options.clipToBox ? &plan.clip : nullptr;
    const std::vector<Coord>& origins = plan.origins;
    if (origins.empty()) return out;

    std::array<AxisTable, 3> tablesP, tablesS;
    if (kernel.filter == ResampleFilter::Kaiser) {
        for (int a = 0; a < 3; ++a) {
            const auto span = leafSpan(origins, a);
            tablesP[a] = makeAxisTable(span.first, span.second, 1.0 / scale, 0.0, 0.0, kernel);
            tablesS[a] = makeAxisTable(span.first, span.second, 1.0 / scale, 0.0, 0.5, kernel);
        }
    }
    const std::array<const AxisTable*, 3> tP{&tablesP[0], &tablesP[1], &tablesP[2]};
    const std::array<const AxisTable*, 3> tS{&tablesS[0], &tablesS[1], &tablesS[2]};

    progress.beginStage(0.05, 0.95, origins.size());
    OutputLeaves<LeafT> leaves(origins.size());
    forEachIndex(origins.size(), options.threaded, [&](const tbb::blocked_range<size_t>& r) {
        openvdb::tree::ValueAccessor<const TreeT> accP(inP), accS(inS);
        Scratch<ValueT> scratch;
        LeafAccum accum;
        for (size_t i = r.begin(); i != r.end(); ++i) {
            accum.reset();
            if (kernel.filter == ResampleFilter::Kaiser) {
                accumulateSeparable(accP, tP, origins[i], 0.5, accum, scratch);
                accumulateSeparable(accS, tS, origins[i], 0.5, accum, scratch);
            } else {
                accumulateBccPointwise(accP, accS, kernel.filter, scale, origins[i], accum);
            }
            leaves[i].reset(makeLeaf<LeafT>(origins[i], accum, clip, rounding, inP.background()));
        }
        progress.advance(r.size());
    });
    insertLeaves(out->tree(), leaves);
    progress.beginStage(0.95, 1.0, 1);
    copyDescription(input.primary(), *out);
    if (input.primary().getGridClass() == openvdb::GRID_LEVEL_SET) signedFloodFill(*out);
    return out;
}

template BccGrid<openvdb::FloatTree> resampleToBcc<openvdb::FloatTree>(
    const openvdb::FloatGrid&, const ResampleOptions&);
template BccGrid<openvdb::DoubleTree> resampleToBcc<openvdb::DoubleTree>(
    const openvdb::DoubleGrid&, const ResampleOptions&);
template openvdb::FloatGrid::Ptr resampleToCartesian<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, const ResampleOptions&);
template openvdb::DoubleGrid::Ptr resampleToCartesian<openvdb::DoubleTree>(
    const BccGrid<openvdb::DoubleTree>&, const ResampleOptions&);
template std::uint64_t estimateResampleToBccBytes<openvdb::FloatTree>(
    const openvdb::FloatGrid&, const ResampleOptions&);
template std::uint64_t estimateResampleToBccBytes<openvdb::DoubleTree>(
    const openvdb::DoubleGrid&, const ResampleOptions&);
template std::uint64_t estimateResampleToCartesianBytes<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, const ResampleOptions&);
template std::uint64_t estimateResampleToCartesianBytes<openvdb::DoubleTree>(
    const BccGrid<openvdb::DoubleTree>&, const ResampleOptions&);

} // namespace bccvdb

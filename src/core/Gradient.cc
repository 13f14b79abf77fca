// Gradient.cc: gradients of Cartesian grids and BCC volumes (Gradient.h, docs/gradients.md).
#include <bccvdb/core/Gradient.h>

#include <bccvdb/core/DelaunayTetrahedron.h>

#include <openvdb/tree/ValueAccessor.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace bccvdb {

using openvdb::Coord;
using openvdb::Vec3d;
using openvdb::Vec3s;

namespace {

template<typename TreeT>
using Accessor = openvdb::tree::ValueAccessor<const TreeT, false>;

Vec3s unitFloat(const Vec3d& v)
{
    const double len = v.length();
    const Vec3d u = len > 0.0 ? v / len : Vec3d(0.0);
    return Vec3s(float(u.x()), float(u.y()), float(u.z()));
}

Vec3d toDouble(const Vec3s& v) { return Vec3d(v.x(), v.y(), v.z()); }

/// Central-difference gradient of one cubic lattice, trilinearly interpolated, in index units.
template<typename TreeT>
Vec3d latticeGradientIndex(Accessor<TreeT>& acc, const Vec3d& ijk)
{
    const Coord c0(int(std::floor(ijk.x())), int(std::floor(ijk.y())), int(std::floor(ijk.z())));
    const Vec3d f = ijk - Vec3d(c0.x(), c0.y(), c0.z());
    Vec3d g(0.0);
    for (int corner = 0; corner < 8; ++corner) {
        const int dx = corner & 1, dy = (corner >> 1) & 1, dz = (corner >> 2) & 1;
        const double w = (dx ? f.x() : 1.0 - f.x()) * (dy ? f.y() : 1.0 - f.y()) * (dz ? f.z() : 1.0 - f.z());
        if (w == 0.0) continue;
        const Coord c = c0 + Coord(dx, dy, dz);
        Vec3d gc;
        for (int a = 0; a < 3; ++a) {
            Coord e(0);
            e[a] = 1;
            gc[a] = 0.5 * (double(acc.getValue(c + e)) - double(acc.getValue(c - e)));
        }
        g += w * gc;
    }
    return g;
}

template<typename TreeT>
Vec3d gridGradientWith(Accessor<TreeT>& acc, const openvdb::math::Transform& xform, const Vec3d& world)
{
    const Vec3d ijk = xform.worldToIndex(world);
    return xform.baseMap()->applyIJT(latticeGradientIndex(acc, ijk), ijk);
}

/// The values around one leaf of one lattice, read from the leaves that hold them: the 27
/// leaves around the centre leaf are each looked up once, when first read, and kept while the
/// centre stays. A value outside any leaf (a tile, the background) is read through the
/// accessor. The values are exactly the accessor's.
template<typename TreeT>
class LeafNeighbourhood
{
public:
    using ValueT = typename TreeT::ValueType;
    static_assert(TreeT::LeafNodeType::LOG2DIM == 3, "the offsets below are for 8^3 leaves");
    explicit LeafNeighbourhood(Accessor<TreeT>& acc) : mAcc(acc) {}

    /// Look around the leaf that holds @a c from now on.
    void centreOn(const Coord& c)
    {
        const Coord block(c.x() >> 3, c.y() >> 3, c.z() >> 3);
        if (mValid && block == mBlock) return;
        mBlock = block;
        mValid = true;
        for (auto& values : mValues) values = unprobed();
    }

    /// The values of the leaf @a d (0..26, (dx + 1)·9 + (dy + 1)·3 + dz + 1) from the centre's, or
    /// nullptr where there is no leaf.
    const ValueT* leafValues(int d)
    {
        const ValueT*& values = mValues[size_t(d)];
        if (values == unprobed()) {
            const Coord c((mBlock.x() + d / 9 - 1) * 8, (mBlock.y() + (d / 3) % 3 - 1) * 8, (mBlock.z() + d % 3 - 1) * 8);
            const auto* leaf = mAcc.probeConstLeaf(c);
            values = leaf ? leaf->buffer().data() : nullptr; // (data() loads a delayed leaf)
        }
        return values;
    }

    /// The value at @a c (within one leaf of the centre's) as the tree holds it.
    ValueT value(const Coord& c)
    {
        const ValueT* values = leafValues(
            ((c.x() >> 3) - mBlock.x() + 1) * 9 + ((c.y() >> 3) - mBlock.y() + 1) * 3 + ((c.z() >> 3) - mBlock.z() + 1));
        return values ? values[(c.x() & 7) << 6 | (c.y() & 7) << 3 | (c.z() & 7)] : mAcc.getValue(c);
    }

private:
    static const ValueT* unprobed() { return reinterpret_cast<const ValueT*>(std::uintptr_t(1)); }
    Accessor<TreeT>& mAcc;
    Coord mBlock; ///< the centre leaf's origin / 8
    bool mValid = false;
    std::array<const ValueT*, 27> mValues{}; ///< each leaf's values, nullptr where none
};

/// Gradient at one BCC sample, in primary index units (T = 1, so every neighbour offset below is
/// in units of T): 4/3·G₈ + 1/3·G₆ − 2/3·G₁₂ (docs/gradients.md). @a own and @a other read the
/// sample's lattice and the other one (a function of a Coord to a double).
template<typename OwnFn, typename OtherFn>
Vec3d bccSampleGradientWith(OwnFn&& own, OtherFn&& other, const Sample& sample)
{
    const bool isPrimary = sample.lattice == Lattice::Primary;
    // G₈: primary p's nearest neighbours are secondary p − 1 + d for d in {0,1}³, at p − ½ + d;
    // secondary q's are primary q + d, at (q + ½) − ½ + d. Either way the offset is d − ½.
    Vec3d g8(0.0);
    for (int d = 0; d < 8; ++d) {
        const Coord bits(d & 1, (d >> 1) & 1, (d >> 2) & 1);
        const double f = other(isPrimary ? sample.ijk - Coord(1) + bits : sample.ijk + bits);
        for (int a = 0; a < 3; ++a) g8[a] += bits[a] ? f : -f;
    }
    g8 *= 0.25;
    // G₆ and G₁₂ on the sample's own lattice: ±e_a, and ±e_a ± e_b for the two other axes b.
    const Coord& p = sample.ijk;
    Vec3d g6, g12;
    for (int a = 0; a < 3; ++a) {
        Coord e(0);
        e[a] = 1;
        g6[a] = 0.5 * (own(p + e) - own(p - e));
        double sum = 0.0;
        for (int b = 0; b < 3; ++b) {
            if (b == a) continue;
            Coord f(0);
            f[b] = 1;
            sum += own(p + e + f) - own(p - e + f) + own(p + e - f) - own(p - e - f);
        }
        g12[a] = sum / 8.0;
    }
    return (4.0 / 3.0) * g8 + (1.0 / 3.0) * g6 - (2.0 / 3.0) * g12;
}

/// bccSampleGradientWith() through the trees' accessors.
template<typename TreeT>
Vec3d bccSampleGradientIndex(Accessor<TreeT>& primary, Accessor<TreeT>& secondary, const Sample& sample)
{
    const bool isPrimary = sample.lattice == Lattice::Primary;
    Accessor<TreeT>& other = isPrimary ? secondary : primary;
    Accessor<TreeT>& own = isPrimary ? primary : secondary;
    return bccSampleGradientWith([&](const Coord& c) { return double(own.getValue(c)); },
        [&](const Coord& c) { return double(other.getValue(c)); }, sample);
}

/// Both lattices' values around a few leaves, each copied once into a dense window (the leaf's
/// 8³ samples and one sample beyond each face, 10³ a lattice, copied row by row from the leaves'
/// value arrays), so that a sample's 38 neighbours (within one index of it on either lattice:
/// docs/gradients.md) are array reads at fixed offsets. The mesh's points come block by block,
/// and the samples their tetrahedra use lie in their block's leaf or its neighbours', so the 16
/// most recently used windows are kept: on the radius-400 sphere each window serves 50 samples,
/// and the samples' gradients in a `-mesh` run take about half the time they took through the
/// accessor (docs/gradients.md, "Cost"). The values are exactly the trees', so the gradients are
/// bccSampleGradientIndex()'s bit for bit.
template<typename TreeT>
class ValueWindows
{
public:
    using ValueT = typename TreeT::ValueType;
    ValueWindows(const TreeT& primary, const TreeT& secondary)
        : mPrimary(primary), mSecondary(secondary), mReaders{{LeafNeighbourhood<TreeT>(mPrimary), LeafNeighbourhood<TreeT>(mSecondary)}}
    {
    }
    ValueWindows(const ValueWindows&) = delete; // (the readers refer to the accessors)
    ValueWindows& operator=(const ValueWindows&) = delete;

    /// The gradient at @a sample, as bccSampleGradientIndex() computes it through the accessors.
    Vec3d gradient(const Sample& sample)
    {
        const Window& w = windowOf(sample.ijk);
        const int own = sample.lattice == Lattice::Primary ? 0 : 1;
        const Coord base(w.block.x() * 8 - 1, w.block.y() * 8 - 1, w.block.z() * 8 - 1);
        auto read = [&](int l, const Coord& c) {
            return double(w.values[size_t(l)][size_t(((c.x() - base.x()) * kSide + (c.y() - base.y())) * kSide + (c.z() - base.z()))]);
        };
        return bccSampleGradientWith([&](const Coord& c) { return read(own, c); },
            [&](const Coord& c) { return read(1 - own, c); }, sample);
    }

private:
    static constexpr int kSide = 10, kWindows = 16;
    struct Window {
        Coord block; ///< the leaf's origin / 8
        std::uint64_t used = 0;
        bool filled = false;
        std::array<std::array<ValueT, kSide * kSide * kSide>, 2> values; ///< by lattice
    };

    const Window& windowOf(const Coord& ijk)
    {
        const Coord block(ijk.x() >> 3, ijk.y() >> 3, ijk.z() >> 3);
        Window* oldest = &mWindows[0];
        for (Window& w : mWindows) {
            if (w.filled && w.block == block) {
                w.used = ++mClock;
                return w;
            }
            if (!w.filled || (oldest->filled && w.used < oldest->used)) oldest = &w;
        }
        Window& w = *oldest;
        w.block = block;
        w.filled = true;
        w.used = ++mClock;
        const Coord origin(block.x() * 8, block.y() * 8, block.z() * 8);
        for (int l = 0; l < 2; ++l) {
            LeafNeighbourhood<TreeT>& reader = mReaders[size_t(l)];
            reader.centreOn(origin);
            // Row by row along z: the row's 8 values in the leaf's own column are contiguous, and
            // the two beyond come from the leaves below and above it.
            for (int x = -1; x <= 8; ++x) {
                const int lx = (x + 8) & 7, dx = x < 0 ? 0 : (x < 8 ? 1 : 2);
                for (int y = -1; y <= 8; ++y) {
                    const int ly = (y + 8) & 7, dy = y < 0 ? 0 : (y < 8 ? 1 : 2);
                    ValueT* row = w.values[size_t(l)].data() + ((x + 1) * kSide + (y + 1)) * kSide;
                    const int column = lx << 6 | ly << 3;
                    const Coord at = origin + Coord(x, y, 0);
                    auto part = [&](int dz, int from, int to, ValueT* outRow) {
                        const ValueT* values = reader.leafValues(dx * 9 + dy * 3 + dz);
                        for (int z = from; z <= to; ++z) {
                            outRow[z - from] = values ? values[column | ((z + 8) & 7)] : reader.value(at + Coord(0, 0, z));
                        }
                    };
                    part(0, -1, -1, row);
                    part(1, 0, 7, row + 1);
                    part(2, 8, 8, row + 9);
                }
            }
        }
        return w;
    }

    Accessor<TreeT> mPrimary, mSecondary;
    std::array<LeafNeighbourhood<TreeT>, 2> mReaders; ///< primary, secondary
    std::array<Window, kWindows> mWindows;
    std::uint64_t mClock = 0;
};

/// The gradient at @a world: the samples' gradients (@a sampleGradient, a Sample to its
/// gradient in index units) interpolated over the Delaunay tetrahedron that holds it.
template<typename SampleGradient>
Vec3d bccGradientWith(SampleGradient&& sampleGradient, const openvdb::math::Transform& xform, const Vec3d& world)
{
    const Vec3d x = xform.worldToIndex(world);
    const DelaunayTetrahedron t = containingTetrahedron(x);
    Vec3d g(0.0);
    for (int n = 0; n < 4; ++n) {
        if (t.weights[size_t(n)] == 0.0) continue;
        g += t.weights[size_t(n)] * sampleGradient(t.vertices[size_t(n)]);
    }
    return xform.baseMap()->applyIJT(g, x);
}

/// The samples' gradients one thread has computed lately. A mesh's points come in extraction
/// order, so consecutive points lie in the same few cells, and each sample near a surface is a
/// corner of the tetrahedra of several points (4 lookups a point, 1.4 of them misses on a
/// sphere: docs/gradients.md, "Cost"): without this, most of the normals' time went
/// to computing the same sample's 38 neighbours again (1.36 s of a 1.70 s `vdb_bcc -mesh` on
/// the radius-400 sphere). Direct-mapped: a slot holds the last sample that hashed to it, with
/// the whole sample as its key, so a value is exactly bccSampleGradientIndex()'s, and the
/// normals are bit for bit those computed without it.
class SampleGradientCache {
public:
    /// The gradient at @a sample, from @a compute(sample) when it is not kept.
    template<typename ComputeFn>
    const Vec3d& get(const Sample& sample, ComputeFn&& compute)
    {
        const Coord& c = sample.ijk;
        const std::uint32_t h = (std::uint32_t(c.x()) * 73856093u) ^ (std::uint32_t(c.y()) * 19349663u) ^
                                (std::uint32_t(c.z()) * 83492791u) ^ (sample.lattice == Lattice::Primary ? 0u : 0x9e3779b9u);
        Slot& slot = mSlots[(h ^ (h >> 15)) & (kSlots - 1)];
        if (!slot.used || slot.lattice != sample.lattice || slot.ijk != c) {
            slot.used = true;
            slot.lattice = sample.lattice;
            slot.ijk = c;
            slot.gradient = compute(sample);
        }
        return slot.gradient;
    }

private:
    static constexpr size_t kSlots = size_t(1) << 12;
    struct Slot {
        Vec3d gradient;
        Coord ijk;
        Lattice lattice = Lattice::Primary;
        bool used = false;
    };
    std::vector<Slot> mSlots = std::vector<Slot>(kSlots);
};

template<typename GridT>
std::vector<Vec3s> gridNormals(const GridT& grid, const PolygonMesh& mesh)
{
    using TreeT = typename GridT::TreeType;
    std::vector<Vec3s> out(mesh.points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, out.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
        Accessor<TreeT> acc(grid.tree());
        for (size_t i = r.begin(); i < r.end(); ++i) {
            out[i] = unitFloat(gridGradientWith<TreeT>(acc, grid.transform(), toDouble(mesh.points[i])));
        }
    });
    return out;
}

template<typename TreeT>
std::vector<Vec3s> bccNormals(const BccGrid<TreeT>& grid, const PolygonMesh& mesh)
{
    std::vector<Vec3s> out(mesh.points.size());
    tbb::enumerable_thread_specific<SampleGradientCache> caches;
    tbb::enumerable_thread_specific<std::unique_ptr<ValueWindows<TreeT>>> windowsOf;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, out.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
        auto& windows = windowsOf.local(); // (kept from range to range on a thread)
        if (!windows) windows.reset(new ValueWindows<TreeT>(grid.primary().tree(), grid.secondary().tree()));
        SampleGradientCache& cache = caches.local();
        auto sampleGradient = [&](const Sample& sample) -> const Vec3d& {
            return cache.get(sample, [&](const Sample& s) { return windows->gradient(s); });
        };
        for (size_t i = r.begin(); i < r.end(); ++i) {
            out[i] = unitFloat(bccGradientWith(sampleGradient, grid.primary().transform(), toDouble(mesh.points[i])));
        }
    });
    return out;
}

template<typename GridT>
Vec3d gridGradientAt(const GridT& grid, const Vec3d& world)
{
    Accessor<typename GridT::TreeType> acc(grid.tree());
    return gridGradientWith<typename GridT::TreeType>(acc, grid.transform(), world);
}

template<typename TreeT>
Vec3d bccGradientAt(const BccGrid<TreeT>& grid, const Vec3d& world)
{
    Accessor<TreeT> p(grid.primary().tree()), s(grid.secondary().tree());
    return bccGradientWith([&](const Sample& sample) { return bccSampleGradientIndex(p, s, sample); },
        grid.primary().transform(), world);
}

} // namespace

Vec3d gridGradient(const openvdb::FloatGrid& grid, const Vec3d& world) { return gridGradientAt(grid, world); }
Vec3d gridGradient(const openvdb::DoubleGrid& grid, const Vec3d& world) { return gridGradientAt(grid, world); }
Vec3d bccGradient(const BccFloatGrid& grid, const Vec3d& world) { return bccGradientAt(grid, world); }
Vec3d bccGradient(const BccDoubleGrid& grid, const Vec3d& world) { return bccGradientAt(grid, world); }

std::vector<Vec3s> gradientNormals(const openvdb::FloatGrid& grid, const PolygonMesh& mesh) { return gridNormals(grid, mesh); }
std::vector<Vec3s> gradientNormals(const openvdb::DoubleGrid& grid, const PolygonMesh& mesh) { return gridNormals(grid, mesh); }
std::vector<Vec3s> gradientNormals(const BccFloatGrid& grid, const PolygonMesh& mesh) { return bccNormals(grid, mesh); }
std::vector<Vec3s> gradientNormals(const BccDoubleGrid& grid, const PolygonMesh& mesh) { return bccNormals(grid, mesh); }

} // namespace bccvdb

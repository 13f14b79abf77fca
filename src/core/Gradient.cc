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

/// The values around one sample of one lattice, read from the leaves that hold them: the 27
/// leaves around the sample's own leaf are looked up once, each when it is first read, and kept
/// while the samples stay in that leaf (the gradients' neighbours lie within one index of the
/// sample, so in those leaves). A value outside any leaf (a tile, the background) is read
/// through the accessor. The values are exactly the accessor's.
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

    /// The value at @a c, within one leaf of the centre's. (Inlined into the gradient's 38 reads:
    /// as a call it took a sixth of a `-mesh` run's time.)
#if defined(__GNUC__)
    __attribute__((always_inline))
#endif
    double at(const Coord& c)
    {
        const int d = ((c.x() >> 3) - mBlock.x() + 1) * 9 + ((c.y() >> 3) - mBlock.y() + 1) * 3 + ((c.z() >> 3) - mBlock.z() + 1);
        const ValueT*& values = mValues[size_t(d)];
        if (values == unprobed()) {
            const auto* leaf = mAcc.probeConstLeaf(c);
            values = leaf ? leaf->buffer().data() : nullptr; // (data() loads a delayed leaf)
        }
        return values ? double(values[(c.x() & 7) << 6 | (c.y() & 7) << 3 | (c.z() & 7)]) : double(mAcc.getValue(c));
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

/// bccSampleGradientWith() through the leaves around the sample (LeafNeighbourhood).
template<typename TreeT>
Vec3d bccSampleGradientIndex(LeafNeighbourhood<TreeT>& primary, LeafNeighbourhood<TreeT>& secondary, const Sample& sample)
{
    const bool isPrimary = sample.lattice == Lattice::Primary;
    LeafNeighbourhood<TreeT>& other = isPrimary ? secondary : primary;
    LeafNeighbourhood<TreeT>& own = isPrimary ? primary : secondary;
    primary.centreOn(sample.ijk);
    secondary.centreOn(sample.ijk);
    return bccSampleGradientWith([&](const Coord& c) { return own.at(c); }, [&](const Coord& c) { return other.at(c); },
        sample);
}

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
    template<typename Reader>
    const Vec3d& get(Reader& primary, Reader& secondary, const Sample& sample)
    {
        const Coord& c = sample.ijk;
        const std::uint32_t h = (std::uint32_t(c.x()) * 73856093u) ^ (std::uint32_t(c.y()) * 19349663u) ^
                                (std::uint32_t(c.z()) * 83492791u) ^ (sample.lattice == Lattice::Primary ? 0u : 0x9e3779b9u);
        Slot& slot = mSlots[(h ^ (h >> 15)) & (kSlots - 1)];
        if (!slot.used || slot.lattice != sample.lattice || slot.ijk != c) {
            slot.used = true;
            slot.lattice = sample.lattice;
            slot.ijk = c;
            slot.gradient = bccSampleGradientIndex(primary, secondary, sample);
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
    tbb::parallel_for(tbb::blocked_range<size_t>(0, out.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
        Accessor<TreeT> pa(grid.primary().tree()), sa(grid.secondary().tree());
        LeafNeighbourhood<TreeT> p(pa), s(sa);
        SampleGradientCache& cache = caches.local();
        auto sampleGradient = [&](const Sample& sample) -> const Vec3d& { return cache.get(p, s, sample); };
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

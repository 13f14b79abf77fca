// BccGrid.cc: construction, transform checks and queries of a BCC volume held as two grids.
#include <bccvdb/core/BccGrid.h>

#include <openvdb/tools/Count.h>

#include <cmath>
#include <limits>
#include <sstream>

namespace bccvdb {

namespace {

openvdb::math::Transform::Ptr makeTransform(double spacing, const openvdb::Vec3d& origin)
{
    auto xform = openvdb::math::Transform::createLinearTransform(spacing);
    xform->postTranslate(origin);
    return xform;
}

} // namespace

template<typename TreeT>
BccGrid<TreeT>::BccGrid(double spacing, const openvdb::Vec3d& origin, ValueType background)
{
    if (!(spacing > 0.0) || !std::isfinite(spacing)) {
        std::ostringstream os;
        os << "BCC lattice spacing must be positive and finite, got " << spacing;
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    mPrimary = GridType::create(background);
    mSecondary = GridType::create(background);
    mPrimary->setTransform(makeTransform(spacing, origin));
    mSecondary->setTransform(makeTransform(spacing, origin + openvdb::Vec3d(0.5 * spacing)));
    tagMetadata();
}

template<typename TreeT>
BccGrid<TreeT>::BccGrid(GridPtr primary, GridPtr secondary)
    : mPrimary(std::move(primary))
    , mSecondary(std::move(secondary))
{
    if (!mPrimary || !mSecondary) {
        OPENVDB_THROW(openvdb::ValueError, "a BCC volume needs both a primary and a secondary grid");
    }
    const std::string why = checkTransforms(mPrimary->transform(), mSecondary->transform());
    if (!why.empty()) OPENVDB_THROW(openvdb::ValueError, why);
    if (mPrimary->getName().size() > 8 &&
        mPrimary->getName().compare(mPrimary->getName().size() - 8, 8, ".primary") == 0) {
        mName = mPrimary->getName().substr(0, mPrimary->getName().size() - 8);
    } else if (!mPrimary->getName().empty()) {
        mName = mPrimary->getName();
    }
    tagMetadata();
}

template<typename TreeT>
std::string BccGrid<TreeT>::checkTransforms(
    const openvdb::math::Transform& primary, const openvdb::math::Transform& secondary)
{
    if (!primary.isLinear() || !secondary.isLinear()) {
        return "BCC grids need linear transforms (no frustum maps)";
    }
    // Compare where both transforms put a few index points: secondary (c) must sit at primary
    // (c + ½). Checking four affinely independent points checks the whole affine map.
    const openvdb::Vec3d half(0.5);
    const double voxel = primary.voxelSize()[0];
    const double tol = 1e-6 * voxel;
    const openvdb::Vec3d probes[4] = {openvdb::Vec3d(0, 0, 0), openvdb::Vec3d(1, 0, 0),
        openvdb::Vec3d(0, 1, 0), openvdb::Vec3d(0, 0, 1)};
    for (const auto& c : probes) {
        const openvdb::Vec3d s = secondary.indexToWorld(c);
        const openvdb::Vec3d p = primary.indexToWorld(c + half);
        if ((s - p).length() > tol) {
            const openvdb::Vec3d offset = primary.worldToIndex(secondary.indexToWorld(openvdb::Vec3d(0)));
            std::ostringstream os;
            os << "BCC grids' transforms are not half a voxel apart: the secondary grid's index "
                  "origin lies at primary index " << offset << " instead of [0.5, 0.5, 0.5]"
               << " (voxel sizes " << primary.voxelSize() << " and " << secondary.voxelSize() << ")";
            return os.str();
        }
    }
    return {};
}

template<typename TreeT>
void BccGrid<TreeT>::setName(const std::string& name)
{
    mName = name;
    tagMetadata();
}

template<typename TreeT>
void BccGrid<TreeT>::tagMetadata()
{
    mPrimary->setName(mName + ".primary");
    mSecondary->setName(mName + ".secondary");
    // Our tags always win over what the grids carried: they must describe the pair as it is
    // now, and insertMeta refuses to overwrite an entry of another type (a file can hold a
    // bcc_volume of any type, or of a type it names but OpenVDB does not know).
    for (const char* key : {kBccLatticeMeta, kBccVolumeMeta}) {
        mPrimary->removeMeta(key);
        mSecondary->removeMeta(key);
    }
    mPrimary->insertMeta(kBccLatticeMeta, openvdb::StringMetadata("primary"));
    mSecondary->insertMeta(kBccLatticeMeta, openvdb::StringMetadata("secondary"));
    mPrimary->insertMeta(kBccVolumeMeta, openvdb::StringMetadata(mName));
    mSecondary->insertMeta(kBccVolumeMeta, openvdb::StringMetadata(mName));
}

template<typename TreeT>
double BccGrid<TreeT>::spacing() const
{
    return mPrimary->transform().voxelSize()[0];
}

template<typename TreeT>
openvdb::Vec3d BccGrid<TreeT>::origin() const
{
    return mPrimary->transform().indexToWorld(openvdb::Vec3d(0.0));
}

template<typename TreeT>
openvdb::Vec3d BccGrid<TreeT>::worldPosition(const Sample& s) const
{
    // Both lattices go through the primary transform so that positions are exactly consistent.
    return mPrimary->transform().indexToWorld(s.indexPosition());
}

template<typename TreeT>
openvdb::BBoxd BccGrid<TreeT>::activeWorldBBox() const
{
    openvdb::BBoxd box; // starts empty (min > max)
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        const openvdb::CoordBBox ibox = activeIndexBBox(l);
        if (ibox.empty()) continue;
        // Linear transforms map a box's corners onto the extremes of the mapped box.
        for (int corner = 0; corner < 8; ++corner) {
            openvdb::Coord c((corner & 1) ? ibox.max().x() : ibox.min().x(),
                (corner & 2) ? ibox.max().y() : ibox.min().y(),
                (corner & 4) ? ibox.max().z() : ibox.min().z());
            box.expand(worldPosition(Sample{l, c}));
        }
    }
    return box;
}

template<typename TreeT>
std::pair<typename BccGrid<TreeT>::ValueType, typename BccGrid<TreeT>::ValueType>
BccGrid<TreeT>::valueRange() const
{
    bool any = false;
    ValueType lo = std::numeric_limits<ValueType>::max();
    ValueType hi = std::numeric_limits<ValueType>::lowest();
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        if (grid(l).activeVoxelCount() == 0) continue;
        const openvdb::math::MinMax<ValueType> mm = openvdb::tools::minMax(grid(l).tree());
        lo = std::min(lo, mm.min());
        hi = std::max(hi, mm.max());
        any = true;
    }
    if (!any) return {ValueType(0), ValueType(0)};
    return {lo, hi};
}

template<typename TreeT>
bool BccGrid<TreeT>::hasNonFiniteValues() const
{
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        for (auto it = grid(l).cbeginValueOn(); it; ++it) {
            if (!std::isfinite(*it)) return true;
        }
    }
    return false;
}

template<typename TreeT>
std::array<Sample, 8> BccGrid<TreeT>::diagonalNeighbours(const Sample& s)
{
    // Primary p touches secondary p - d for d in {0,1}^3; secondary q touches primary q + d.
    std::array<Sample, 8> out;
    const int sign = s.lattice == Lattice::Primary ? -1 : 1;
    for (int d = 0; d < 8; ++d) {
        const openvdb::Coord off(sign * (d & 1), sign * ((d >> 1) & 1), sign * ((d >> 2) & 1));
        out[d] = Sample{other(s.lattice), s.ijk + off};
    }
    return out;
}

template<typename TreeT>
std::array<Sample, 6> BccGrid<TreeT>::axisNeighbours(const Sample& s)
{
    std::array<Sample, 6> out;
    for (int a = 0; a < 3; ++a) {
        openvdb::Coord e(0);
        e[a] = 1;
        out[2 * a] = Sample{s.lattice, s.ijk - e};
        out[2 * a + 1] = Sample{s.lattice, s.ijk + e};
    }
    return out;
}

template<typename TreeT>
BccGrid<TreeT>::BccGrid(const BccGrid& other)
    : mPrimary(other.mPrimary->deepCopy()), mSecondary(other.mSecondary->deepCopy()), mName(other.mName)
{
}

template<typename TreeT>
BccGrid<TreeT>& BccGrid<TreeT>::operator=(const BccGrid& other)
{
    if (this != &other) *this = BccGrid(other);
    return *this;
}

template class BccGrid<openvdb::FloatTree>;
template class BccGrid<openvdb::DoubleTree>;

} // namespace bccvdb

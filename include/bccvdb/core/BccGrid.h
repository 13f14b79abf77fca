// BccGrid.h: a volume sampled on the body-centred cubic lattice, held as two ordinary sparse
// OpenVDB grids (primary and secondary) whose transforms differ by half a voxel on every axis,
// so that any OpenVDB tool sees every sample where it really is.
#pragma once

#include <bccvdb/core/Lattice.h>

#include <openvdb/openvdb.h>

#include <array>
#include <string>
#include <type_traits>
#include <utility>

namespace bccvdb {

/// @brief Index boxes of a BCC volume, one per lattice (inclusive, as openvdb::CoordBBox).
struct BccBox {
    openvdb::CoordBBox primary;
    openvdb::CoordBBox secondary;
    /// Number of samples in both boxes together.
    openvdb::Index64 volume() const
    {
        return (primary.empty() ? 0 : primary.volume()) +
               (secondary.empty() ? 0 : secondary.volume());
    }
};

/// @brief A BCC volume as a pair of OpenVDB grids of the same tree type.
///
/// Primary sample (i,j,k) lies at world `primary.transform().indexToWorld(i,j,k)`, which for the
/// usual uniform transform is `origin + T·(i,j,k)`; secondary sample (i,j,k) lies at
/// `origin + T·(i+½,j+½,k+½)`. Each grid carries its own transform, so the secondary grid's
/// transform is the primary one translated by half a voxel (T/2 along each axis in world space).
///
/// Values outside the active samples are whatever the tree holds there (inactive voxel value,
/// tile value or background), exactly as OpenVDB's accessors report them.
template<typename TreeT>
class BccGrid
{
public:
    using TreeType = TreeT;
    using ValueType = typename TreeT::ValueType;
    using GridType = openvdb::Grid<TreeT>;
    using GridPtr = typename GridType::Ptr;
    using GridConstPtr = typename GridType::ConstPtr;
    using Ptr = std::shared_ptr<BccGrid>;
    static_assert(std::is_floating_point<ValueType>::value,
        "BccGrid holds scalar floating-point samples");

    /// @brief Empty BCC volume.
    /// @param spacing     lattice spacing T in world units (> 0)
    /// @param origin      world position of primary sample (0,0,0)
    /// @param background  value of every sample not stored in the trees
    explicit BccGrid(double spacing = 1.0, const openvdb::Vec3d& origin = openvdb::Vec3d(0.0),
        ValueType background = ValueType(0));

    /// @brief Wrap two existing grids (shared, not copied).
    /// @throw openvdb::ValueError if either is null, or if the secondary transform is not the
    ///        primary one shifted by half a voxel (index offset ½,½,½), with the offset found.
    BccGrid(GridPtr primary, GridPtr secondary);

    /// @brief Check that @a secondary's transform is @a primary's shifted by (½,½,½) voxels.
    /// @return an empty string when they match, otherwise a sentence saying how they differ.
    static std::string checkTransforms(
        const openvdb::math::Transform& primary, const openvdb::math::Transform& secondary);

    GridType& grid(Lattice l) { return l == Lattice::Primary ? *mPrimary : *mSecondary; }
    const GridType& grid(Lattice l) const { return l == Lattice::Primary ? *mPrimary : *mSecondary; }
    GridPtr gridPtr(Lattice l) { return l == Lattice::Primary ? mPrimary : mSecondary; }
    GridConstPtr gridPtr(Lattice l) const { return l == Lattice::Primary ? mPrimary : mSecondary; }
    GridType& primary() { return *mPrimary; }
    GridType& secondary() { return *mSecondary; }
    const GridType& primary() const { return *mPrimary; }
    const GridType& secondary() const { return *mSecondary; }

    /// Volume name (the NAME of NAME.primary / NAME.secondary in .vdb files).
    const std::string& name() const { return mName; }
    void setName(const std::string& name);

    /// Lattice spacing T in world units (the primary grid's voxel size along x).
    double spacing() const;
    /// World position of primary sample (0,0,0).
    openvdb::Vec3d origin() const;
    ValueType background() const { return mPrimary->background(); }

    /// @brief World position of a sample.
    openvdb::Vec3d worldPosition(const Sample& s) const;
    openvdb::Vec3d worldPosition(Lattice l, const openvdb::Coord& ijk) const
    {
        return worldPosition(Sample{l, ijk});
    }

    /// Value of a sample (active or not), as the tree reports it.
    ValueType getValue(const Sample& s) const { return grid(s.lattice).tree().getValue(s.ijk); }
    ValueType getValue(Lattice l, const openvdb::Coord& ijk) const { return getValue(Sample{l, ijk}); }
    bool isActive(const Sample& s) const { return grid(s.lattice).tree().isValueOn(s.ijk); }
    /// Store a sample's value and mark it active.
    void setValue(const Sample& s, ValueType v) { grid(s.lattice).tree().setValue(s.ijk, v); }
    void setValue(Lattice l, const openvdb::Coord& ijk, ValueType v) { setValue(Sample{l, ijk}, v); }

    /// Active samples on one lattice, and on both.
    openvdb::Index64 activeSampleCount(Lattice l) const { return grid(l).activeVoxelCount(); }
    openvdb::Index64 activeSampleCount() const
    {
        return activeSampleCount(Lattice::Primary) + activeSampleCount(Lattice::Secondary);
    }
    /// Index-space bounding box of the active samples of one lattice (empty box if none).
    openvdb::CoordBBox activeIndexBBox(Lattice l) const { return grid(l).evalActiveVoxelBoundingBox(); }
    /// World-space bounding box of the active samples of both lattices (their positions).
    openvdb::BBoxd activeWorldBBox() const;

    /// @brief Minimum and maximum over all active samples of both lattices.
    /// @return {0,0} for a volume without active samples (check activeSampleCount()).
    std::pair<ValueType, ValueType> valueRange() const;

    /// True if some active sample is NaN or infinite.
    bool hasNonFiniteValues() const;

    /// Bytes used by both trees.
    openvdb::Index64 memUsage() const { return mPrimary->memUsage() + mSecondary->memUsage(); }

    /// @brief Call `op(const Sample&, ValueType)` for every active sample: primary first.
    template<typename OpT>
    void foreachActiveSample(OpT&& op) const
    {
        for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
            for (auto it = grid(l).cbeginValueOn(); it; ++it) {
                if (it.isVoxelValue()) {
                    op(Sample{l, it.getCoord()}, *it);
                } else {
                    openvdb::CoordBBox box;
                    it.getBoundingBox(box);
                    for (auto c = box.begin(); c; ++c) op(Sample{l, *c}, *it);
                }
            }
        }
    }

    /// @brief The 8 nearest neighbours of a sample (on the other lattice, at distance √3/2·T).
    static std::array<Sample, 8> diagonalNeighbours(const Sample& s);
    /// @brief The 6 second-nearest neighbours of a sample (on its own lattice, at distance T).
    static std::array<Sample, 6> axisNeighbours(const Sample& s);

    /// @brief A copy is deep, as openvdb::Grid's copy constructor: both trees, transforms and
    /// metadata are copied, so changing the copy never changes the original. Moves are cheap; a
    /// moved-from volume holds no grids and may only be assigned to or destroyed.
    BccGrid(const BccGrid& other);
    BccGrid& operator=(const BccGrid& other);
    BccGrid(BccGrid&&) noexcept = default;
    BccGrid& operator=(BccGrid&&) noexcept = default;
    ~BccGrid() = default;

    /// Deep copy of both grids (the same as the copy constructor, spelled out).
    BccGrid deepCopy() const { return BccGrid(*this); }
    /// @brief A volume that shares this one's grids (trees, transforms, metadata): changes
    /// through either show in both, as openvdb::Grid::copy(). Non-const, since it hands out
    /// mutable access to the shared grids.
    BccGrid shallowCopy() { return BccGrid(mPrimary, mSecondary, mName); }

private:
    BccGrid(GridPtr primary, GridPtr secondary, std::string name)
        : mPrimary(std::move(primary)), mSecondary(std::move(secondary)), mName(std::move(name))
    {
    }

    void tagMetadata();

    GridPtr mPrimary;
    GridPtr mSecondary;
    std::string mName = "bcc";
};

using BccFloatGrid = BccGrid<openvdb::FloatTree>;
using BccDoubleGrid = BccGrid<openvdb::DoubleTree>;

/// String metadata names that mark the two grids of a BCC volume in .vdb files.
constexpr const char* kBccLatticeMeta = "bcc_lattice"; ///< "primary" or "secondary"
constexpr const char* kBccVolumeMeta = "bcc_volume";   ///< the volume's NAME

extern template class BccGrid<openvdb::FloatTree>;
extern template class BccGrid<openvdb::DoubleTree>;

} // namespace bccvdb

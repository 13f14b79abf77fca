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

/// @brief Index boxes of a BCC volume, one per lattice (inclusive, as openvdb::CoordBBox), in
/// each lattice's own index units: secondary (i,j,k) is the sample at primary index (i+½,j+½,k+½).
/// An empty box stands for no samples of that lattice.
struct BccBox {
    openvdb::CoordBBox primary;
    openvdb::CoordBBox secondary;
    /// Number of samples in both boxes together (an empty box counts 0).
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
///
/// TreeT is openvdb::FloatTree or openvdb::DoubleTree (the two instantiations, BccFloatGrid and
/// BccDoubleGrid). Index positions are in lattice index units, positions and spacing in world
/// units.
///
/// Thread-safety: as for openvdb::Grid. The const members only read the two trees, so
/// concurrent calls on the same const volume are fine. setValue(), setName() and any change made
/// through the non-const grid accessors are not thread-safe, and must not overlap with any other
/// access to the same trees, including access through a shallowCopy() of the volume.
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

    /// @brief Empty BCC volume called "bcc": grids "bcc.primary" and "bcc.secondary", tagged with
    /// the `bcc_lattice` and `bcc_volume` metadata (kBccLatticeMeta, kBccVolumeMeta).
    /// @param spacing     lattice spacing T in world units (> 0)
    /// @param origin      world position of primary sample (0,0,0)
    /// @param background  value of every sample not stored in the trees (both grids)
    /// @throw openvdb::ValueError if @a spacing is not positive and finite
    explicit BccGrid(double spacing = 1.0, const openvdb::Vec3d& origin = openvdb::Vec3d(0.0),
        ValueType background = ValueType(0));

    /// @brief Wrap two existing grids (shared, not copied).
    /// @details The volume's name is the primary grid's name less a ".primary" suffix (or "bcc"
    ///          for an unnamed primary grid). Both grids are then renamed NAME.primary and
    ///          NAME.secondary and their `bcc_lattice` / `bcc_volume` metadata are rewritten:
    ///          the caller sees these changes through its own pointers. The backgrounds are not
    ///          compared; background() reports the primary grid's.
    /// @throw openvdb::ValueError if either is null, if either transform is not linear, or if the
    ///        secondary transform is not the primary one shifted by half a voxel (index offset
    ///        ½,½,½), with the offset found (see checkTransforms()).
    BccGrid(GridPtr primary, GridPtr secondary);

    /// @brief Check that @a secondary's transform is @a primary's shifted by (½,½,½) voxels.
    /// @details Both must be linear. Where the two transforms put four affinely independent index
    ///          points is compared, to within 10⁻⁶ of the primary voxel size (world units), which
    ///          checks the whole affine map. Thread-safe (static, reads only its arguments).
    /// @return an empty string when they match, otherwise a sentence saying how they differ.
    static std::string checkTransforms(
        const openvdb::math::Transform& primary, const openvdb::math::Transform& secondary);

    /// @brief The grid of one lattice, the object itself (not a copy). Keep the two transforms
    /// half a voxel apart (checkTransforms()) when changing them: nothing checks them again.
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
    /// @brief Rename the volume: both grids become NAME.primary / NAME.secondary and their
    /// `bcc_volume` metadata NAME. Not thread-safe (it writes both grids' metadata).
    void setName(const std::string& name);

    /// Lattice spacing T in world units (the primary grid's voxel size along x).
    double spacing() const;
    /// World position of primary sample (0,0,0).
    openvdb::Vec3d origin() const;
    /// The primary grid's background value (the value of samples not stored in its tree).
    ValueType background() const { return mPrimary->background(); }

    /// @brief World position of a sample. Both lattices go through the primary transform (at index
    /// position Sample::indexPosition()), so positions are consistent exactly.
    openvdb::Vec3d worldPosition(const Sample& s) const;
    openvdb::Vec3d worldPosition(Lattice l, const openvdb::Coord& ijk) const
    {
        return worldPosition(Sample{l, ijk});
    }

    /// @brief Value of a sample (active or not), as the tree reports it. Each call walks the tree
    /// from its root (no accessor cache): fine for a few queries; in loops use an accessor,
    /// e.g. `grid(l).getConstAccessor()`, one per thread.
    ValueType getValue(const Sample& s) const { return grid(s.lattice).tree().getValue(s.ijk); }
    ValueType getValue(Lattice l, const openvdb::Coord& ijk) const { return getValue(Sample{l, ijk}); }
    /// True if the sample is active (a voxel or inside an active tile).
    bool isActive(const Sample& s) const { return grid(s.lattice).tree().isValueOn(s.ijk); }
    /// Store a sample's value and mark it active (allocating a leaf if needed). Not thread-safe.
    void setValue(const Sample& s, ValueType v) { grid(s.lattice).tree().setValue(s.ijk, v); }
    void setValue(Lattice l, const openvdb::Coord& ijk, ValueType v) { setValue(Sample{l, ijk}, v); }

    /// Active samples on one lattice, and on both (active tiles counted voxel by voxel). Counted by
    /// OpenVDB, in parallel (TBB), on every call.
    openvdb::Index64 activeSampleCount(Lattice l) const { return grid(l).activeVoxelCount(); }
    openvdb::Index64 activeSampleCount() const
    {
        return activeSampleCount(Lattice::Primary) + activeSampleCount(Lattice::Secondary);
    }
    /// Index-space bounding box of the active samples of one lattice (empty box if none), in that
    /// lattice's index units.
    openvdb::CoordBBox activeIndexBBox(Lattice l) const { return grid(l).evalActiveVoxelBoundingBox(); }
    /// World-space bounding box of the active samples of both lattices: the box around their
    /// positions (not their cells), in world units; an empty box (min > max) if none.
    openvdb::BBoxd activeWorldBBox() const;

    /// @brief Minimum and maximum over all active samples of both lattices, in value units.
    /// @details Computed on every call by openvdb::tools::minMax, which runs in parallel (TBB).
    /// @return {0,0} for a volume without active samples (check activeSampleCount()).
    std::pair<ValueType, ValueType> valueRange() const;

    /// True if some active sample (or active tile) is NaN or infinite. Serial; stops at the first.
    bool hasNonFiniteValues() const;

    /// Bytes used by both grids, as openvdb::Grid::memUsage() reports them.
    openvdb::Index64 memUsage() const { return mPrimary->memUsage() + mSecondary->memUsage(); }

    /// @brief Call `op(const Sample&, ValueType)` for every active sample: primary first.
    /// @details Serial, on the calling thread, in OpenVDB's iteration order; an active tile gives
    ///          one call per voxel it covers (which, for a large tile, is many). @a op must not
    ///          change the volume's topology while the iteration runs.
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
    /// Index arithmetic only (static; whether they are stored is not looked at).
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

    /// Deep copy of both grids (the same as the copy constructor, spelled out). Memory: a second
    /// copy of both trees (memUsage()).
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

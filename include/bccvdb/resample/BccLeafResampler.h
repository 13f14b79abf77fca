// BccLeafResampler.h: resampleToBcc()'s output leaves made a few at a time, from an input that
// holds only what those leaves read: a Cartesian .vdb file larger than memory is resampled slab
// by slab this way (ResampleVdbFile.h, docs/regions.md "Out of core"). resampleToBcc() itself runs
// on this class, so a leaf made here is the leaf it makes, bit for bit.
//
// What depends on the whole input (the clip box, the rounding of integer data) is fixed first,
// from a ResampleInputSummary of every part; each leaf then depends only on the input within the
// kernel's reach of it (inputReach()).
//
// @code
//     bccvdb::ResampleInputSummary whole;                     // every slab of the input, once
//     for (const auto& slab : slabs) whole.join(bccvdb::summarizeResampleInput(slab->tree()));
//     const bccvdb::BccLeafResampler<openvdb::FloatTree> r(options, transform, background, whole);
//     std::vector<openvdb::Coord> origins = r.candidates(slab->tree(), bccvdb::Lattice::Primary);
//     // ... keep the origins this slab owns, then
//     r.makeLeaves(slab->tree(), bccvdb::Lattice::Primary, origins, leaves, nullptr);
// @endcode
#pragma once

#include <bccvdb/core/Interrupt.h>
#include <bccvdb/core/Lattice.h>
#include <bccvdb/resample/Resample.h>

#include <openvdb/openvdb.h>

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace bccvdb {

/// @brief What resampleToBcc() needs to know of its whole input before it makes a leaf.
struct ResampleInputSummary {
    openvdb::CoordBBox activeBox; ///< of the active voxels and tiles
    bool any = false;             ///< any active voxel or tile
    bool allInteger = true;       ///< every active value a finite integer
    double min = 0.0, max = 0.0;  ///< of the active values (when @c any)

    /// Both parts' summary (parts that share no leaf and no piece of a tile).
    void join(const ResampleInputSummary& other);
};

/// @brief The summary of @a tree's active voxels and tiles. Thread-safe; parallel when @a threaded.
template <typename TreeT> ResampleInputSummary summarizeResampleInput(const TreeT& tree, bool threaded = true);

/// @brief resampleToBcc()'s leaves, made from whatever part of the input is at hand.
template <typename TreeT> class BccLeafResampler
{
public:
    using ValueT = typename TreeT::ValueType;
    using LeafT = typename TreeT::LeafNodeType;

    /// @param options     as for resampleToBcc()
    /// @param input       the input grid's transform (uniform, axis-aligned, linear)
    /// @param background  the input's background
    /// @param whole       the summary of the whole input (every part joined)
    /// @throw openvdb::ValueError as resampleToBcc() for invalid options or transforms
    BccLeafResampler(const ResampleOptions& options, const openvdb::math::Transform& input, ValueT background,
        const ResampleInputSummary& whole);

    double scale() const { return mScale; }               ///< T / h
    double voxelSize() const { return mVoxelSize; }       ///< h
    bool rounds() const { return mRound; }                ///< integer data: outputs rounded, clamped
    /// The box lattice @a l is clipped to, or null when ResampleOptions::clipToBox is false.
    const openvdb::CoordBBox* clip(Lattice l) const;
    /// False when clipping leaves lattice @a l nothing (its clip box is empty).
    bool hasSamples(Lattice l) const;

    /// @brief The volume resampleToBcc(@a input) gives before its leaves: spacing, origin,
    /// background, name, and the input's class, units and user metadata on both grids.
    BccGrid<TreeT> emptyOutput(const openvdb::GridBase& input) const;

    /// @brief Origins (sorted, unique) of the output leaves of @a l that the active voxels and
    /// tiles of @a input may reach: the plan's candidates, each of which may or may not get a sample.
    std::vector<openvdb::Coord> candidates(const TreeT& input, Lattice l) const;

    /// @brief The input indices along x (inclusive) that the leaves of @a l with origins x in
    /// [@a x0, @a x1] read: an input holding every leaf and tile there gives them exactly.
    std::pair<int, int> inputReach(Lattice l, int x0, int x1) const;

    /// @brief Peak heap of making the leaves at @a origins of one lattice and holding them in a
    /// tree (every candidate counted as a leaf), with the weight tables and worker scratch.
    std::uint64_t leavesBytes(const std::vector<openvdb::Coord>& origins) const;

    /// @brief Make the leaf at each of @a origins (lattice @a l) from @a input; null where no
    /// sample is active. Inactive samples hold the input's background. Parallel (TBB) unless
    /// ResampleOptions::threaded is false; @a progress, when given, advances by one per origin.
    /// @throw InterruptedError from @a progress (the leaves made so far stay in @a out)
    void makeLeaves(const TreeT& input, Lattice l, const std::vector<openvdb::Coord>& origins,
        std::vector<std::unique_ptr<LeafT>>& out, Progress* progress) const;

private:
    ResampleOptions mOptions;
    double mVoxelSize = 1.0, mScale = kOptimalBccScale;
    openvdb::CoordBBox mClip[2];
    bool mRound = false;
    double mMin = 0.0, mMax = 0.0;
    ValueT mBackground;
};

extern template class BccLeafResampler<openvdb::FloatTree>;
extern template class BccLeafResampler<openvdb::DoubleTree>;
extern template ResampleInputSummary summarizeResampleInput<openvdb::FloatTree>(const openvdb::FloatTree&, bool);
extern template ResampleInputSummary summarizeResampleInput<openvdb::DoubleTree>(const openvdb::DoubleTree&, bool);

} // namespace bccvdb

// SlabPartition.h: a volume's anchors cut into slabs along x, one per process, balanced by the
// leaves each holds (the MPI tool, issue 14 part 3; docs/regions.md, "Many machines"). Computed
// from the leaves per column of leaves that the check of the file counts (VdbSlabReader), so
// the partition needs the topology only, never a value.
//
// @code
//     const bccvdb::SlabPartition p = bccvdb::partitionSlabs(volume, domain, ranks);
//     // rank r meshes the anchors with x in [p.begins[r], p.begins[r + 1])
// @endcode
#pragma once

#include <bccvdb/io/VdbSlabReader.h>

#include <cstdint>
#include <utility>
#include <vector>

namespace bccvdb {

/// @brief Slabs along x, one per part: part r holds the anchors with x in
/// [begins[r], begins[r + 1]), multiples of 8 (block planes), non-decreasing.
struct SlabPartition {
    std::vector<std::int64_t> begins; ///< parts + 1 planes: the first at the domain's block, the last past its end
    std::vector<std::uint64_t> leaves; ///< per part: the leaves (both lattices) of its columns
    /// The largest part's leaves over the mean (1 for a perfect balance; 0 for no leaves).
    double imbalance() const;
};

/// @brief Cut the block columns bx in [@a beginBlock, @a endBlock) into @a parts runs of
/// consecutive columns whose largest holds as few leaves as any such cut allows (the bottleneck
/// is found by binary search over greedy packings); within that bound, the r-th cut is the column
/// plane nearest to where the running sum of leaves reaches r/parts of the total.
/// @param columns  leaves per column (block x, leaves), ascending by block x; columns outside
///                 the range count nothing
/// @note A part may be empty where one column holds more than a part's share, or where there are
///       more parts than columns.
/// @throw openvdb::ValueError for parts < 1 or an empty range
SlabPartition partitionColumns(const std::vector<std::pair<int, std::uint64_t>>& columns,
    std::int64_t beginBlock, std::int64_t endBlock, int parts);

/// @brief The same for a volume of a file: its leaves per column on both lattices
/// (VdbSlabReader::Volume::leafColumns, summed), over the block columns of @a domain's anchors
/// (regionDomain()).
SlabPartition partitionSlabs(const VdbSlabReader::Volume& v, const openvdb::CoordBBox& domain, int parts);

} // namespace bccvdb

// RegionMerge.h (internal): the merge of region meshes (Region.h) with the keys of what it kept,
// for the streamed merge (RegionStream.h), which commits a mesh piece by piece in key order.
#pragma once

#include <bccvdb/extract/Region.h>

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace bccvdb {
namespace detail {

/// @brief A plane x = 8k of the block grid cuts a volume's mesh into two that the weld and
/// snapping treat on their own (RegionStream.h, RegionColumns.h) when no point within this many
/// indices of it lies on, or within snap of, a sample. The weld decides a sample's merge from
/// the fans of its points and of their neighbours (SampleWeld.h): its points lie within half an
/// edge of it, and a cell's triangles span at most 2 indices per axis (MMH's hexahedra,
/// p + [-1, 1]³), so two samples interact only within 0.5 + 2 + 2 + 0.5 indices, and a removed
/// triangle pair changes fans 2 further. 16 is twice that.
constexpr int kRegionFreeBand = 16;

/// The smallest point key, and anchor key, of block column @a bx (RegionKeys.h: block x is the
/// top field), saturated beyond the keys' range.
std::uint64_t pointKeyFloor(std::int64_t bx);
std::uint64_t anchorKeyFloor(std::int64_t bx);

/// The triangles of @a part anchored in block columns [@a lo, @a hi) and the points they use,
/// with their keys and records; the rest (region, settings, no stats) as in @a part.
RegionMesh trimRegionMesh(const RegionMesh& part, std::int64_t lo, std::int64_t hi);

/// The x (primary index space, rounded down) of the samples @a part's records name, ascending.
std::vector<int> regionRecordX(const RegionMesh& part);

/// Add the cells' and blocks' figures of @a part (a region mesh's, which the merge does not
/// recount) to @a sum; its points, triangles and weld figures are the merge's to give.
inline void addCellWork(ExtractionStats& sum, const ExtractionStats& part)
{
    sum.cellsVisited += part.cellsVisited;
    sum.cellsIntersected += part.cellsIntersected;
    sum.blocksVisited += part.blocksVisited;
    sum.blocksSkipped += part.blocksSkipped;
    sum.cellPasses += part.cellPasses;
}

/// The keys of a merged mesh's elements (RegionKeys.h), after the weld.
struct MergedRegionKeys {
    std::vector<std::uint64_t> pointKeys;       ///< per point: its edge, ascending
    std::vector<std::uint64_t> triangleAnchors; ///< per triangle: its cell's anchor, non-decreasing
    /// Per merge the weld undid: the key of its representative (SampleGroups: the sample's first
    /// point, or when snapping its nearest crossing), and the points kept apart.
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keptApart;
};

/// @brief Refuse a part (@a index) that disagrees with @a first on the method, isovalue,
/// boundary rule, weld, snap or transform, or whose arrays do not match its mesh.
/// @throw openvdb::ValueError naming the part and what is wrong
void checkRegionMesh(const RegionMesh& part, const RegionMesh& first, size_t index);

/// mergeRegionMeshes() in the caller's task arena, and with @a keys (when given) filled in.
ExtractionResult mergeRegionMeshesKeyed(std::vector<RegionMesh>& parts, MergedRegionKeys* keys);

/// The merge of the region meshes around the block columns [from, to), and where the columns'
/// own points (their edges' canonical samples in the columns) and triangles (anchored there)
/// lie in it: [pointsBegin, pointsEnd) and [trianglesBegin, trianglesEnd), both in key order.
struct MergedColumns {
    ExtractionResult merged;
    MergedRegionKeys keys;
    size_t pointsBegin = 0, pointsEnd = 0, trianglesBegin = 0, trianglesEnd = 0;
    /// The weld's figures for the columns' own points and triangles (weldedPoints,
    /// weldedTriangles, pointsKeptApart; nothing else set).
    ExtractionStats weld;
};

/// @brief Merge @a parts, the slabs' meshes within one block of the columns [@a fromBlock,
/// @a toBlock) (whole, or trimmed to them: trimRegionMesh()), for the streamed merge and the
/// stretches (RegionStream.cc, RegionColumns.cc).
/// @param parts    cleared once merged
/// @param threads  worker threads for the merge (0: the caller's task arena)
MergedColumns mergeColumns(std::vector<RegionMesh>& parts, std::int64_t fromBlock, std::int64_t toBlock, int threads);

} // namespace detail
} // namespace bccvdb

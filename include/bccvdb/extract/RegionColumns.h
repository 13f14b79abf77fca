// RegionColumns.h: a stretch of a volume's mesh along x, between two block planes at which the
// mesh can be cut, made on its own exactly as the whole extraction makes it: the part of a
// partition that one of many processes meshes (the MPI tool, issue 14 part 3; docs/regions.md,
// "Many machines"). The stretches between consecutive cut planes, one after the other, are the
// whole mesh: the same points bit for bit, the same triangles, in the same order.
//
// @code
//     // slabs: extractRegion() of consecutive boxes along x that reach 24 indices beyond each
//     // plane looked at, and one block beyond the stretch.
//     const std::vector<std::int64_t> cuts = bccvdb::regionCutPlanes(slabs, 10, 20);
//     const bccvdb::MeshColumns part = bccvdb::meshColumns(slabs, 4, cuts.front());
//     // part.points follow those of columns below 4; corners beyond it are named by key.
// @endcode
#pragma once

#include <bccvdb/extract/Region.h>

#include <cstdint>
#include <vector>

namespace bccvdb {

/// How far beyond a plane (indices along x) slabs must reach for regionCutPlanes() to judge it:
/// the band in which a record keeps it from being cut (16), rounded up to a block.
constexpr int kRegionCutReach = 24;

/// @brief The block planes x = 8k, k in [@a fromBlock, @a toBlock], at which a volume's mesh can
/// be cut into stretches that meshColumns() makes on their own: those near which (16 indices,
/// RegionStream.h) no point lies on, or within snap of, a sample, so that the sample weld and
/// snapping decide the same on either side as on the whole mesh.
/// @param slabs  region meshes (extractRegion()) of boxes that follow each other along x and
///               span the same y and z, holding every anchor within 24 indices of each plane
///               asked about
/// @throw openvdb::ValueError when the slabs do not follow each other, or do not reach 24 indices
///        beyond a plane asked about (they do not hold every point near it)
std::vector<std::int64_t> regionCutPlanes(
    const std::vector<RegionMesh>& slabs, std::int64_t fromBlock, std::int64_t toBlock);

/// @brief A stretch of the whole mesh along x (meshColumns()).
struct MeshColumns {
    /// The block columns [begin, end): the anchors, and the canonical samples of the points'
    /// edges, with x in [8 begin, 8 end).
    std::int64_t beginBlock = 0, endBlock = 0;
    /// The whole mesh's points whose edge's canonical sample lies in the columns, in its order:
    /// they follow those of the stretch before. World space.
    std::vector<openvdb::Vec3s> points;
    std::vector<std::uint64_t> pointKeys; ///< per point: its edge (Region.h), ascending
    /// A corner of triangles that is a point of the stretch before or after (within one index
    /// of the ends), named by the next of foreignKeys.
    static constexpr openvdb::Index32 kForeignCorner = ~openvdb::Index32(0);
    /// The whole mesh's triangles anchored in the columns, in its order and winding: each corner
    /// an index into points, or kForeignCorner.
    std::vector<openvdb::Vec3I> triangles;
    /// The keys of the kForeignCorner corners, in the order they come (triangle by triangle,
    /// corner by corner).
    std::vector<std::uint64_t> foreignKeys;
    /// points, triangles and the weld's figures of this stretch, as the whole extraction counts
    /// them; cells and blocks summed over the slabs that lie inside the columns.
    ExtractionStats stats;
};

/// @brief Make the stretch of a volume's mesh in block columns [@a beginBlock, @a endBlock) from
/// the region meshes of slabs around it.
/// @details The slabs (as for regionCutPlanes()) must hold every anchor that has cells within one
///          block of the columns (x from 8 begin − 8 to 8 end + 7; nearer at the volume's ends,
///          which have no cells beyond them), and the planes at 8 begin and 8 end must be cut
///          planes (regionCutPlanes()) or lie at the volume's ends. The stretch is then exactly
///          the whole extraction's there (extractIsosurface() with the slabs' settings), weld and
///          snapping included.
/// @param slabs    consumed: each is freed (or moved into the merge) as it is used
/// @param threads  worker threads for the merge (0: TBB's default)
/// @throw openvdb::ValueError when @a beginBlock > @a endBlock, when the slabs do not follow each
///        other, do not meet every column or disagree on the settings (as mergeRegionMeshes()),
///        and when a plane the slabs reach 24 indices beyond on both sides is not a cut plane;
///        as mergeRegionMeshes() for a stretch over the memory bound
MeshColumns meshColumns(
    std::vector<RegionMesh> slabs, std::int64_t beginBlock, std::int64_t endBlock, int threads = 0);

/// @brief Which of the stretches between consecutive block planes @a planes (non-decreasing)
/// holds the point of @a key, as meshColumns() puts points in stretches: its index, or -1 when
/// the key lies before the first plane or at or after the last.
int stretchOfPointKey(const std::vector<std::int64_t>& planes, std::uint64_t key);

} // namespace bccvdb

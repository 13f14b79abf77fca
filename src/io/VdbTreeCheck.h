// VdbTreeCheck.h (internal): a walk over one grid's tree data (topology, then buffers) exactly as
// OpenVDB 10's readers will read it, run before they do. OpenVDB trusts the chunk sizes stored
// with every compressed node: io::bloscFromStream and io::unzipFromStream allocate a positive
// size unchecked and copy a negative ("stored") size straight into the node's buffer, so one
// damaged byte there corrupts the heap before any exception. This walk refuses such a size,
// and every mask, count and value that would put OpenVDB's reading out of step, first.
#pragma once

#include "VdbCursor.h"

#include <bccvdb/core/TreeMemory.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace bccvdb {
namespace detail {

/// How a grid's tree is stored, from the grid's descriptor and the part before its tree.
struct StoredTree {
    std::string gridType;       ///< the descriptor's grid type, without the "_HalfFloat" suffix
    std::uint32_t compression;  ///< the grid's io::COMPRESS_* flags
    bool halfFloat;             ///< floating-point values stored as 16-bit halves
    std::uint32_t fileVersion;  ///< the file's format version (>= 222, see checkTree)
};

/// What the walk of one tree found: its nodes and the heap they will take once read.
struct TreeWalk {
    TreeNodeCounts nodes;
    /// Every leaf's and every active tile's voxels (index space), a box that holds the active
    /// ones; empty for a tree of neither.
    openvdb::CoordBBox bounds;
    /// The active voxels' and active tiles' box, exact (as Tree::evalActiveVoxelBoundingBox),
    /// from the leaves' value masks; bool and mask leaves count whole. Empty when none is active.
    openvdb::CoordBBox activeBounds;
    /// Leaves per column of leaves along x: (origin x >> 3, leaves), ascending; what reading
    /// a slab of the tree holds (VdbSlabReader).
    std::vector<std::pair<int, std::uint64_t>> leafColumns;
    std::uint64_t heapBytes = 0; ///< treeBytes() of the tree's type (TreeMemory.h)
    std::string valueType;       ///< "float", "double", ... as openvdb names them
};

/// @brief Whether checkTree() knows how @a gridType stores its tree: the standard 5-4-3 trees
/// OpenVDB registers (bool, mask, float, double, int32, int64, vec3i, vec3s, vec3d), not the
/// point grids.
bool isCheckedGridType(const std::string& gridType);

/// @brief Walk the tree stored at the cursor as Grid::readTopology then Grid::readBuffers read
/// it: the buffer count, the root's background, tiles and children, each internal node's child
/// and value masks and its values, each leaf's value mask, and each node's values as
/// io::readCompressedValues reads them (the per-node mask-compression byte, inactive values,
/// selection mask, and the chunk: stored, zip or Blosc, whose size field is checked against the
/// exact byte count the node needs and the bytes left before the cursor's limit).
/// @param where  names the grid in messages ("grid 2 of 3 ('v.secondary')")
/// @return the tree's nodes; the cursor is left where the grid's data ends
/// @throw LayoutProblem (one line, with the byte at fault) at the first problem;
///        for a grid type that isCheckedGridType() refuses too
TreeWalk checkTree(Cursor& c, const StoredTree& tree, const std::string& where);

} // namespace detail
} // namespace bccvdb

// TreeMemory.h: the heap an OpenVDB 5-4-3 tree of a given topology takes, from the node types'
// own sizes, so that every estimate that builds a tree (raw imports, generators, the resampler)
// counts nodes the same way and stays an upper bound when OpenVDB's node sizes change.
#pragma once

#include <bccvdb/core/MemoryBudget.h>

#include <openvdb/openvdb.h>

#include <cstdint>

namespace bccvdb {

/// Leaves (8³ voxels), lower (128³) and upper (4096³) internal nodes of one tree.
struct TreeNodeCounts {
    std::uint64_t leaves = 0, lowers = 0, uppers = 0;
};

/// glibc's chunk header and alignment, per allocation, in bytes.
constexpr std::uint64_t kMallocOverheadBytes = 16;
/// The grid, tree, transform and metadata objects, and what TBB allocates on first use (64 KiB).
constexpr std::uint64_t kGridOverheadBytes = std::uint64_t(64) << 10;

/// @brief Heap bytes of the nodes of a tree of type TreeT (a leaf is two allocations: node and
/// buffer; an upper node also costs the root's map entry).
template <typename TreeT> struct TreeNodeBytes {
    using Leaf = typename TreeT::LeafNodeType;
    using Upper = typename TreeT::RootNodeType::ChildNodeType;
    using Lower = typename Upper::ChildNodeType;
    static_assert(Leaf::TOTAL == 3 && Lower::TOTAL == 7 && Upper::TOTAL == 12, "a 5-4-3 tree");
    static constexpr std::uint64_t leaf =
        sizeof(Leaf) + Leaf::SIZE * sizeof(typename TreeT::ValueType) + 2 * kMallocOverheadBytes;
    static constexpr std::uint64_t lower = sizeof(Lower) + kMallocOverheadBytes;
    static constexpr std::uint64_t upper = sizeof(Upper) + kMallocOverheadBytes + 64;
};

/// Heap bytes of a tree with @a n nodes, its grid objects included (saturating at UINT64_MAX).
/// The functions of this header are pure: thread-safe, and they never throw.
template <typename TreeT> std::uint64_t treeBytes(const TreeNodeCounts& n)
{
    using S = TreeNodeBytes<TreeT>;
    return saturatingAdd(saturatingAdd(saturatingAdd(saturatingMul(n.leaves, S::leaf),
                                           saturatingMul(n.lowers, S::lower)),
                             saturatingMul(n.uppers, S::upper)),
        kGridOverheadBytes);
}

/// @brief Aligned blocks of 2^log2 voxels per side that the index box [lo, hi] (inclusive)
/// meets; 0 for an empty box. @a log2 3 counts leaves, 7 lower nodes, 12 upper nodes.
std::uint64_t alignedBlocksInBox(const std::int64_t lo[3], const std::int64_t hi[3], int log2);

/// The nodes of a tree whose leaves fill @a box (index space, inclusive), wherever it lies.
TreeNodeCounts denseNodeCounts(const openvdb::CoordBBox& box);

/// @brief Building a FloatGrid with every voxel of @a box (index space, inclusive) stored in
/// leaves: its leaves, the internal nodes above them, which depend on where the box lies (a box
/// across a multiple of 4096 has several top nodes of 264 KiB each), and the list of leaf
/// pointers it is built from. BCC volumes: once per lattice. In bytes; 0 for an empty box.
std::uint64_t estimateDenseFloatGridBytes(const openvdb::CoordBBox& box);

} // namespace bccvdb

// TreeMemory.cc: node counts of dense boxes.
#include <bccvdb/core/TreeMemory.h>

namespace bccvdb {

std::uint64_t alignedBlocksInBox(const std::int64_t lo[3], const std::int64_t hi[3], int log2)
{
    std::uint64_t n = 1;
    for (int a = 0; a < 3; ++a) {
        if (hi[a] < lo[a]) return 0;
        n = saturatingMul(n, std::uint64_t((hi[a] >> log2) - (lo[a] >> log2) + 1));
    }
    return n;
}

TreeNodeCounts denseNodeCounts(const openvdb::CoordBBox& box)
{
    if (box.empty()) return {};
    const std::int64_t lo[3] = {box.min().x(), box.min().y(), box.min().z()};
    const std::int64_t hi[3] = {box.max().x(), box.max().y(), box.max().z()};
    return {alignedBlocksInBox(lo, hi, 3), alignedBlocksInBox(lo, hi, 7), alignedBlocksInBox(lo, hi, 12)};
}

std::uint64_t estimateDenseFloatGridBytes(const openvdb::CoordBBox& box)
{
    if (box.empty()) return 0;
    const TreeNodeCounts nodes = denseNodeCounts(box);
    return saturatingAdd(treeBytes<openvdb::FloatTree>(nodes), saturatingMul(nodes.leaves, sizeof(void*)));
}

} // namespace bccvdb

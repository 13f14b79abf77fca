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

/// The keys of a merged mesh's elements (RegionKeys.h), after the weld.
struct MergedRegionKeys {
    std::vector<std::uint64_t> pointKeys;       ///< per point: its edge, ascending
    std::vector<std::uint64_t> triangleAnchors; ///< per triangle: its cell's anchor, non-decreasing
    /// Per merge the weld undid: the key of its sample's first point, and the points kept apart.
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keptApart;
};

/// @brief Refuse a part (@a index) that disagrees with @a first on the method, isovalue,
/// boundary rule, weld, snap or transform, or whose arrays do not match its mesh.
/// @throw openvdb::ValueError naming the part and what is wrong
void checkRegionMesh(const RegionMesh& part, const RegionMesh& first, size_t index);

/// mergeRegionMeshes() in the caller's task arena, and with @a keys (when given) filled in.
ExtractionResult mergeRegionMeshesKeyed(std::vector<RegionMesh>& parts, MergedRegionKeys* keys);

} // namespace detail
} // namespace bccvdb

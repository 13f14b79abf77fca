// SampleWeld.h (internal): one point per sample where the surface passes through samples.
//
// A crossing whose above end lies exactly at the isovalue puts its point at that sample, and
// every crossing edge that ends there would otherwise get its own point at the same position:
// coincident points, and zero-area triangles between them (issue 19). The extractor records
// those points with the sample they sit on; weldPointsAtSamples() then keeps one point per
// sample and removes what the merge makes degenerate:
//   - triangles with a repeated corner (an edge collapsed to the sample);
//   - pairs of triangles on the same three points with opposite orientations: a face of the
//     lattice lying at the isovalue with samples below on both sides, a sheet of zero thickness
//     that the two cells each closed from their side;
//   - points no triangle uses any more.
// Where merging a sample's points would leave the surface around them other than a closed
// 2-manifold (two sheets of the surface touching at a saddle exactly at the isovalue), that
// sample's points stay apart: crossings that snapping would have merged stay where they were
// made, and crossings exactly at the sample move a 1/1024 of their edge off it, so that no two
// coincide.
// What is left keeps the order of the extractor's output (points and triangles are compacted,
// not re-sorted), so the mesh is still the same for any thread count.
#pragma once

#include <bccvdb/core/PolygonMesh.h>
#include <bccvdb/extract/Extract.h>

#include <cstdint>
#include <functional>
#include <vector>

namespace bccvdb {
namespace detail {

/// A mesh point that lies exactly on a sample, and the sample (samplePointKey).
struct SamplePoint {
    std::uint64_t sample = 0;
    std::uint32_t point = 0;
    /// Where the point goes if its sample's merge is undone: where it was before snapping moved
    /// it (ExtractionOptions::snap), or, for a crossing exactly at the sample, apartFromSample()
    /// along its edge, so that the points kept apart do not coincide.
    openvdb::Vec3s apart;
    bool operator<(const SamplePoint& o) const { return sample != o.sample ? sample < o.sample : point < o.point; }
};

/// The position a fraction kKeptApartFraction (Extract.h) from @a sample towards @a other
/// (world positions).
inline openvdb::Vec3s apartFromSample(const openvdb::Vec3d& sample, const openvdb::Vec3d& other)
{
    const openvdb::Vec3d p = sample + kKeptApartFraction * (other - sample);
    return openvdb::Vec3s(float(p.x()), float(p.y()), float(p.z()));
}

/// A sample's key: its lattice (0 primary, 1 secondary) and its index, each coordinate of
/// magnitude below 2^19 (the extractor's index limit).
inline std::uint64_t samplePointKey(int lattice, int x, int y, int z)
{
    constexpr std::int64_t bias = std::int64_t(1) << 19;
    return (std::uint64_t(lattice) << 60) | (std::uint64_t(std::int64_t(x) + bias) << 40) |
           (std::uint64_t(std::int64_t(y) + bias) << 20) | std::uint64_t(std::int64_t(z) + bias);
}

/// The index-space position of the sample @a key names (samplePointKey): a secondary sample
/// (i, j, k) lies at (i + ½, j + ½, k + ½).
inline openvdb::Vec3d samplePointIndexPosition(std::uint64_t key)
{
    constexpr std::int64_t bias = std::int64_t(1) << 19;
    constexpr std::uint64_t mask = (std::uint64_t(1) << 20) - 1;
    const double h = (key >> 60) ? 0.5 : 0.0;
    return openvdb::Vec3d(double(std::int64_t((key >> 40) & mask) - bias) + h,
        double(std::int64_t((key >> 20) & mask) - bias) + h, double(std::int64_t(key & mask) - bias) + h);
}

/// What weldPointsAtSamples() did.
struct SampleWeldStats {
    /// Points replaced by another point on the same sample (when snapping, on the same warped
    /// position: two warped samples at one position make one group).
    std::uint64_t mergedPoints = 0;
    /// Points left apart from the one their sample's other points would have merged into,
    /// because merging them would have made the surface around them other than a closed
    /// 2-manifold (a saddle of the field exactly at the isovalue, where two sheets of the surface
    /// touch). Each is put at its SamplePoint::apart, so none coincides with another.
    std::uint64_t keptApart = 0;
    std::uint64_t removedTriangles = 0; ///< collapsed (repeated corner) or in opposite pairs
    std::uint64_t unusedPoints = 0;     ///< points no remaining triangle uses (merged ones included)
};

/// Record what a weld did in an extraction's statistics (ExtractionStats::weldedPoints,
/// weldedTriangles, pointsKeptApart), as extractIsosurface() and the merge of region meshes
/// (Region.h) report it.
inline void recordWeld(const SampleWeldStats& w, ExtractionStats& st)
{
    st.weldedPoints = w.unusedPoints;
    st.weldedTriangles = w.removedTriangles;
    st.pointsKeptApart = w.keptApart;
}

/// What weldPointsAtSamples() kept, by the indices the mesh had before it (for the streamed merge
/// of region meshes, RegionStream.h, which must know which of its points and triangles are left).
struct SampleWeldTrace {
    bool compacted = false;                   ///< false: nothing was removed or renumbered
    std::vector<std::uint32_t> keptPoints;    ///< each point left, by its old index, in order
    std::vector<std::uint32_t> keptTriangles; ///< each triangle left, by its old index, in order
    /// Per merge undone: its representative (SampleGroups; old index) and how many points it kept
    /// apart (SampleWeldStats::keptApart counts them all), by ascending representative.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> undone;
};

/// The points to merge, one group per sample, as weldSampleGroups() takes them: each group's
/// points merge into one of them, its representative, which stays where it is (the lowest point
/// of a sample exactly at the isovalue; a warped sample's nearest crossing, already at the warped
/// position).
struct SampleGroups {
    static constexpr std::uint32_t kNone = ~std::uint32_t(0);
    /// By point: its group's representative (its own index for the representative), or kNone.
    /// Every group has at least two points.
    std::vector<std::uint32_t> into;
};

/// Where the point @a point, the @a rank-th lowest of the group of @a representative, goes when
/// that group's merge is undone (SamplePoint::apart).
using KeptApartFn = std::function<openvdb::Vec3s(std::uint32_t representative, std::uint32_t rank, std::uint32_t point)>;

/// @brief Merge each group's points into its representative, drop the faces that became
/// degenerate and the points left unused. A group's merge is undone when the triangles around a
/// point it touches no longer form one fan (closed, or open where the extractor's surface already
/// had a boundary there), so an oriented 2-manifold stays one, with its boundary (the check
/// repeats until no merge fails); the points of an undone group go to @a apart. The mesh must
/// hold triangles only (the extractor's output). Parallel (TBB), and the same mesh for any thread
/// count; memory: a few words per point and per triangle, checked against the bound
/// (MemoryBudget.h); nothing when there are no groups.
/// @param groups  consumed (the weld rewrites it as it undoes merges)
/// @param trace   when given, gets what was kept (SampleWeldTrace)
SampleWeldStats weldSampleGroups(
    PolygonMesh& mesh, SampleGroups&& groups, const KeptApartFn& apart, SampleWeldTrace* trace = nullptr);

/// @brief weldSampleGroups() on the samples of @a atSamples that hold several points (the lowest
/// index stays; a sample's lone point is left as it is). @a atSamples is consumed (sorted).
SampleWeldStats weldPointsAtSamples(
    PolygonMesh& mesh, std::vector<SamplePoint>& atSamples, SampleWeldTrace* trace = nullptr);

} // namespace detail
} // namespace bccvdb

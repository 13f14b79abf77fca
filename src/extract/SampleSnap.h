// SampleSnap.h (internal): snapping crossings onto samples, the cut-point rule of isosurface
// stuffing (Labelle & Shewchuk 2007; docs/snapping.md), for ExtractionOptions::snap.
//
// A crossing on an edge that lies within snap × (the edge's length) of one of its ends
// "violates" that end. Every violated sample is warped onto the surface, to its nearest violating
// crossing, and from then on counts as lying on the isovalue: every crossing on an edge that
// ends at it moves to that position, as the crossings at a sample exactly at the isovalue all
// sit on the sample. An edge whose ends are both warped gives its crossing to the nearer one.
// The sample weld (SampleWeld.h) then merges each warped sample's points into its nearest
// crossing and removes the triangles that collapse; the points of any merge it undoes stay
// where they were made.
// The whole volume's extraction applies the rule in its generate pass (Extract.cc: each block
// decides the warps of the samples its points end at, from its window of values); the merge of
// region meshes applies it to records of the crossings (snapPointsToSamples()). Both hand the
// weld the same WarpTargets, so a merge gives the whole extraction's mesh bit for bit.
#pragma once

#include "HugePages.h"
#include "SampleWeld.h"

#include <bccvdb/core/PolygonMesh.h>

#include <openvdb/math/Transform.h>

#include <array>
#include <cstdint>
#include <vector>

namespace bccvdb {
namespace detail {

/// What the merge of region meshes (Region.cc) records to snap: for each point, its edge's two
/// ends and where along the edge it lies. (The whole volume's extraction decides the warps as it
/// makes the points instead, WarpTargets; both follow the rule above to the same bits.)
struct SnapRecords {
    struct Crossing {
        std::array<std::uint64_t, 2> ends; ///< the samplePointKey of its edge's two ends
        double t;                          ///< its place from ends[0] (0) to ends[1] (1)
    };
    Buffer<Crossing> crossings; ///< by point index (on huge pages)
    /// Room for @a points records, each at t = 0.5 between ends 0 and 0, where a crossing
    /// violates nothing; the merge then writes the ends of all and the place of those that
    /// violate.
    explicit SnapRecords(size_t points);
    SnapRecords() = default; ///< none
};

/// Where snapping sends each point, as the whole volume's generate pass decides it (Extract.cc)
/// or as snapPointsToSamples() works it out from records; weldWarpedPoints() takes it from there.
/// A warped sample is named by its nearest violating crossing, which is a point of its own
/// (and whose entry names that sample, unless the other end's warped position is exactly as
/// near, a float tie weldWarpedPoints() allows for).
struct WarpTargets {
    /// A crossing exactly at its warped sample, and where it goes if that sample's merge is
    /// undone (apartFromSample(), along its edge).
    struct Apart {
        std::uint32_t point;
        openvdb::Vec3s position;
    };
    /// By point: the nearest violating crossing of the warped sample it moves to (the nearer of
    /// its edge's two ends, if both are warped), or SampleGroups::kNone.
    std::vector<std::uint32_t> nearest;
    std::vector<Apart> exact; ///< ascending points (possibly also lone points, never asked for)
};

/// What weldWarpedPoints() allocates per point at most, beside the targets' 4 bytes and the
/// weld's own (checked by the weld): whether another point goes to it (1) and, in the worst case
/// of every point's nearest crossing going to its edge's other end, the threads' lists of such
/// points (4, up to twice that as they grow) and their resolved targets (8).
constexpr size_t kWarpGroupBytesPerPoint = 1 + 2 * sizeof(std::uint32_t) + 8;
/// What the generate pass's snapping allocates per point at most: the targets (4) and, in the
/// worst case of every crossing exactly at its sample, an Apart each in the threads' lists (up
/// to twice that as they grow) and in the sorted list they are gathered into, then the groups.
constexpr size_t kWarpBytesPerPoint = sizeof(std::uint32_t) + 3 * sizeof(WarpTargets::Apart) + kWarpGroupBytesPerPoint;
/// What snapping from records allocates per point at most, to check against the bound before
/// it starts (the weld checks its own tables). The worst case is every point violating a sample
/// of its own: beside the record (24 bytes), first the violations and the warped samples
/// (24 + 16), then the warped samples' table (up to 16), the targets (4) and the kept-apart
/// places (16); then the groups (kWarpGroupBytesPerPoint, the records freed).
constexpr size_t kSnapBytesPerPoint = sizeof(SnapRecords::Crossing) + 24 + 16 + 16 + 4 + 16;

/// @brief Weld each warped sample's points into one (weldSampleGroups()): the samples with
/// several points are the groups, each represented by its nearest crossing, which lies at the
/// warped position already (two warped samples at one position, a tie of float distances, make
/// one group); a lone point is already its sample's nearest crossing. A point whose merge the
/// weld undoes stays where it was, or, for a crossing exactly at the sample, goes to its
/// WarpTargets::exact place.
/// @param targets  consumed
/// @param trace    when given, gets what the weld kept (SampleWeldTrace)
SampleWeldStats weldWarpedPoints(PolygonMesh& mesh, WarpTargets&& targets, SampleWeldTrace* trace = nullptr);

/// @brief Move every point whose edge ends at a violated sample to that sample's warped position
/// (its nearest violating crossing), then weld each warped sample's points into one
/// (weldWarpedPoints()), from the records of a merge of region meshes (Region.cc).
/// @param xform  the volume's transform (for the samples' positions)
/// @param snap   ExtractionOptions::snap
/// @param records  consumed (freed before the weld)
/// @param trace    when given, gets what the weld kept (SampleWeldTrace)
SampleWeldStats snapPointsToSamples(PolygonMesh& mesh, SnapRecords&& records,
    const openvdb::math::Transform& xform, double snap, SampleWeldTrace* trace = nullptr);

} // namespace detail
} // namespace bccvdb

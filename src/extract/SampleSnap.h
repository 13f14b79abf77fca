// SampleSnap.h (internal): snapping crossings onto samples, the cut-point rule of isosurface
// stuffing (Labelle & Shewchuk 2007; docs/snapping.md), for ExtractionOptions::snap.
//
// A crossing on an edge that lies within snap × (the edge's length) of one of its ends
// "violates" that end. Every violated sample is warped onto the surface, to its nearest violating
// crossing, and from then on counts as lying on the isovalue: every crossing on an edge that
// ends at it moves to that position, as the crossings at a sample exactly at the isovalue all
// sit on the sample. An edge whose ends are both warped gives its crossing to the nearer one.
// The sample weld (SampleWeld.h) then merges each warped sample's points into one and removes
// the triangles that collapse, and puts back where they were the points of any merge it undoes.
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

/// What the extractor's generate pass records when it snaps: for each point, its edge's two ends
/// and where along the edge it lies. (Every point of the extractor's is a crossing, MMH's spine
/// points included, so the generate pass writes every record and the records start unwritten;
/// the merge of region meshes, Region.cc, starts them halfway, where a crossing violates
/// nothing, then writes the ends of all and the place of those that violate.)
struct SnapRecords {
    struct Crossing {
        std::array<std::uint64_t, 2> ends; ///< the samplePointKey of its edge's two ends
        double t;                          ///< its place from ends[0] (0) to ends[1] (1)
    };
    Buffer<Crossing> crossings; ///< by point index (on huge pages)
    enum class Start { Unwritten, Halfway };
    /// Room for @a points records: unwritten (each thread first touches what it writes), or each
    /// at t = 0.5 between ends 0 and 0.
    SnapRecords(size_t points, Start start);
    SnapRecords() = default; ///< none
};

/// What snapping allocates per point at most, to check against the bound before it starts (the
/// weld checks its own tables). The worst case is every point violating a sample of its own:
/// beside the record (24 bytes), first the violations and the warped samples (24 + 24), then
/// the warped samples' table (up to 16), each point's warped sample (4), each sample's count and
/// lowest point (8), group (4 + 4) and, per group of at least two points, its lowest point, size
/// and position (10 a point), then each point's group (4) and the kept-apart places of the
/// crossings exactly at their sample (16): at most 80 bytes beside the record at any time.
constexpr size_t kSnapBytesPerPoint = sizeof(SnapRecords::Crossing) + 80;

/// @brief Move every point whose edge ends at a violated sample to that sample's warped position
/// (its nearest violating crossing), then weld each warped sample's points into one
/// (weldSampleGroups()). A point whose merge the weld undoes goes back to where it was, or, for a
/// crossing exactly at the sample, a 1/1024 of its edge off it.
/// @param xform  the volume's transform (for the samples' positions)
/// @param snap   ExtractionOptions::snap
/// @param records  consumed (freed before the weld)
/// @param trace    when given, gets what the weld kept (SampleWeldTrace)
SampleWeldStats snapPointsToSamples(PolygonMesh& mesh, SnapRecords&& records,
    const openvdb::math::Transform& xform, double snap, SampleWeldTrace* trace = nullptr);

} // namespace detail
} // namespace bccvdb

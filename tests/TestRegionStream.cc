// TestRegionStream.cc: the streamed merge of slab meshes (RegionStream.h; issue 14, part 2). The
// pieces, concatenated, are the whole extraction's mesh in its order, weld and snapping
// included, for any slab width; where the weld has work only in a few places, the stream holds a
// few slabs at a time, not the volume.
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/extract/Region.h>
#include <bccvdb/extract/RegionStream.h>

#include "RegionTestVolumes.h"
#include "TestUtil.h"
#include "extract/SampleWeld.h" // samplePointIndexPosition: where a record's sample is

#include <gtest/gtest.h>

#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>

using namespace bccvdb;
using bccvdb::testutil::bccMethods;
using bccvdb::testutil::longRandomField;
using bccvdb::testutil::sphereWithDimples;
using openvdb::Coord;
using openvdb::CoordBBox;

namespace {

/// What streaming a volume in slabs gave: the concatenated mesh and how the stream went.
struct Streamed {
    PolygonMesh mesh;
    ExtractionStats stats;
    size_t pieces = 0;
    size_t mostSlabsHeld = 0;
    std::vector<std::int64_t> ends; ///< each piece's committedTo, but the last's
};

/// Slabs of @a width anchors along x that span the domain along y and z.
std::vector<CoordBBox> slabs(const CoordBBox& domain, int width)
{
    return partitionRegion(domain, Coord(width, domain.dim().y(), domain.dim().z()));
}

template <typename Extract> Streamed stream(const std::vector<CoordBBox>& boxes, Extract&& extract)
{
    Streamed s;
    std::int64_t committed = std::numeric_limits<std::int64_t>::min();
    RegionMeshStream st([&](StreamedMeshPiece& p) {
        EXPECT_EQ(p.firstPoint, s.mesh.points.size());
        EXPECT_GT(p.committedTo, committed);
        committed = p.committedTo;
        if (p.committedTo != std::numeric_limits<std::int64_t>::max()) s.ends.push_back(p.committedTo);
        EXPECT_EQ(p.pointKeys.size(), p.points.size());
        s.mesh.points.insert(s.mesh.points.end(), p.points.begin(), p.points.end());
        for (const openvdb::Vec3I& t : p.triangles) {
            for (int k = 0; k < 3; ++k) EXPECT_LT(t[k], s.mesh.points.size()) << "a corner in a later piece";
        }
        s.mesh.triangles.insert(s.mesh.triangles.end(), p.triangles.begin(), p.triangles.end());
        ++s.pieces;
    });
    for (const CoordBBox& b : boxes) {
        st.push(extract(b));
        s.mostSlabsHeld = std::max(s.mostSlabsHeld, st.heldSlabs());
    }
    s.stats = st.finish();
    return s;
}

void expectSame(const Streamed& s, const ExtractionResult& whole, const std::string& what)
{
    ASSERT_EQ(s.mesh.points.size(), whole.mesh.points.size()) << what;
    ASSERT_EQ(s.mesh.triangles.size(), whole.mesh.triangles.size()) << what;
    size_t badPoints = 0, badTriangles = 0;
    for (size_t i = 0; i < s.mesh.points.size(); ++i) badPoints += s.mesh.points[i] == whole.mesh.points[i] ? 0 : 1;
    for (size_t i = 0; i < s.mesh.triangles.size(); ++i)
        badTriangles += s.mesh.triangles[i] == whole.mesh.triangles[i] ? 0 : 1;
    EXPECT_EQ(badPoints, 0u) << what;
    EXPECT_EQ(badTriangles, 0u) << what;
    bccvdb::testutil::expectSameMeshStats(s.stats, whole.stats, what);
}

/// Stream @a g in slabs of each width and compare with the whole extraction; returns the
/// streams, widest last.
template <typename TreeT>
std::vector<Streamed> expectStreamIsTheWhole(const BccGrid<TreeT>& g, double iso, Method m,
    const ExtractionOptions& o, const std::string& what, const std::vector<int>& widths)
{
    ExtractionOptions counting = o;
    counting.countVisitedCells = true;
    const ExtractionResult whole = extractIsosurface(g, iso, m, counting);
    std::vector<Streamed> out;
    for (int w : widths) {
        out.push_back(stream(slabs(regionDomain(g, m), w),
            [&](const CoordBBox& b) { return extractRegion(g, b, iso, m, counting); }));
        expectSame(out.back(), whole, what + " " + methodName(m) + ", slabs of " + std::to_string(w));
    }
    // No piece ends within 16 indices of a point on (or snapped onto) a sample: the records of
    // the whole domain's region mesh are every such point (RegionStream.cc, kFreeBand).
    const RegionMesh all = extractRegion(g, regionDomain(g, m), iso, m, o);
    size_t tooNear = 0;
    for (const Streamed& st : out) {
        for (std::int64_t end : st.ends) {
            EXPECT_EQ(end % 8, 0) << what;
            for (const RegionSamplePoint& r : all.samplePoints) {
                const double x = detail::samplePointIndexPosition(r.sample).x();
                if (std::abs(x - double(end)) <= 16.0) ++tooNear;
            }
        }
    }
    EXPECT_EQ(tooNear, 0u) << what << ": a piece ended within 16 indices of a welded or snapped point";
    return out;
}

} // namespace

TEST(RegionStream, ASphereStreamsToTheWholeMeshHoldingAFewSlabs)
{
    // Radius 40.3: no sample on the surface, so every block plane is free and pieces follow the
    // slabs, held three or four at a time.
    const BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(40.3, openvdb::Vec3d(0.0), 1.0, 3.0);
    for (Method m : bccMethods()) {
        const std::vector<Streamed> s = expectStreamIsTheWhole(g, 0.0, m, ExtractionOptions(), "sphere 40.3", {3, 8, 13});
        for (size_t i = 0; i < s.size(); ++i) {
            EXPECT_GE(s[i].pieces, 4u) << methodName(m);
        }
        // A piece ends 24 indices behind the last slab, and 3 blocks of context stay: at most
        // about 56 indices and a slab at each end are held, whatever the volume's size.
        const int widths[] = {3, 8, 13};
        for (size_t i = 0; i < s.size(); ++i) {
            EXPECT_LE(int(s[i].mostSlabsHeld) * widths[i], 56 + 2 * widths[i]) << methodName(m) << " slabs of " << widths[i];
        }
    }
}

TEST(RegionStream, WeldedSamplesInClustersStreamExactly)
{
    // The weld merges points at the dimples; planes near them are not free, the others are.
    const BccFloatGrid g = sphereWithDimples(50.3);
    for (Method m : bccMethods()) {
        const ExtractionResult whole = extractIsosurface(g, 0.0, m, ExtractionOptions());
        ASSERT_GT(whole.stats.weldedPoints, 0u) << methodName(m) << ": no sample on the surface";
        const std::vector<Streamed> s = expectStreamIsTheWhole(g, 0.0, m, ExtractionOptions(), "dimpled sphere", {5, 16});
        EXPECT_GE(s[0].pieces, 3u) << methodName(m);
    }
}

TEST(RegionStream, SaddlesAtTheIsovalueStreamExactly)
{
    // Quantised stretches: many merges, some undone (points kept apart), in two clusters; the
    // second starts one index after the block plane x = 16, so a piece that ended there would
    // cut its weld (the band of RegionStream.cc that keeps it whole is what this checks).
    std::uint64_t keptApart = 0;
    for (unsigned seed = 1; seed <= 3; ++seed) {
        const BccFloatGrid g = longRandomField(seed, 140, {{10, 22}, {57, 90}});
        for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
            keptApart += extractIsosurface(g, 0.0, m, ExtractionOptions()).stats.pointsKeptApart;
            const std::vector<Streamed> s =
                expectStreamIsTheWhole(g, 0.0, m, ExtractionOptions(), "seed " + std::to_string(seed), {4, 11});
            EXPECT_GE(s[0].pieces, 3u) << methodName(m);
        }
    }
    EXPECT_GT(keptApart, 0u) << "no merge was undone: the test no longer covers points kept apart";
}

TEST(RegionStream, SnappingAndWeldOffStreamExactly)
{
    // Snapping puts records all over the surface: no plane is free and the stream holds every
    // slab until the end, which must still give the whole mesh.
    const BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(20.3, openvdb::Vec3d(0.0), 1.0, 3.0);
    for (Method m : {Method::MT, Method::MMH}) {
        ExtractionOptions snap;
        snap.snap = 0.3;
        const std::vector<Streamed> s = expectStreamIsTheWhole(g, 0.0, m, snap, "snapped sphere", {6});
        EXPECT_EQ(s[0].pieces, 1u) << "a plane counted free beside snapped points";
        ExtractionOptions off;
        off.weldSamplePoints = false;
        expectStreamIsTheWhole(sphereWithDimples(30.3), 0.0, m, off, "unwelded dimples", {7});
    }
}

TEST(RegionStream, DoubleGridsAndMarchingCubesStreamExactly)
{
    const auto d = createBccLevelSetSphere<openvdb::DoubleTree>(30.3, openvdb::Vec3d(0.5), 0.7, 3.0);
    expectStreamIsTheWhole(d, 0.0, Method::MMH, ExtractionOptions(), "double sphere", {9});
    const openvdb::FloatGrid::Ptr cart = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(30.0f, openvdb::Vec3f(0.2f), 1.0f, 3.0f);
    ExtractionOptions counting;
    counting.countVisitedCells = true;
    const ExtractionResult whole = marchingCubes(*cart, 0.0, counting);
    const Streamed s = stream(slabs(regionDomain(*cart), 10),
        [&](const CoordBBox& b) { return marchingCubesRegion(*cart, b, 0.0, counting); });
    expectSame(s, whole, "mc sphere");
    EXPECT_GE(s.pieces, 3u);
}

TEST(RegionStream, SlabsOutOfOrderOrOfOtherExtentsAreRefused)
{
    const BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(10.3, openvdb::Vec3d(0.0), 1.0, 3.0);
    const CoordBBox domain = regionDomain(g, Method::MT);
    const std::vector<CoordBBox> b = slabs(domain, 8);
    ASSERT_GE(b.size(), 3u);
    auto refused = [&](const std::vector<CoordBBox>& order, const std::string& needle) {
        RegionMeshStream st([](StreamedMeshPiece&) {});
        try {
            for (const CoordBBox& box : order) st.push(extractRegion(g, box, 0.0, Method::MT, {}));
            ADD_FAILURE() << "not refused: " << needle;
        } catch (const openvdb::ValueError& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    refused({b[0], b[2]}, "follow each other along x");
    CoordBBox thin = b[1];
    thin.max().setY(thin.max().y() - 1);
    refused({b[0], thin}, "span the same y and z");
    RegionMeshStream st([](StreamedMeshPiece&) {});
    st.push(extractRegion(g, b[0], 0.0, Method::MT, {}));
    EXPECT_THROW(st.push(extractRegion(g, b[1], 0.0, Method::MMH, {})), openvdb::ValueError);
}

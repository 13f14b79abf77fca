// One point per sample where samples lie exactly at the isovalue (ExtractionOptions::
// weldSamplePoints, src/extract/SampleWeld.h; issue 19), checked with the topology analysis
// (MeshTopology.h) against the unwelded mesh of the case tables.
#include <bccvdb/analysis/MeshTopology.h>
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>

#include "ReferenceMeshers.h"

#include <gtest/gtest.h>

#include <map>
#include <random>

using namespace bccvdb;
using namespace bccvdb::testref;
using openvdb::Coord;

namespace {

/// A random field whose samples take the values -1, -0.5, 0, 0.5, 1: a fifth of them lie at the
/// isovalue 0, far more than any real volume has.
BccFloatGrid quantisedBcc(unsigned seed, int n)
{
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> level(-2, 2);
    BccFloatGrid g(0.5, openvdb::Vec3d(0.25, -1.0, 3.0), 1.0f);
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j)
                for (int k = 0; k < n; ++k) g.setValue(l, Coord(i - n / 2, j - n / 2, k - n / 2), 0.5f * float(level(rng)));
    }
    return g;
}

openvdb::FloatGrid::Ptr quantisedCartesian(unsigned seed, int n)
{
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> level(-2, 2);
    openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create(1.0f);
    auto acc = g->getAccessor();
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) acc.setValue(Coord(i, j, k), 0.5f * float(level(rng)));
    return g;
}

void expectClosedManifold(const PolygonMesh& mesh, const std::string& what)
{
    const MeshTopology t = analyseMeshTopology(mesh);
    EXPECT_EQ(t.boundaryEdges, 0u) << what;
    EXPECT_EQ(t.nonManifoldEdges, 0u) << what;
    EXPECT_EQ(t.nonManifoldVertices, 0u) << what;
    EXPECT_EQ(t.inconsistentEdges, 0u) << what;
    EXPECT_EQ(t.unreferencedPoints, 0u) << what;
    EXPECT_EQ(t.repeatedIndexFaces, 0u) << what;
}

ExtractionOptions unwelded()
{
    ExtractionOptions o;
    o.weldSamplePoints = false;
    return o;
}

/// The brute-force version of the weld, on a mesh made by a reference mesher: points at the same
/// position become one (an ordered map on their coordinates), triangles with a repeated corner
/// go, and so do pairs of opposite triangles on the same three points; unused points go last.
PolygonMesh mergeByPosition(const PolygonMesh& in)
{
    std::map<std::array<float, 3>, std::uint32_t> first;
    std::vector<std::uint32_t> to(in.points.size());
    for (size_t i = 0; i < in.points.size(); ++i) {
        const openvdb::Vec3s& p = in.points[i];
        to[i] = first.emplace(std::array<float, 3>{p.x(), p.y(), p.z()}, std::uint32_t(i)).first->second;
    }
    return mergeReferencePoints(in.points, in.triangles, to);
}

} // namespace

TEST(SampleWeld, MtHasTheTopologyOfBruteForceMarchingTetrahedraMergedByPosition)
{
    // The sphere (samples on the surface) and quantised random fields: wherever the weld
    // kept no points apart, its mt mesh has the counts, Euler characteristic and components of
    // the brute-force reference merged by position, an implementation that shares nothing with
    // the extractor's keyed merge.
    size_t compared = 0;
    auto check = [&](const BccFloatGrid& g, const std::string& what) {
        const ExtractionResult r = extractIsosurface(g, 0.0, Method::MT, ExtractionOptions());
        if (r.stats.pointsKeptApart > 0) return;
        EXPECT_GT(r.stats.weldedPoints, 0u) << what << ": nothing was merged";
        const PolygonMesh ref = mergeByPosition(referenceMarchingTetrahedra(g, 0.0, activeAnchorBox(g, 2), CellRule::AnyActive));
        const MeshTopology a = analyseMeshTopology(r.mesh), b = analyseMeshTopology(ref);
        EXPECT_EQ(r.mesh.triangles.size(), ref.triangles.size()) << what;
        EXPECT_EQ(r.mesh.points.size(), ref.points.size()) << what;
        EXPECT_EQ(a.eulerCharacteristic, b.eulerCharacteristic) << what;
        EXPECT_EQ(a.components, b.components) << what;
        EXPECT_TRUE(a.closedManifold()) << what;
        ++compared;
    };
    check(createBccLevelSetSphere<openvdb::FloatTree>(18.0, openvdb::Vec3d(0.0), 1.0, 3.0), "sphere r 18");
    check(createBccLevelSetSphere<openvdb::FloatTree>(9.0, openvdb::Vec3d(0.0), 0.5, 3.0), "sphere r 9, T 0.5");
    // Smooth random waves rounded to steps of 1/4: many samples exactly at 0, few saddles there.
    for (unsigned seed = 1; seed <= 12; ++seed) {
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        std::array<openvdb::Vec3d, 4> k;
        for (auto& kk : k) kk = openvdb::Vec3d(u(rng), u(rng), u(rng)) * 4.0;
        auto field = [&](const openvdb::Vec3d& p) {
            double f = 0.0;
            for (const auto& kk : k) f += std::cos(kk.dot(p));
            return std::round(4.0 * f) / 4.0;
        };
        const openvdb::CoordBBox box(Coord(0), Coord(11));
        check(sampleBcc(field, BccBox{box, box}, 1.0 / 11, openvdb::Vec3d(0.0), 10.0f), "waves seed " + std::to_string(seed));
    }
    EXPECT_GE(compared, 6u) << "too few volumes where no merge was undone";
}

TEST(SampleWeld, ASphereThroughSamplesGetsOnePointPerPositionAndNoZeroAreaTriangle)
{
    // Radius 18 with T = 1: samples such as primary (18, 0, 0) lie exactly on the surface.
    const BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(18.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
        const ExtractionResult raw = extractIsosurface(g, 0.0, m, unwelded());
        const ExtractionResult r = extractIsosurface(g, 0.0, m, ExtractionOptions());
        const MeshTopology before = analyseMeshTopology(raw.mesh), after = analyseMeshTopology(r.mesh);
        ASSERT_GT(before.duplicatedPoints, 0u) << "the volume no longer has samples on the surface";
        EXPECT_GT(before.degenerateFaces, 0u);
        EXPECT_EQ(after.duplicatedPoints, 0u) << methodName(m);
        EXPECT_EQ(after.degenerateFaces, 0u) << methodName(m);
        EXPECT_TRUE(after.closedManifold()) << methodName(m) << "\n" << after.report();
        EXPECT_EQ(after.eulerCharacteristic, 2) << methodName(m);
        EXPECT_EQ(after.components, 1u) << methodName(m);
        // Each merged point and each removed triangle accounted for.
        EXPECT_EQ(r.mesh.points.size() + r.stats.weldedPoints, raw.mesh.points.size());
        EXPECT_EQ(r.mesh.triangles.size() + r.stats.weldedTriangles, raw.mesh.triangles.size());
        EXPECT_EQ(r.stats.pointsKeptApart, 0u);
        EXPECT_EQ(r.stats.points, r.mesh.points.size());
        EXPECT_EQ(r.stats.triangles, r.mesh.triangles.size());
    }
}

TEST(SampleWeld, RandomFieldsFullOfSamplesAtTheIsovalueStayClosedManifolds)
{
    for (unsigned seed = 1; seed <= 6; ++seed) {
        const BccFloatGrid g = quantisedBcc(seed, 10);
        for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
            const std::string what = std::string(methodName(m)) + " seed " + std::to_string(seed);
            ExtractionOptions two;
            two.threads = 2;
            const ExtractionResult r = extractIsosurface(g, 0.0, m, two);
            expectClosedManifold(r.mesh, what);
            EXPECT_GT(r.stats.weldedPoints, 0u) << what;
            // The same mesh on one thread.
            ExtractionOptions one;
            one.threads = 1;
            const ExtractionResult r1 = extractIsosurface(g, 0.0, m, one);
            EXPECT_EQ(r1.mesh.points, r.mesh.points) << what;
            EXPECT_EQ(r1.mesh.triangles, r.mesh.triangles) << what;
            // No two points coincide and no triangle has zero area, even where merges were
            // undone (their points lie just off the sample, along their edges).
            const MeshTopology t = analyseMeshTopology(r.mesh);
            EXPECT_EQ(t.duplicatedPoints, 0u) << what;
            EXPECT_EQ(t.degenerateFaces, 0u) << what;
        }
    }
}

TEST(SampleWeld, MarchingCubesWeldsTooAndStaysClosed)
{
    for (unsigned seed = 1; seed <= 4; ++seed) {
        const openvdb::FloatGrid::Ptr g = quantisedCartesian(seed, 12);
        const ExtractionResult r = marchingCubes(*g, 0.0, ExtractionOptions());
        expectClosedManifold(r.mesh, "mc seed " + std::to_string(seed));
        EXPECT_GT(r.stats.weldedPoints, 0u);
        const MeshTopology t = analyseMeshTopology(r.mesh);
        EXPECT_EQ(t.duplicatedPoints, 0u) << "mc seed " << seed;
        EXPECT_EQ(t.degenerateFaces, 0u) << "mc seed " << seed;
    }
}

TEST(SampleWeld, NothingChangesWhereNoSampleEqualsTheIsovalue)
{
    const BccFloatGrid g = createBccMarschnerLobb(24);
    for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
        const ExtractionResult raw = extractIsosurface(g, 0.4999, m, unwelded());
        const ExtractionResult r = extractIsosurface(g, 0.4999, m, ExtractionOptions());
        EXPECT_EQ(r.mesh.points, raw.mesh.points);
        EXPECT_EQ(r.mesh.triangles, raw.mesh.triangles);
        EXPECT_EQ(r.stats.weldedPoints, 0u);
    }
}

TEST(SampleWeld, APlaneThroughSamplesMeetingTheBoxFacesKeepsExactPointsAndItsBoundary)
{
    // f = x + 2y − z through integer samples (T = 1): the plane f = 3 passes through many
    // samples and meets the faces of the box. The weld merges at the boundary too (an open fan
    // stays open), so no point coincides with another, every point stays exactly on the plane,
    // and the surface stays one disc.
    auto f = [](const openvdb::Vec3d& p) { return p.x() + 2.0 * p.y() - p.z(); };
    const openvdb::CoordBBox box(Coord(-6), Coord(6));
    const BccFloatGrid g = sampleBcc(f, BccBox{box, box}, 1.0, openvdb::Vec3d(0.0), 100.0f);
    for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
        ExtractionOptions inside;
        inside.boundary = Boundary::AllActive;
        const ExtractionResult raw = extractIsosurface(g, 3.0, m, [&] { ExtractionOptions o = inside; o.weldSamplePoints = false; return o; }());
        const ExtractionResult r = extractIsosurface(g, 3.0, m, inside);
        ASSERT_GT(analyseMeshTopology(raw.mesh).duplicatedPoints, 0u) << methodName(m);
        const MeshTopology t = analyseMeshTopology(r.mesh);
        EXPECT_EQ(t.duplicatedPoints, 0u) << methodName(m);
        EXPECT_EQ(t.degenerateFaces, 0u) << methodName(m);
        EXPECT_EQ(t.nonManifoldEdges, 0u) << methodName(m);
        EXPECT_EQ(t.nonManifoldVertices, 0u) << methodName(m);
        EXPECT_EQ(t.inconsistentEdges, 0u) << methodName(m);
        EXPECT_EQ(t.components, 1u) << methodName(m);
        EXPECT_EQ(t.eulerCharacteristic, 1) << methodName(m); // a disc
        EXPECT_EQ(r.stats.pointsKeptApart, 0u) << methodName(m);
        for (const openvdb::Vec3s& p : r.mesh.points) EXPECT_NEAR(f(openvdb::Vec3d(p)), 3.0, 1e-5) << methodName(m);
    }
}

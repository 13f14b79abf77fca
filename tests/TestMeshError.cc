// TestMeshError.cc: the mesh-error measures on cases with known answers: a plane's mesh lies on
// the plane, gradient normals of a linear field are exact on both lattices, closed-form and
// projected distances agree, and closest points on a reference mesh match brute force.
#include <bccvdb/extract/Extract.h>
#include <bccvdb/analysis/MeshError.h>
#include <bccvdb/analysis/OpenVdbMesher.h>
#include <bccvdb/core/Synthetic.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace bccvdb;
using openvdb::Coord;
using openvdb::CoordBBox;
using openvdb::Vec3d;
using openvdb::Vec3s;

namespace {

/// f(p) = x + 2y − 2z: |∇f| = 3, and on lattices of spacing ½ every sample value is exact in
/// float, so central differences are exact too.
double linearField(const Vec3d& p) { return p.x() + 2.0 * p.y() - 2.0 * p.z(); }
const Vec3d kLinearNormal(1.0 / 3.0, 2.0 / 3.0, -2.0 / 3.0);

BccFloatGrid linearBcc(double spacing, int n)
{
    BccBox box;
    box.primary = CoordBBox(Coord(-n), Coord(n));
    box.secondary = CoordBBox(Coord(-n), Coord(n));
    return sampleBcc(linearField, box, spacing, Vec3d(0.0), 100.0f);
}

/// A few triangles with every point well inside [-r, r]³.
PolygonMesh interiorMesh(double r)
{
    PolygonMesh m;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(float(-r), float(r));
    for (int i = 0; i < 60; ++i) m.points.emplace_back(u(rng), u(rng), u(rng));
    for (openvdb::Index32 i = 0; i + 2 < 60; i += 3) m.triangles.emplace_back(i, i + 1, i + 2);
    return m;
}

PolygonMesh unitCube()
{
    PolygonMesh m;
    for (int i = 0; i < 8; ++i) m.points.emplace_back(float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1));
    // Point index = x + 2y + 4z; PolygonMesh winding (normals inwards for a closed surface).
    m.quads = {openvdb::Vec4I(0, 1, 3, 2), openvdb::Vec4I(4, 6, 7, 5), openvdb::Vec4I(0, 4, 5, 1),
        openvdb::Vec4I(2, 3, 7, 6), openvdb::Vec4I(0, 2, 6, 4), openvdb::Vec4I(1, 5, 7, 3)};
    return m;
}

} // namespace

TEST(MeshError, PlaneMeshesHaveZeroDistanceAndNormalError)
{
    const BccFloatGrid g = linearBcc(0.5, 12);
    // The plane x + 2y − 2z = 0.8 (no sample lies on it), cut by every BCC method: each point
    // is the linear interpolant on a lattice edge, which for a linear field lies on the plane.
    const AnalyticSurface plane = planeSurface(Vec3d(1, 2, -2), 0.8);
    const AnalyticSurface projected{"projected plane", linearField, {}, 0.8, {}, 1e-6};
    ExtractionOptions open;
    open.boundary = Boundary::AllActive; // no surface where the data ends
    for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
        const PolygonMesh mesh = extractIsosurface(g, 0.8, m, open).mesh;
        ASSERT_GT(mesh.points.size(), 100u) << methodName(m);
        const ErrorStats d = pointDistanceError(mesh, plane, 0.5);
        EXPECT_EQ(d.count, mesh.points.size());
        EXPECT_LT(d.max, 1e-5) << methodName(m); // float rounding of the points only
        const ErrorStats dp = pointDistanceError(mesh, projected, 0.5);
        EXPECT_EQ(dp.failed, 0u);
        EXPECT_LT(dp.max, 1e-5) << methodName(m);
        const ErrorStats f = faceNormalError(mesh, plane);
        EXPECT_LT(f.max, 1e-2) << methodName(m); // degrees
        EXPECT_EQ(f.failed, 0u) << methodName(m) << ": degenerate triangles";
        // The mesh's own vertex normals agree too (all faces are coplanar).
        EXPECT_LT(vertexNormalError(mesh, meshVertexNormals(mesh), plane).max, 1e-2) << methodName(m);
    }
}

TEST(MeshError, GradientNormalsOfALinearFieldAreExact)
{
    const BccFloatGrid g = linearBcc(0.5, 12);
    const PolygonMesh mesh = interiorMesh(4.0); // ≥ 1.5 samples from the data's edge
    for (const Vec3s& p : mesh.points) {
        const Vec3d grad = bccGradient(g, Vec3d(p.x(), p.y(), p.z()));
        EXPECT_NEAR(grad.x(), 1.0, 1e-12);
        EXPECT_NEAR(grad.y(), 2.0, 1e-12);
        EXPECT_NEAR(grad.z(), -2.0, 1e-12);
    }
    const std::vector<Vec3s> n = gradientNormals(g, mesh);
    ASSERT_EQ(n.size(), mesh.points.size());
    for (const Vec3s& v : n) {
        EXPECT_NEAR(v.x(), kLinearNormal.x(), 1e-7);
        EXPECT_NEAR(v.y(), kLinearNormal.y(), 1e-7);
        EXPECT_NEAR(v.z(), kLinearNormal.z(), 1e-7);
    }
    EXPECT_LT(vertexNormalError(mesh, n, planeSurface(Vec3d(1, 2, -2), 0.0)).max, 1e-4);

    // The same on a Cartesian grid with a scaled, translated transform.
    const openvdb::FloatGrid::Ptr c =
        sampleCartesian(linearField, CoordBBox(Coord(-16), Coord(16)), 0.5, Vec3d(0.25, -0.5, 1.0), 7.0f);
    for (const Vec3s& p : mesh.points) {
        const Vec3d grad = gridGradient(*c, Vec3d(p.x(), p.y(), p.z()));
        EXPECT_NEAR(grad.x(), 1.0, 1e-12);
        EXPECT_NEAR(grad.y(), 2.0, 1e-12);
        EXPECT_NEAR(grad.z(), -2.0, 1e-12);
    }
    for (const Vec3s& v : gradientNormals(*c, mesh)) EXPECT_NEAR(v.z(), kLinearNormal.z(), 1e-7);
}

TEST(MeshError, SphereDistancesAreExactAndProjectionAgrees)
{
    const AnalyticSurface s = sphereSurface(Vec3d(1.0, -2.0, 0.5), 3.0);
    AnalyticSurface projected = s;
    projected.distance = {}; // force the Newton projection
    projected.gradient = {}; // and central differences for the gradient
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-5.0, 5.0);
    for (int i = 0; i < 200; ++i) {
        const Vec3d p(u(rng), u(rng), u(rng));
        const double exact = std::abs((p - Vec3d(1.0, -2.0, 0.5)).length() - 3.0);
        EXPECT_DOUBLE_EQ(distanceToSurface(s, p), exact);
        if ((p - Vec3d(1.0, -2.0, 0.5)).length() > 0.5) {
            EXPECT_NEAR(distanceToSurface(projected, p), exact, 1e-6);
        }
    }
    // Normals point outwards (towards larger values).
    const Vec3d n = surfaceNormal(s, Vec3d(5.0, -2.0, 0.5));
    EXPECT_NEAR(n.x(), 1.0, 1e-12);
    EXPECT_THROW(sphereSurface(Vec3d(0.0), -1.0), openvdb::ValueError);
}

TEST(MeshError, MarschnerLobbGradientMatchesCentralDifferences)
{
    const AnalyticSurface ml = marschnerLobbSurface(0.5);
    AnalyticSurface numeric = ml;
    numeric.gradient = {};
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 100; ++i) {
        const Vec3d p(u(rng), u(rng), u(rng));
        const Vec3d a = surfaceGradient(ml, p), b = surfaceGradient(numeric, p);
        EXPECT_NEAR((a - b).length(), 0.0, 1e-6 * (1.0 + a.length()));
    }
    // A point moved off the surface along its normal by δ is δ away (to second order).
    Vec3d q(0.3, 0.2, 0.0);
    for (int k = 0; k < 50; ++k) q -= (ml.value(q) - 0.5) / surfaceGradient(ml, q).lengthSqr() * surfaceGradient(ml, q);
    ASSERT_NEAR(ml.value(q), 0.5, 1e-12);
    const double delta = 1e-3;
    EXPECT_NEAR(distanceToSurface(ml, q + delta * surfaceNormal(ml, q)), delta, 1e-5);
}

TEST(MeshError, ErrorStatsOfKnownValues)
{
    const ErrorStats s = errorStats({3.0, 1.0, 2.0, 4.0, std::numeric_limits<double>::infinity()});
    EXPECT_EQ(s.count, 4u);
    EXPECT_EQ(s.failed, 1u);
    EXPECT_DOUBLE_EQ(s.mean, 2.5);
    EXPECT_DOUBLE_EQ(s.max, 4.0);
    EXPECT_DOUBLE_EQ(s.rms, std::sqrt(30.0 / 4.0));
    EXPECT_DOUBLE_EQ(s.p95, 4.0);
    EXPECT_EQ(errorStats({}).count, 0u);
    EXPECT_DOUBLE_EQ(angleDegrees(Vec3d(1, 0, 0), Vec3d(0, 2, 0)), 90.0);
    EXPECT_DOUBLE_EQ(angleDegrees(Vec3d(1, 0, 0), Vec3d(-1, 0, 0)), 180.0);
}

TEST(MeshError, ClosestPointsOnAReferenceMeshMatchBruteForce)
{
    const PolygonMesh cube = unitCube();
    const MeshDistance ref(cube, 0.3);
    EXPECT_EQ(ref.triangleCount(), 12u);
    EXPECT_DOUBLE_EQ(ref.closest(Vec3d(0.5, 0.5, 3.0)).distance, 2.0);
    EXPECT_DOUBLE_EQ(ref.closest(Vec3d(0.5, 0.5, 0.25)).distance, 0.25);
    EXPECT_DOUBLE_EQ(ref.closest(Vec3d(2.0, 2.0, 0.5)).distance, std::sqrt(2.0));
    // Reference normals point out of the cube (towards larger values of a level set).
    const MeshDistance::Hit top = ref.closest(Vec3d(0.5, 0.5, 1.5));
    EXPECT_NEAR(ref.normal(top.triangle).z(), 1.0, 1e-12);

    // A finer mesh: a BCC sphere. The bucketed search must find what testing every triangle
    // finds (one bucket holding the whole mesh), at points near and far.
    const BccFloatGrid g = createBccLevelSetSphere(6.0, Vec3d(0.0), 1.0, 3.0);
    const PolygonMesh mesh = extractIsosurface(g, 0.0, Method::MMH);
    const MeshDistance sphere(mesh);
    const MeshDistance exhaustive(mesh, 1000.0);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-12.0, 12.0);
    for (int i = 0; i < 300; ++i) {
        const Vec3d p(u(rng), u(rng), u(rng));
        const MeshDistance::Hit hit = sphere.closest(p), all = exhaustive.closest(p);
        EXPECT_DOUBLE_EQ(hit.distance, all.distance);
        EXPECT_NEAR((hit.closest - p).length(), hit.distance, 1e-9);
        // A sphere mesh: the distance is about | |p| − 6 |.
        EXPECT_NEAR(hit.distance, std::abs(p.length() - 6.0), 0.3);
    }
}

TEST(MeshError, MeshErrorAgainstAReferenceMeshOfItselfIsZero)
{
    const BccFloatGrid g = createBccLevelSetSphere(5.0, Vec3d(0.0), 1.0, 3.0);
    const PolygonMesh mesh = extractIsosurface(g, 0.0, Method::MT);
    const MeshDistance ref(mesh);
    EXPECT_LT(pointDistanceError(mesh, ref).max, 1e-12);
    EXPECT_LT(faceNormalError(mesh, ref).max, 1e-6);
    // A sphere's mesh is near the sphere, and its normals point outwards.
    const AnalyticSurface s = sphereSurface(Vec3d(0.0), 5.0);
    EXPECT_LT(pointDistanceError(mesh, s, 1.0).max, 0.2);
    EXPECT_LT(faceNormalError(mesh, s).mean, 20.0);
    EXPECT_LT(vertexNormalError(mesh, gradientNormals(g, mesh), s).mean, 5.0);
}

TEST(MeshError, VolumeToMeshReferenceMeshesASphere)
{
    const openvdb::FloatGrid::Ptr c = createCartesianLevelSetSphere(8.0f, openvdb::Vec3f(0.0f), 1.0f, 3.0f);
    const PolygonMesh mesh = openvdbVolumeToMesh(*c, 0.0, 0.0, 1);
    ASSERT_FALSE(mesh.empty());
    EXPECT_LT(pointDistanceError(mesh, sphereSurface(Vec3d(0.0), 8.0), 1.0).max, 0.1);
    // Its quads face inwards as our triangles do, so their normals point outwards here.
    EXPECT_LT(faceNormalError(mesh, sphereSurface(Vec3d(0.0), 8.0)).mean, 10.0);
}

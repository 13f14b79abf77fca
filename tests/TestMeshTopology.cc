// TestMeshTopology.cc: analyseMeshTopology and the triangle-quality helpers on hand-built meshes
// whose answers are known (Euler characteristics, components, manifoldness, volumes).
#include <bccvdb/analysis/MeshTopology.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

using namespace bccvdb;
using openvdb::Vec3I;
using openvdb::Vec3s;
using openvdb::Vec4I;

namespace {

/// Unit-corner tetrahedron, faces wound outwards; volume 1/6.
PolygonMesh tetrahedron(const Vec3s& offset = Vec3s(0.0f))
{
    PolygonMesh m;
    m.points = {offset + Vec3s(0, 0, 0), offset + Vec3s(1, 0, 0), offset + Vec3s(0, 1, 0),
        offset + Vec3s(0, 0, 1)};
    m.triangles = {Vec3I(0, 2, 1), Vec3I(0, 1, 3), Vec3I(0, 3, 2), Vec3I(1, 2, 3)};
    return m;
}

/// Cube [0,s]^3 + offset as six quads wound outwards.
PolygonMesh cube(float s = 1.0f, const Vec3s& offset = Vec3s(0.0f))
{
    PolygonMesh m;
    for (int i = 0; i < 8; ++i) {
        m.points.push_back(
            offset + s * Vec3s(float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)));
    }
    // Point index = x + 2y + 4z.
    m.quads = {Vec4I(0, 2, 3, 1), // z = 0, normal -z
        Vec4I(4, 5, 7, 6),        // z = 1, +z
        Vec4I(0, 1, 5, 4),        // y = 0, -y
        Vec4I(2, 6, 7, 3),        // y = 1, +y
        Vec4I(0, 4, 6, 2),        // x = 0, -x
        Vec4I(1, 3, 7, 5)};       // x = 1, +x
    return m;
}

PolygonMesh flipped(PolygonMesh m)
{
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
    for (auto& q : m.quads) std::swap(q[1], q[3]);
    return m;
}

PolygonMesh triangulated(const PolygonMesh& m)
{
    PolygonMesh out;
    out.points = m.points;
    out.triangles = m.triangles;
    for (const auto& q : m.quads) {
        out.triangles.emplace_back(q[0], q[1], q[2]);
        out.triangles.emplace_back(q[0], q[2], q[3]);
    }
    return out;
}

PolygonMesh merged(const PolygonMesh& a, const PolygonMesh& b)
{
    PolygonMesh m = a;
    const auto base = openvdb::Index32(a.points.size());
    m.points.insert(m.points.end(), b.points.begin(), b.points.end());
    for (auto t : b.triangles) m.triangles.emplace_back(t[0] + base, t[1] + base, t[2] + base);
    for (auto q : b.quads) m.quads.emplace_back(q[0] + base, q[1] + base, q[2] + base, q[3] + base);
    return m;
}

/// Torus with radii R > r from an nu x nv grid of quads, wound outwards.
PolygonMesh torus(int nu, int nv, double R = 2.0, double r = 0.5, bool asTriangles = false)
{
    PolygonMesh m;
    for (int i = 0; i < nu; ++i) {
        const double u = 2.0 * M_PI * i / nu;
        for (int j = 0; j < nv; ++j) {
            const double v = 2.0 * M_PI * j / nv;
            m.points.emplace_back(float((R + r * std::cos(v)) * std::cos(u)),
                float((R + r * std::cos(v)) * std::sin(u)), float(r * std::sin(v)));
        }
    }
    auto id = [&](int i, int j) { return openvdb::Index32(((i + nu) % nu) * nv + (j + nv) % nv); };
    for (int i = 0; i < nu; ++i) {
        for (int j = 0; j < nv; ++j) {
            // d/du x d/dv points outwards (at u = v = 0 it is +y x +z = +x).
            const Vec4I q(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (asTriangles) {
                m.triangles.emplace_back(q[0], q[1], q[2]);
                m.triangles.emplace_back(q[0], q[2], q[3]);
            } else {
                m.quads.push_back(q);
            }
        }
    }
    return m;
}

/// Square pyramid with apex at @a apex pointing along +z (up) or -z, base a closed quad.
PolygonMesh pyramid(const Vec3s& apex, bool up)
{
    PolygonMesh m;
    const float dz = up ? -1.0f : 1.0f;
    m.points = {apex, apex + Vec3s(-1, -1, dz), apex + Vec3s(1, -1, dz), apex + Vec3s(1, 1, dz),
        apex + Vec3s(-1, 1, dz)};
    for (int k = 0; k < 4; ++k) {
        m.triangles.emplace_back(0, 1 + k, 1 + (k + 1) % 4);
    }
    m.quads.emplace_back(1, 4, 3, 2);
    // Sides as built wind counter-clockwise seen from above; for the downward pyramid flip all.
    if (!up) m = flipped(m);
    return m;
}

} // namespace

TEST(MeshTopology, TetrahedronIsAClosedSphere)
{
    const MeshTopology t = analyseMeshTopology(tetrahedron());
    EXPECT_EQ(t.points, 4u);
    EXPECT_EQ(t.referencedPoints, 4u);
    EXPECT_EQ(t.faces, 4u);
    EXPECT_EQ(t.edges, 6u);
    EXPECT_EQ(t.boundaryEdges, 0u);
    EXPECT_EQ(t.nonManifoldEdges, 0u);
    EXPECT_EQ(t.nonManifoldVertices, 0u);
    EXPECT_TRUE(t.orientationConsistent());
    EXPECT_EQ(t.eulerCharacteristic, 2);
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(t.degenerateFaces, 0u);
    EXPECT_EQ(t.duplicatedPoints, 0u);
    EXPECT_EQ(t.unreferencedPoints, 0u);
    EXPECT_TRUE(t.closedManifold());
    EXPECT_NEAR(t.signedVolume, 1.0 / 6.0, 1e-12);
    EXPECT_NEAR(t.area, 1.5 + std::sqrt(3.0) / 2.0, 1e-6);
    ASSERT_EQ(t.componentTopology.size(), 1u);
    EXPECT_EQ(t.componentTopology[0].eulerCharacteristic, 2);
    EXPECT_EQ(t.componentTopology[0].genus, 0);
    EXPECT_EQ(t.componentTopology[0].boundaryLoops, 0);
    EXPECT_TRUE(t.componentTopology[0].closedManifold);
}

TEST(MeshTopology, CubeOfQuadsCountsQuadsAsOneFace)
{
    const MeshTopology t = analyseMeshTopology(cube());
    EXPECT_EQ(t.faces, 6u);
    EXPECT_EQ(t.quads, 6u);
    EXPECT_EQ(t.edges, 12u); // quad diagonals are not edges
    EXPECT_EQ(t.eulerCharacteristic, 2);
    EXPECT_TRUE(t.closedManifold());
    EXPECT_EQ(t.components, 1u);
    EXPECT_NEAR(t.area, 6.0, 1e-12);
    EXPECT_NEAR(t.signedVolume, 1.0, 1e-12);

    // Split into triangles: same surface, more faces and edges, same χ.
    const MeshTopology s = analyseMeshTopology(triangulated(cube()));
    EXPECT_EQ(s.faces, 12u);
    EXPECT_EQ(s.edges, 18u);
    EXPECT_EQ(s.eulerCharacteristic, 2);
    EXPECT_TRUE(s.closedManifold());
    EXPECT_NEAR(s.signedVolume, 1.0, 1e-12);
}

TEST(MeshTopology, SignedVolumeOfUnitCubeIsPlusOneAndFlippedMinusOne)
{
    EXPECT_NEAR(analyseMeshTopology(cube()).signedVolume, 1.0, 1e-12);
    const MeshTopology f = analyseMeshTopology(flipped(cube()));
    EXPECT_NEAR(f.signedVolume, -1.0, 1e-12);
    EXPECT_TRUE(f.closedManifold()); // consistently oriented, just inwards
    // Far from the origin the volume keeps its precision.
    EXPECT_NEAR(
        analyseMeshTopology(cube(2.0f, Vec3s(1000.0f, -2000.0f, 500.0f))).signedVolume, 8.0, 1e-6);
}

TEST(MeshTopology, TorusHasEulerCharacteristicZeroAndGenusOne)
{
    for (bool tris : {false, true}) {
        const double R = 2.0, r = 0.5;
        const MeshTopology t = analyseMeshTopology(torus(48, 24, R, r, tris));
        EXPECT_EQ(t.eulerCharacteristic, 0);
        EXPECT_TRUE(t.closedManifold());
        EXPECT_EQ(t.components, 1u);
        ASSERT_EQ(t.componentTopology.size(), 1u);
        EXPECT_EQ(t.componentTopology[0].genus, 1);
        // The inscribed polyhedron's volume falls a little short of 2π²Rr².
        const double exact = 2.0 * M_PI * M_PI * R * r * r;
        EXPECT_GT(t.signedVolume, 0.97 * exact);
        EXPECT_LT(t.signedVolume, exact);
    }
}

TEST(MeshTopology, TwoDisjointSpheresAreTwoComponentsWithEulerFour)
{
    const PolygonMesh m = merged(tetrahedron(), cube(1.0f, Vec3s(5.0f, 0.0f, 0.0f)));
    const MeshTopology t = analyseMeshTopology(m);
    EXPECT_EQ(t.components, 2u);
    EXPECT_EQ(t.eulerCharacteristic, 4);
    EXPECT_TRUE(t.closedManifold());
    EXPECT_NEAR(t.signedVolume, 1.0 + 1.0 / 6.0, 1e-12);
    ASSERT_EQ(t.componentTopology.size(), 2u);
    EXPECT_EQ(t.componentTopology[0].faces, 6u); // largest first: the cube's 6 quads
    EXPECT_EQ(t.componentTopology[1].faces, 4u);
    for (const auto& c : t.componentTopology) {
        EXPECT_EQ(c.eulerCharacteristic, 2);
        EXPECT_EQ(c.genus, 0);
    }
}

TEST(MeshTopology, OpenSquareHasFourBoundaryEdges)
{
    PolygonMesh m;
    m.points = {Vec3s(0, 0, 0), Vec3s(1, 0, 0), Vec3s(1, 1, 0), Vec3s(0, 1, 0)};
    m.triangles = {Vec3I(0, 1, 2), Vec3I(0, 2, 3)};
    const MeshTopology t = analyseMeshTopology(m);
    EXPECT_EQ(t.edges, 5u);
    EXPECT_EQ(t.boundaryEdges, 4u);
    EXPECT_EQ(t.nonManifoldVertices, 0u); // boundary vertices with one half-disc fan are fine
    EXPECT_TRUE(t.orientationConsistent());
    EXPECT_FALSE(t.closedManifold());
    EXPECT_EQ(t.eulerCharacteristic, 1);
    EXPECT_NEAR(t.area, 1.0, 1e-12);
    ASSERT_EQ(t.componentTopology.size(), 1u);
    EXPECT_EQ(t.componentTopology[0].boundaryLoops, 1);
    EXPECT_EQ(t.componentTopology[0].genus, 0); // a disc
    EXPECT_FALSE(t.componentTopology[0].closedManifold);
}

TEST(MeshTopology, FlippedFaceBreaksOrientation)
{
    PolygonMesh m = tetrahedron();
    std::swap(m.triangles[3][1], m.triangles[3][2]);
    const MeshTopology t = analyseMeshTopology(m);
    EXPECT_EQ(t.inconsistentEdges, 3u);
    EXPECT_FALSE(t.orientationConsistent());
    EXPECT_FALSE(t.closedManifold());
    EXPECT_EQ(t.boundaryEdges, 0u);
    EXPECT_EQ(t.nonManifoldVertices, 0u);
    EXPECT_EQ(t.eulerCharacteristic, 2);
    EXPECT_EQ(t.componentTopology[0].genus, -1);
}

TEST(MeshTopology, BowtieVertexOfTwoConesIsNonManifold)
{
    // Two closed pyramids touching at their apex: every edge has two faces, yet the apex has two
    // fans of faces around it.
    const PolygonMesh a = pyramid(Vec3s(0.0f), true);
    const PolygonMesh b = pyramid(Vec3s(0.0f), false);
    // b's apex (its point 0) becomes a's point 0; its other points follow a's.
    PolygonMesh m = a;
    const auto base = openvdb::Index32(a.points.size() - 1);
    for (size_t i = 1; i < b.points.size(); ++i) m.points.push_back(b.points[i]);
    auto remap = [&](openvdb::Index32 i) { return i == 0 ? 0u : i + base; };
    for (auto t : b.triangles) m.triangles.emplace_back(remap(t[0]), remap(t[1]), remap(t[2]));
    for (auto q : b.quads) m.quads.emplace_back(remap(q[0]), remap(q[1]), remap(q[2]), remap(q[3]));

    const MeshTopology ta = analyseMeshTopology(a);
    EXPECT_TRUE(ta.closedManifold());
    EXPECT_NEAR(ta.signedVolume, 4.0 / 3.0, 1e-9);
    EXPECT_NEAR(analyseMeshTopology(b).signedVolume, 4.0 / 3.0, 1e-9);

    const MeshTopology t = analyseMeshTopology(m);
    EXPECT_EQ(t.points, 9u);
    EXPECT_EQ(t.nonManifoldEdges, 0u);
    EXPECT_EQ(t.boundaryEdges, 0u);
    EXPECT_TRUE(t.orientationConsistent());
    EXPECT_EQ(t.nonManifoldVertices, 1u);
    EXPECT_FALSE(t.closedManifold());
    EXPECT_EQ(t.components, 2u); // joined by a vertex, not by an edge
    EXPECT_EQ(t.eulerCharacteristic, 9 - 16 + 10);
    ASSERT_EQ(t.componentTopology.size(), 2u);
    for (const auto& c : t.componentTopology) {
        EXPECT_EQ(c.vertices, 5u); // the apex counts in both
        EXPECT_EQ(c.eulerCharacteristic, 2);
        EXPECT_EQ(c.genus, -1); // touches a non-manifold vertex
        EXPECT_FALSE(c.closedManifold);
    }
}

TEST(MeshTopology, OpenConesSharingAnApexAreNonManifoldWithManifoldEdges)
{
    // Without bases: two discs whose centres are one point. All edges have one or two faces.
    PolygonMesh m;
    m.points = {Vec3s(0, 0, 0)};
    for (float dz : {-1.0f, 1.0f})
        for (int k = 0; k < 4; ++k) {
            const double a = M_PI / 2 * k;
            m.points.emplace_back(float(std::cos(a)), float(std::sin(a)), dz);
        }
    for (int c = 0; c < 2; ++c)
        for (int k = 0; k < 4; ++k) {
            m.triangles.emplace_back(0, 1 + 4 * c + k, 1 + 4 * c + (k + 1) % 4);
        }
    const MeshTopology t = analyseMeshTopology(m);
    EXPECT_EQ(t.nonManifoldEdges, 0u);
    EXPECT_EQ(t.boundaryEdges, 8u);
    EXPECT_EQ(t.nonManifoldVertices, 1u);
    EXPECT_EQ(t.components, 2u);
}

TEST(MeshTopology, EdgeOfThreeFacesIsNonManifold)
{
    PolygonMesh m;
    m.points = {Vec3s(0, 0, 0), Vec3s(0, 0, 1), Vec3s(1, 0, 0), Vec3s(0, 1, 0), Vec3s(-1, -1, 0)};
    m.triangles = {Vec3I(0, 1, 2), Vec3I(1, 0, 3), Vec3I(0, 1, 4)};
    const MeshTopology t = analyseMeshTopology(m);
    EXPECT_EQ(t.nonManifoldEdges, 1u);
    EXPECT_EQ(t.nonManifoldVertices, 2u); // both ends of the edge
    EXPECT_EQ(t.inconsistentEdges, 1u);   // 2 one way, 1 the other
    EXPECT_EQ(t.boundaryEdges, 6u);
    EXPECT_EQ(t.components, 1u);
    EXPECT_FALSE(t.closedManifold());
}

TEST(MeshTopology, DuplicatedPointRevealsAMissedWeld)
{
    PolygonMesh m = tetrahedron();
    m.points.push_back(m.points[0]); // point 4 duplicates point 0
    m.triangles[0] = Vec3I(4, 2, 1); // one face uses the copy
    const MeshTopology t = analyseMeshTopology(m);
    EXPECT_EQ(t.duplicatedPoints, 1u);
    EXPECT_EQ(t.boundaryEdges, 4u); // the unwelded face and the two edges it no longer shares
    EXPECT_FALSE(t.closedManifold());
    EXPECT_EQ(t.unreferencedPoints, 0u);

    // Off by 1e-6: not equal, but within a tolerance.
    m.points[4] += Vec3s(1e-6f, 0.0f, 0.0f);
    EXPECT_EQ(analyseMeshTopology(m).duplicatedPoints, 0u);
    MeshTopologyOptions opt;
    opt.duplicateTolerance = 1e-5;
    EXPECT_EQ(analyseMeshTopology(m, opt).duplicatedPoints, 1u);
    opt.duplicateTolerance = 1e-7;
    EXPECT_EQ(analyseMeshTopology(m, opt).duplicatedPoints, 0u);

    // -0 and +0 are the same position.
    PolygonMesh z;
    z.points = {Vec3s(0.0f, 1.0f, 2.0f), Vec3s(-0.0f, 1.0f, 2.0f)};
    EXPECT_EQ(analyseMeshTopology(z).duplicatedPoints, 1u);
}

TEST(MeshTopology, UnreferencedPointsAreLeftOutOfEuler)
{
    PolygonMesh m = tetrahedron();
    m.points.emplace_back(7.0f, 7.0f, 7.0f);
    const MeshTopology t = analyseMeshTopology(m);
    EXPECT_EQ(t.unreferencedPoints, 1u);
    EXPECT_EQ(t.referencedPoints, 4u);
    EXPECT_EQ(t.eulerCharacteristic, 2);
    EXPECT_TRUE(t.closedManifold());
}

TEST(MeshTopology, DegenerateFacesAreCounted)
{
    PolygonMesh m = tetrahedron();
    m.points.emplace_back(0.5f, 0.0f, 0.0f); // 4: on edge 0-1
    m.triangles.emplace_back(0, 0, 2);       // repeated index
    m.triangles.emplace_back(0, 4, 1);       // collinear: zero area
    m.quads.emplace_back(1, 2, 3, 2);        // repeated index
    const MeshTopology t = analyseMeshTopology(m);
    EXPECT_EQ(t.degenerateFaces, 3u);
    EXPECT_EQ(t.repeatedIndexFaces, 2u);
    EXPECT_EQ(t.faces, 7u);
    // The collinear triangle takes part in topology; the repeated-index faces do not.
    EXPECT_EQ(t.referencedPoints, 5u);
    EXPECT_EQ(t.edges, 8u);
    EXPECT_EQ(t.eulerCharacteristic, 5 - 8 + 5);
    EXPECT_EQ(t.nonManifoldEdges, 1u); // 0-1 now has three faces

    MeshTopologyOptions opt;
    opt.degenerateArea = 0.1; // the tetrahedron's faces span 0.5, 0.5, 0.5 and √3/2
    EXPECT_EQ(analyseMeshTopology(tetrahedron(), opt).degenerateFaces, 0u);
    opt.degenerateArea = 0.6;
    EXPECT_EQ(analyseMeshTopology(tetrahedron(), opt).degenerateFaces, 3u);
}

TEST(MeshTopology, QuadAreaAndVolumeUseTheZeroTwoDiagonal)
{
    // A non-planar quad: the 0-2 split and the 1-3 split span different areas.
    PolygonMesh m;
    m.points = {Vec3s(0, 0, 0), Vec3s(1, 0, 0), Vec3s(1, 1, 1), Vec3s(0, 1, 0)};
    m.quads = {Vec4I(0, 1, 2, 3)};
    auto triArea = [&](int i, int j, int k) {
        const openvdb::Vec3d a = m.points[i], b = m.points[j], c = m.points[k];
        return 0.5 * (b - a).cross(c - a).length();
    };
    const double split02 = triArea(0, 1, 2) + triArea(0, 2, 3);
    const double split13 = triArea(1, 2, 3) + triArea(1, 3, 0);
    ASSERT_GT(std::abs(split02 - split13), 1e-3);
    EXPECT_NEAR(analyseMeshTopology(m).area, split02, 1e-12);
    EXPECT_EQ(analyseMeshTopology(m).edges, 4u);
    EXPECT_EQ(analyseMeshTopology(m).boundaryEdges, 4u);
}

TEST(MeshTopology, OutOfRangeIndexThrows)
{
    PolygonMesh m = tetrahedron();
    m.triangles.emplace_back(0, 1, 9);
    EXPECT_THROW(analyseMeshTopology(m), openvdb::ValueError);
    EXPECT_THROW(triangleMinAngles(m), openvdb::ValueError);
}

TEST(MeshTopology, EmptyMeshIsTriviallyClosed)
{
    const MeshTopology t = analyseMeshTopology(PolygonMesh{});
    EXPECT_EQ(t.faces, 0u);
    EXPECT_EQ(t.components, 0u);
    EXPECT_EQ(t.eulerCharacteristic, 0);
    EXPECT_TRUE(t.closedManifold());
    EXPECT_FALSE(t.report().empty());
}

TEST(MeshTopology, TriangleQualityMeasuresSmallestAngles)
{
    using openvdb::Vec3d;
    EXPECT_NEAR(triangleMinAngle(Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(0.5, std::sqrt(0.75), 0)),
        60.0, 1e-9);
    EXPECT_NEAR(triangleMinAngle(Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(0, 1, 0)), 45.0, 1e-9);
    EXPECT_NEAR(triangleMinAngle(Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(0, 0.01, 0)),
        std::atan(0.01) * 180.0 / M_PI, 1e-9);
    EXPECT_EQ(triangleMinAngle(Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(2, 0, 0)), 0.0);

    PolygonMesh m;
    m.points = {Vec3s(0, 0, 0), Vec3s(1, 0, 0), Vec3s(0, 1, 0), Vec3s(10, 0.5f, 0)};
    m.triangles = {Vec3I(0, 1, 2), Vec3I(0, 1, 3)}; // 45° and a sliver
    const TriangleQuality q = triangleQuality(m);
    EXPECT_EQ(q.triangles, 2u);
    EXPECT_NEAR(q.shareBelowThreshold, 0.5, 1e-12);
    EXPECT_LT(q.minAngle, 10.0);
    EXPECT_NEAR(triangleMinAngles(m)[0], 45.0, 1e-6);
    EXPECT_NEAR(triangleQuality(cube()).minAngle, 45.0, 1e-6); // quads as two right triangles
    EXPECT_EQ(triangleQuality(cube()).triangles, 12u);
}

TEST(MeshTopology, HandlesAMillionTrianglesInLinearTime)
{
    const PolygonMesh m = torus(1000, 500, 2.0, 0.5, true);
    ASSERT_EQ(m.triangles.size(), 1000000u);
    const auto start = std::chrono::steady_clock::now();
    const MeshTopology t = analyseMeshTopology(m);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(t.eulerCharacteristic, 0);
    EXPECT_EQ(t.edges, 1500000u);
    EXPECT_TRUE(t.closedManifold());
    EXPECT_EQ(t.componentTopology.at(0).genus, 1);
    RecordProperty("seconds", std::to_string(seconds));
    EXPECT_LT(seconds, 20.0); // generous: shared, sanitized builds; about 0.2 s in Release
}

// TestOpenVdbAgreement.cc: where our meshes and OpenVDB's volumeToMesh mean the same thing, they
// agree: winding, enclosed volume of level-set spheres, and one point per sign-changing edge.
// The only test translation unit that includes OpenVDB's VolumeToMesh.h.
#include <bccvdb/extract/Extract.h>
#include <bccvdb/io/MeshIO.h>
#include <bccvdb/analysis/MeshTopology.h>
#include <bccvdb/core/Synthetic.h>

#include <openvdb/tools/VolumeToMesh.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

using namespace bccvdb;

namespace {
PolygonMesh volumeToMesh(const openvdb::FloatGrid& g, double iso)
{
    PolygonMesh m;
    openvdb::tools::volumeToMesh(g, m.points, m.triangles, m.quads, iso, 0.0);
    return m;
}
} // namespace

TEST(OpenVdbAgreement, LevelSetSpheresEncloseTheirVolumeWithVolumeToMeshWinding)
{
    const double r = 20.0, h = 1.0;
    const double exact = 4.0 / 3.0 * M_PI * r * r * r;
    const auto cart = createCartesianLevelSetSphere(float(r), openvdb::Vec3f(0.5f, -0.25f, 0.125f), float(h), 3.0f);
    const MeshTopology vdb = analyseMeshTopology(volumeToMesh(*cart, 0.0));
    ASSERT_TRUE(vdb.closedManifold());
    // volumeToMesh winds clockwise (Houdini): its signed volume is negative. Ours must match.
    EXPECT_LT(vdb.signedVolume, 0.0);
    const MeshTopology mc = analyseMeshTopology(marchingCubes(*cart, 0.0));
    EXPECT_TRUE(mc.closedManifold());
    EXPECT_EQ(mc.components, 1u);
    EXPECT_EQ(mc.eulerCharacteristic, 2);
    // Piecewise-linear surfaces inscribed in a sphere lose a little volume; 1% at r = 20 voxels
    // leaves room for that (measured: well under 0.5%) while catching any real error.
    EXPECT_NEAR(-mc.signedVolume / exact, 1.0, 0.01);
    const BccFloatGrid bcc = createBccLevelSetSphereWorldBand(
        r, openvdb::Vec3d(0.5, -0.25, 0.125), std::sqrt(2.0) * h, 3.0 * h);
    for (Method m : {Method::MT, Method::MO, Method::MMO, Method::MOAVG, Method::MMH}) {
        const MeshTopology t = analyseMeshTopology(extractIsosurface(bcc, 0.0, m));
        EXPECT_TRUE(t.closedManifold()) << methodName(m);
        EXPECT_EQ(t.components, 1u) << methodName(m);
        EXPECT_EQ(t.eulerCharacteristic, 2) << methodName(m);
        EXPECT_NEAR(-t.signedVolume / exact, 1.0, 0.01) << methodName(m);
    }
}

TEST(OpenVdbAgreement, MarchingCubesHasAPointForEveryQuadOfVolumeToMesh)
{
    // volumeToMesh (adaptivity 0) emits one quad per sign-changing voxel edge; our MC puts one
    // welded point on each such edge. On a narrow-band level set every such edge lies in the band.
    const auto g = createCartesianLevelSetSphere(13.3f, openvdb::Vec3f(0.3f, 0.1f, -0.2f), 1.0f, 3.0f);
    const PolygonMesh vdb = volumeToMesh(*g, 0.0);
    const PolygonMesh ours = marchingCubes(*g, 0.0);
    EXPECT_EQ(ours.points.size(), vdb.quads.size() + vdb.triangles.size());
}

TEST(OpenVdbAgreement, FilesAreWoundCounterClockwiseSeenFromOutside)
{
    const BccFloatGrid bcc = createBccLevelSetSphere(10.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    const PolygonMesh mesh = extractIsosurface(bcc, 0.0, Method::MMH);
    const std::string path =
        (std::filesystem::temp_directory_path() / ("bccvdb_orient_" + std::to_string(::getpid()) + ".stl")).string();
    writeMesh(path, mesh);
    std::ifstream in(path, std::ios::binary);
    std::string b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::filesystem::remove(path);
    ASSERT_EQ(b.size(), 84u + 50u * mesh.triangles.size());
    // The facets as stored: counter-clockwise seen from outside gives a positive signed volume,
    // and each stored facet normal agrees with its own vertex order.
    double volume = 0.0;
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
        float f[12];
        std::memcpy(f, b.data() + 84 + 50 * t, sizeof f);
        const openvdb::Vec3d n(f[0], f[1], f[2]), a(f[3], f[4], f[5]), p(f[6], f[7], f[8]), c(f[9], f[10], f[11]);
        volume += a.dot(p.cross(c)) / 6.0;
        const openvdb::Vec3d cross = (p - a).cross(c - a);
        if (cross.length() > 1e-12) {
            EXPECT_GT(n.dot(cross), 0.0);
        }
    }
    EXPECT_NEAR(volume / (4.0 / 3.0 * M_PI * 1000.0), 1.0, 0.02);
}

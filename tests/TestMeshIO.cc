// TestMeshIO.cc: meshes through PLY (binary, ASCII), OBJ and STL: exact round trips, files from
// other programs, and errors that name the file and the problem.
#include <bccvdb/io/MeshIO.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

using namespace bccvdb;
using openvdb::Vec3s;
namespace fs = std::filesystem;

namespace {

using namespace bccvdb::testutil;

/// Points whose decimal forms are awkward (0.1, 1/3, tiny, huge, negative zero), triangles and
/// quads mixed.
PolygonMesh awkwardMesh()
{
    PolygonMesh m;
    m.points = {Vec3s(0.1f, 1.0f / 3.0f, -2.5e-7f), Vec3s(1e20f, -0.0f, 3.0f),
        Vec3s(std::nextafter(1.0f, 2.0f), 123456.79f, -7.0f), Vec3s(0.0f, 0.0f, 1.0f),
        Vec3s(std::numeric_limits<float>::denorm_min(), 5.5f, 6.25f), Vec3s(-1.0f, -2.0f, -3.0f)};
    m.triangles = {openvdb::Vec3I(0, 1, 2), openvdb::Vec3I(2, 3, 4), openvdb::Vec3I(5, 0, 3)};
    m.quads = {openvdb::Vec4I(0, 1, 3, 4), openvdb::Vec4I(5, 4, 3, 2)};
    return m;
}

std::vector<Vec3s> someNormals(size_t n)
{
    std::vector<Vec3s> v;
    for (size_t i = 0; i < n; ++i)
        v.emplace_back(0.1f * float(i), -1.0f / float(i + 3), 0.7f);
    return v;
}

void expectSameMesh(const PolygonMesh& a, const PolygonMesh& b)
{
    ASSERT_EQ(a.points.size(), b.points.size());
    for (size_t i = 0; i < a.points.size(); ++i) {
        for (int k = 0; k < 3; ++k) {
            // Bitwise: -0.0 stays -0.0 and denormals survive.
            const float x = a.points[i][k], y = b.points[i][k];
            EXPECT_EQ(std::memcmp(&x, &y, 4), 0)
                << "point " << i << " axis " << k << ": " << x << " vs " << y;
        }
    }
    EXPECT_EQ(a.triangles, b.triangles);
    EXPECT_EQ(a.quads, b.quads);
}

} // namespace

TEST(MeshIO, EveryReadableFormatRoundTripsExactlyWithNormals)
{
    TempDir dir("mesh");
    const PolygonMesh mesh = awkwardMesh();
    const std::vector<Vec3s> normals = someNormals(mesh.points.size());
    for (MeshFormat f : {MeshFormat::PlyBinary, MeshFormat::PlyAscii, MeshFormat::Obj}) {
        SCOPED_TRACE(meshFormatName(f));
        const std::string p = dir.file(std::string("m.") + meshFormatName(f));
        writeMesh(p, mesh, f, normals);
        std::vector<Vec3s> n;
        expectSameMesh(mesh, readMesh(p, &n));
        EXPECT_EQ(n, normals);
        // Without normals, none come back.
        writeMesh(p, mesh, f);
        expectSameMesh(mesh, readMesh(p, &n));
        EXPECT_TRUE(n.empty());
    }
}

TEST(MeshIO, EmptyMeshRoundTrips)
{
    TempDir dir("mesh");
    for (MeshFormat f : {MeshFormat::PlyBinary, MeshFormat::PlyAscii, MeshFormat::Obj}) {
        const std::string p = dir.file(std::string("e.") + meshFormatName(f));
        writeMesh(p, PolygonMesh(), f);
        const PolygonMesh m = readMesh(p);
        EXPECT_TRUE(m.points.empty());
        EXPECT_TRUE(m.empty());
    }
}

TEST(MeshIO, FormatFollowsTheExtensionUnlessGiven)
{
    TempDir dir("mesh");
    EXPECT_EQ(meshFormatFromPath("a/b.PLY"), MeshFormat::PlyBinary);
    EXPECT_EQ(meshFormatFromPath("x.obj"), MeshFormat::Obj);
    EXPECT_EQ(meshFormatFromPath("x.Stl"), MeshFormat::Stl);
    EXPECT_EQ(parseMeshFormat("ply-ascii"), MeshFormat::PlyAscii);
    EXPECT_CONTAINS(
        messageOf<openvdb::ValueError>([] { meshFormatFromPath("mesh.foo"); }), "'.foo'");
    EXPECT_CONTAINS(messageOf<openvdb::ValueError>([] { parseMeshFormat("vrml"); }), "'vrml'");
    const PolygonMesh mesh = awkwardMesh();
    writeMesh(dir.file("a.ply"), mesh);
    EXPECT_EQ(readText(dir.file("a.ply")).rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
    writeMesh(dir.file("b.ply"), mesh, MeshFormat::PlyAscii);
    EXPECT_EQ(readText(dir.file("b.ply")).rfind("ply\nformat ascii 1.0\n", 0), 0u);
    writeMesh(dir.file("c.obj"), mesh);
    // Files are wound counter-clockwise: the in-memory (volumeToMesh) face 0 1 2 becomes 1 3 2.
    EXPECT_NE(readText(dir.file("c.obj")).find("\nf 1 3 2\n"), std::string::npos);
    writeMesh(dir.file("d.stl"), mesh);
    EXPECT_EQ(fs::file_size(dir.file("d.stl")), 84u + 50u * mesh.triangleCount());
}

TEST(MeshIO, StlHasOneFacetPerTriangleWithUnitNormals)
{
    TempDir dir("mesh");
    const PolygonMesh mesh = awkwardMesh();
    const std::string p = dir.file("m.stl");
    writeMesh(p, mesh);
    const std::string b = readText(p);
    ASSERT_EQ(b.size(), 84u + 50u * 7u);
    EXPECT_NE(b.compare(0, 5, "solid"), 0); // would mark ASCII STL
    std::uint32_t count;
    std::memcpy(&count, b.data() + 80, 4);
    EXPECT_EQ(count, 7u);
    // Expected triangles: the three triangles, then each quad split along its 0-2 diagonal,
    // every face reversed into the file's counter-clockwise winding.
    std::vector<openvdb::Vec3I> tris;
    for (const auto& t : mesh.triangles) tris.emplace_back(t[0], t[2], t[1]);
    for (const auto& q : mesh.quads) {
        tris.emplace_back(q[0], q[3], q[2]);
        tris.emplace_back(q[0], q[2], q[1]);
    }
    for (size_t t = 0; t < tris.size(); ++t) {
        float f[12];
        std::memcpy(f, b.data() + 84 + 50 * t, sizeof(f));
        for (int c = 0; c < 3; ++c) {
            for (int k = 0; k < 3; ++k)
                EXPECT_EQ(f[3 + 3 * c + k], mesh.points[tris[t][c]][k]);
        }
        // Expected normal in double precision (the 1e20 coordinate overflows a float's square).
        const openvdb::Vec3d a(mesh.points[tris[t][0]]);
        openvdb::Vec3d n = (openvdb::Vec3d(mesh.points[tris[t][1]]) - a)
                               .cross(openvdb::Vec3d(mesh.points[tris[t][2]]) - a);
        if (n.length() > 0.0) {
            n.normalize();
            EXPECT_NEAR(Vec3s(f[0], f[1], f[2]).length(), 1.0f, 1e-5f);
            EXPECT_NEAR(openvdb::Vec3d(f[0], f[1], f[2]).dot(n), 1.0, 1e-5);
        }
    }
}

TEST(MeshIO, ReadsPlyFilesFromOtherPrograms)
{
    TempDir dir("mesh");
    // ASCII with CRLF, comments, doubles, colours, an extra element, a pentagon and vertex_index.
    const std::string a = dir.file("foreign.ply");
    writeText(a,
        "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info nothing\r\n"
        "element vertex 5\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n"
        "property uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
        "element face 2\r\nproperty list uchar uint vertex_index\r\n"
        "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\n"
        "end_header\r\n"
        "0 0 0 255 0 0\r\n1 0 0 0 255 0\r\n1 1 0 0 0 255\r\n0 1 +0.5 1 2 3\r\n0.5 2 -1e-3 9 9 9\r\n"
        "5 0 1 2 4 3\r\n3 0 1 3\r\n0 1\r\n");
    std::vector<Vec3s> n{Vec3s(1.0f)};
    const PolygonMesh m = readMesh(a, &n);
    ASSERT_EQ(m.points.size(), 5u);
    EXPECT_EQ(m.points[3], Vec3s(0.0f, 1.0f, 0.5f));
    EXPECT_EQ(m.points[4], Vec3s(0.5f, 2.0f, -1e-3f));
    // The pentagon becomes a fan of three triangles.
    EXPECT_EQ(
        m.triangles, (std::vector<openvdb::Vec3I>{openvdb::Vec3I(0, 2, 1), openvdb::Vec3I(0, 4, 2),
                         openvdb::Vec3I(0, 3, 4), openvdb::Vec3I(0, 3, 1)}));
    EXPECT_TRUE(m.quads.empty());
    EXPECT_TRUE(n.empty());

    // Binary big-endian with a short face list count and int16 indices.
    std::string b = "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\n"
                    "property float y\nproperty float z\nelement face 1\n"
                    "property list uchar short vertex_indices\nend_header\n";
    auto be32 = [&](float f) {
        std::uint32_t u;
        std::memcpy(&u, &f, 4);
        for (int k = 3; k >= 0; --k)
            b.push_back(char((u >> (8 * k)) & 0xff));
    };
    for (int i = 0; i < 4; ++i) {
        be32(float(i));
        be32(0.25f * float(i));
        be32(-float(i));
    }
    b.push_back(4);
    for (int i : {3, 2, 1, 0}) {
        b.push_back(0);
        b.push_back(char(i));
    }
    const std::string bp = dir.file("be.ply");
    writeText(bp, b);
    const PolygonMesh mb = readMesh(bp);
    ASSERT_EQ(mb.points.size(), 4u);
    EXPECT_EQ(mb.points[2], Vec3s(2.0f, 0.5f, -2.0f));
    ASSERT_EQ(mb.quads.size(), 1u);
    EXPECT_EQ(mb.quads[0], openvdb::Vec4I(3, 0, 1, 2)); // the file's 3 2 1 0, rewound
}

TEST(MeshIO, ReadsObjWithSlashFormsAndNegativeIndices)
{
    TempDir dir("mesh");
    const std::string p = dir.file("f.obj");
    writeText(p,
        "# comment\nmtllib x.mtl\no thing\nv 0 0 0\nv 1 0 0 1.0\nv 1 1 0\nv 0 1 0\n"
        "vt 0 0\nvn 0 0 1\ng group\ns off\nusemtl m\n"
        "f 1/1/1 2/1/1 3/1/1\nf -4//1 -2//1 -1//1\nf 1/1 2/1 3/1 4/1\nf 1 2 3 4 1\nl 1 2\n");
    std::vector<Vec3s> n;
    const PolygonMesh m = readMesh(p, &n);
    ASSERT_EQ(m.points.size(), 4u);
    EXPECT_EQ(m.triangles.size(), 2u + 3u);
    EXPECT_EQ(m.triangles[1], openvdb::Vec3I(0, 3, 2)); // read back into volumeToMesh's winding
    ASSERT_EQ(m.quads.size(), 1u);
    EXPECT_EQ(m.quads[0], openvdb::Vec4I(0, 3, 2, 1));
    ASSERT_EQ(n.size(), 4u);
    EXPECT_EQ(n[0], Vec3s(0, 0, 1));
}

TEST(MeshIO, BadFilesGiveIoErrorsNamingTheFileAndTheProblem)
{
    TempDir dir("mesh");
    auto check = [&](const std::string& name, const std::string& text, const char* part) {
        const std::string p = dir.file(name);
        writeText(p, text);
        const std::string m = messageOf<openvdb::IoError>([&] { readMesh(p); });
        EXPECT_CONTAINS(m, p);
        EXPECT_CONTAINS(m, part);
    };
    const std::string m0 = messageOf<openvdb::IoError>([&] { readMesh(dir.file("missing.ply")); });
    EXPECT_CONTAINS(m0, "No such file");
    check("nohdr.ply", "ply\nformat ascii 1.0\nelement vertex 1\n", "end_header");
    check("fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "binary_middle_endian");
    check("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n",
        "'quad'");
    check("noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
        "x, y, z");
    check("short.ply",
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n1 2 3\n4 5\n",
        "ends early");
    check("num.ply",
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n1 2 abc\n",
        "'abc'");
    check("range.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
        "vertex 7");
    check("huge.ply",
        "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
        "property float y\nproperty float z\nend_header\nxyz",
        "4000000000");
    check("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 zero\n", "line 3");
    check("idx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "line 4");
    check("two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "at least three");

    // A truncated binary PLY written by us.
    const std::string good = dir.file("good.ply");
    writeMesh(good, awkwardMesh());
    const std::string bytes = readText(good);
    check("cut.ply", bytes.substr(0, bytes.size() - 3), "ends early");
}

TEST(MeshIO, WriteRefusesInconsistentMeshes)
{
    TempDir dir("mesh");
    PolygonMesh m = awkwardMesh();
    const std::string p = dir.file("x.ply");
    std::string e = messageOf<openvdb::ValueError>([&] { writeMesh(p, m, someNormals(2)); });
    EXPECT_CONTAINS(e, "2 normals given for 6 points");
    m.quads.emplace_back(0, 1, 2, 99);
    e = messageOf<openvdb::ValueError>([&] { writeMesh(p, m); });
    EXPECT_CONTAINS(e, p);
    EXPECT_CONTAINS(e, "quad 2 refers to point 99");
    EXPECT_FALSE(fs::exists(p));
}

TEST(MeshIO, AFileOfNeitherReadableFormatIsRefused)
{
    bccvdb::testutil::TempDir dir("meshio-neither");
    PolygonMesh m;
    m.points = {Vec3s(0, 0, 0), Vec3s(1, 0, 0), Vec3s(0, 1, 0)};
    m.triangles = {openvdb::Vec3I(0, 1, 2)};
    const std::string stl = dir.file("m.stl");
    writeMesh(stl, m);
    EXPECT_THROW(readMesh(stl), openvdb::IoError) << "a binary STL is no OBJ";
    const std::string text = dir.file("notes.obj");
    bccvdb::testutil::writeText(text, "hello world\nthis is no mesh\n");
    try {
        readMesh(text);
        ADD_FAILURE() << "a text without OBJ statements was read as a mesh";
    } catch (const openvdb::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("neither PLY nor OBJ"), std::string::npos) << e.what();
    }
    // An OBJ of comments alone is an empty mesh, as before.
    const std::string comments = dir.file("empty.obj");
    bccvdb::testutil::writeText(comments, "# nothing here\n\n");
    EXPECT_TRUE(readMesh(comments).empty());
}

// TestVdbIO.cc: .vdb files with BCC volumes and Cartesian grids: round trips, pairing of grids
// written by other programs (OpenVDB's io::File, pyopenvdb), vdb_print, and every refusal.
#include <bccvdb/io/VdbIO.h>

#include <openvdb/io/File.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace bccvdb;
using openvdb::Coord;
using openvdb::Vec3d;
namespace fs = std::filesystem;

namespace {

using namespace bccvdb::testutil;

/// A sparse BCC volume spread over several leaves, with distinct values.
BccFloatGrid makeVolume(const std::string& name, double T, const Vec3d& origin, float offset)
{
    BccFloatGrid g(T, origin, 0.5f);
    for (int i = -3; i < 12; i += 2) {
        for (int j = 0; j < 9; j += 3) {
            for (int k = -8; k < 20; k += 5) {
                g.setValue(
                    Lattice::Primary, Coord(i, j, k), offset + float(i + 100 * j + 10000 * k));
                g.setValue(
                    Lattice::Secondary, Coord(j, k, i), offset - float(i + 100 * j + 10000 * k));
            }
        }
    }
    g.setName(name);
    return g;
}

/// A grid as another program would write it: a transform, optional BCC metadata.
template <typename GridT = openvdb::FloatGrid>
typename GridT::Ptr makeGrid(const std::string& name, double T, const Vec3d& origin,
    const char* lattice = nullptr, const char* volume = nullptr)
{
    auto g = GridT::create();
    g->setName(name);
    auto xf = openvdb::math::Transform::createLinearTransform(T);
    xf->postTranslate(origin);
    g->setTransform(xf);
    g->tree().setValue(Coord(1, 2, 3), typename GridT::ValueType(4));
    if (lattice) g->insertMeta(kBccLatticeMeta, openvdb::StringMetadata(lattice));
    if (volume) g->insertMeta(kBccVolumeMeta, openvdb::StringMetadata(volume));
    return g;
}

void writeWithOpenVdb(const std::string& path, const openvdb::GridPtrVec& grids)
{
    openvdb::io::File(path).write(grids);
}

void expectSameVolume(const BccFloatGrid& a, const BccFloatGrid& b)
{
    EXPECT_EQ(a.name(), b.name());
    EXPECT_EQ(a.background(), b.background());
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        EXPECT_TRUE(a.grid(l).tree().hasSameTopology(b.grid(l).tree())) << latticeName(l);
        EXPECT_EQ(a.activeSampleCount(l), b.activeSampleCount(l));
        EXPECT_EQ(a.grid(l).transform(), b.grid(l).transform()) << latticeName(l);
    }
    a.foreachActiveSample([&](const Sample& s, float v) {
        ASSERT_TRUE(b.isActive(s));
        ASSERT_EQ(b.getValue(s), v);
    });
}

} // namespace

TEST(VdbIO, RoundTripKeepsValuesTopologyMetadataAndTransforms)
{
    TempDir dir("vdb");
    BccFloatGrid g = makeVolume("ml", 0.3, Vec3d(1, 2, 3), 0.25f);
    g.primary().insertMeta("units", openvdb::StringMetadata("mm"));
    g.secondary().insertMeta("count", openvdb::Int32Metadata(7));

    auto ls = openvdb::FloatGrid::create(0.9f);
    ls->setName("sphere");
    ls->setGridClass(openvdb::GRID_LEVEL_SET);
    ls->tree().setValue(Coord(0, 0, 0), -0.3f);
    auto fog = openvdb::FloatGrid::create(0.0f);
    fog->setName("density");
    fog->setGridClass(openvdb::GRID_FOG_VOLUME);
    fog->tree().setValue(Coord(5, 5, 5), 0.75f);
    auto vel = openvdb::Vec3SGrid::create();
    vel->setName("vel");
    vel->tree().setValue(Coord(1, 1, 1), openvdb::Vec3s(1, 2, 3));
    auto dbl = openvdb::DoubleGrid::create(1.0);
    dbl->setName("d");
    dbl->tree().setValue(Coord(2, 2, 2), 0.125);
    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata("TestVdbIO"));

    const std::string p = dir.file("rt.vdb");
    writeVdb(p, {g}, {ls, fog, vel, dbl}, meta);

    const VdbContents c = readVdb(p);
    EXPECT_EQ(c.path, p);
    ASSERT_EQ(c.bcc.size(), 1u);
    expectSameVolume(g, c.bcc[0]);
    EXPECT_DOUBLE_EQ(c.bcc[0].spacing(), 0.3);
    EXPECT_TRUE(c.bcc[0].origin().eq(Vec3d(1, 2, 3), 1e-12));
    EXPECT_EQ(c.bcc[0].primary().metaValue<std::string>("units"), "mm");
    EXPECT_EQ(c.bcc[0].secondary().metaValue<openvdb::Int32>("count"), 7);
    EXPECT_EQ(c.bcc[0].primary().metaValue<std::string>(kBccLatticeMeta), "primary");
    EXPECT_EQ(c.bcc[0].secondary().metaValue<std::string>(kBccVolumeMeta), "ml");
    EXPECT_EQ(c.bcc[0].secondary().getName(), "ml.secondary");

    ASSERT_EQ(c.cartesian.size(), 4u);
    EXPECT_EQ(c.cartesian[0]->getName(), "sphere");
    EXPECT_EQ(c.cartesian[0]->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(c.cartesian[1]->getGridClass(), openvdb::GRID_FOG_VOLUME);
    auto rls = openvdb::gridPtrCast<openvdb::FloatGrid>(c.findCartesian("sphere"));
    ASSERT_TRUE(rls);
    EXPECT_EQ(rls->tree().getValue(Coord(0, 0, 0)), -0.3f);
    EXPECT_EQ(rls->background(), 0.9f);
    EXPECT_TRUE(openvdb::gridPtrCast<openvdb::Vec3SGrid>(c.findCartesian("vel")));
    EXPECT_EQ(c.metadata.metaValue<std::string>("creator"), "TestVdbIO");

    // The scalar Cartesian grids convert to float; the vector grid does not.
    auto fd = toFloatGrid(c.findCartesian("d"));
    EXPECT_EQ(fd->tree().getValue(Coord(2, 2, 2)), 0.125f);
    EXPECT_EQ(fd->background(), 1.0f);
    EXPECT_EQ(fd->getName(), "d");
    const std::string m =
        messageOf<openvdb::ValueError>([&] { toFloatGrid(c.findCartesian("vel")); });
    EXPECT_CONTAINS(m, "vec3s");
}

TEST(VdbIO, WritingLeavesTheCallersGridsAlone)
{
    TempDir dir("vdb");
    BccFloatGrid g = makeVolume("v", 1.0, Vec3d(0.0), 0.0f);
    g.primary().setName("renamed by the caller");
    g.secondary().removeMeta(kBccLatticeMeta);
    writeVdb(dir.file("a.vdb"), {g});
    EXPECT_EQ(g.primary().getName(), "renamed by the caller");
    EXPECT_FALSE(g.secondary()[kBccLatticeMeta]);
    const BccFloatGrid r = readBccVolume(dir.file("a.vdb"));
    EXPECT_EQ(r.name(), "v");
    EXPECT_EQ(r.secondary().metaValue<std::string>(kBccLatticeMeta), "secondary");
}

TEST(VdbIO, SeveralVolumesAreListedAndPickedByName)
{
    TempDir dir("vdb");
    const BccFloatGrid a = makeVolume("a", 0.5, Vec3d(0.0), 1.0f);
    const BccFloatGrid b = makeVolume("b", 0.25, Vec3d(-1.0), 2.0f);
    auto cart = openvdb::FloatGrid::create();
    cart->setName("cart");
    const std::string p = dir.file("two.vdb");
    writeVdb(p, {a, b}, {cart});

    const VdbContents c = readVdb(p);
    EXPECT_EQ(c.bccNames(), (std::vector<std::string>{"a", "b"}));
    ASSERT_EQ(c.cartesian.size(), 1u);
    expectSameVolume(b, c.bccVolume("b"));
    expectSameVolume(a, readBccVolume(p, "a"));
    EXPECT_EQ(c.findBcc("zzz"), nullptr);
    std::string m = messageOf<openvdb::ValueError>([&] { c.bccVolume(); });
    EXPECT_CONTAINS(m, p);
    EXPECT_CONTAINS(m, "2 BCC volumes");
    EXPECT_CONTAINS(m, "'a', 'b'");
    m = messageOf<openvdb::ValueError>([&] { c.bccVolume("zzz"); });
    EXPECT_CONTAINS(m, "no BCC volume 'zzz'");

    const std::string q = dir.file("cart.vdb");
    writeVdb(q, {}, {cart});
    m = messageOf<openvdb::ValueError>([&] { readBccVolume(q); });
    EXPECT_CONTAINS(m, "holds no BCC volume");
}

TEST(VdbIO, PairsGridsByMetadataFirstAndNamesSecond)
{
    TempDir dir("vdb");
    const double T = 0.5;
    const Vec3d o(1, 2, 3), half(0.25);
    const std::string p = dir.file("foreign.vdb");
    writeWithOpenVdb(
        p, {
               // Metadata only: names that say nothing, written in the "wrong" order.
               makeGrid("grid_b", T, o + half, "secondary", "vol"),
               makeGrid("grid_a", T, o, "primary", "vol"),
               // Names only, as a program that knows nothing of the metadata might write them.
               makeGrid("x.primary", T, o),
               makeGrid("x.secondary", T, o + half),
               // Metadata without bcc_volume: the name's stem names the volume.
               makeGrid("y.primary", 2 * T, o, "primary"),
               makeGrid("y.secondary", 2 * T, o + 2.0 * half, "secondary"),
               makeGrid("plain", T, o),
           });
    const VdbContents c = readVdb(p);
    EXPECT_EQ(c.bccNames(), (std::vector<std::string>{"vol", "x", "y"}));
    ASSERT_EQ(c.cartesian.size(), 1u);
    EXPECT_EQ(c.cartesian[0]->getName(), "plain");
    const BccFloatGrid& vol = c.bccVolume("vol");
    EXPECT_EQ(vol.getValue(Lattice::Primary, Coord(1, 2, 3)), 4.0f);
    EXPECT_EQ(vol.getValue(Lattice::Secondary, Coord(1, 2, 3)), 4.0f);
    EXPECT_EQ(vol.primary().getName(), "vol.primary");
    EXPECT_DOUBLE_EQ(c.bccVolume("y").spacing(), 1.0);
}

TEST(VdbIO, RefusesAPairNotHalfAVoxelApart)
{
    TempDir dir("vdb");
    const std::string p = dir.file("off.vdb");
    writeWithOpenVdb(p, {makeGrid("v.primary", 1.0, Vec3d(0.0), "primary", "v"),
                            makeGrid("v.secondary", 1.0, Vec3d(0.25), "secondary", "v")});
    const std::string m = messageOf<openvdb::ValueError>([&] { readVdb(p); });
    EXPECT_CONTAINS(m, p);
    EXPECT_CONTAINS(m, "'v'");
    EXPECT_CONTAINS(m, "not half a voxel apart");
    EXPECT_CONTAINS(m, "0.25");

    // Different voxel sizes are refused too.
    const std::string q = dir.file("size.vdb");
    writeWithOpenVdb(
        q, {makeGrid("v.primary", 1.0, Vec3d(0.0)), makeGrid("v.secondary", 2.0, Vec3d(0.5))});
    EXPECT_CONTAINS(messageOf<openvdb::ValueError>([&] { readVdb(q); }), "not half a voxel apart");
}

TEST(VdbIO, RefusesAPairWithOneGridMissingOrTwice)
{
    TempDir dir("vdb");
    const std::string p = dir.file("one.vdb");
    writeWithOpenVdb(p, {makeGrid("lonely.primary", 1.0, Vec3d(0.0))});
    std::string m = messageOf<openvdb::ValueError>([&] { readVdb(p); });
    EXPECT_CONTAINS(m, p);
    EXPECT_CONTAINS(m, "'lonely'");
    EXPECT_CONTAINS(m, "no secondary grid");

    const std::string q = dir.file("sec.vdb");
    writeWithOpenVdb(q, {makeGrid("s", 1.0, Vec3d(0.5), "secondary", "w")});
    m = messageOf<openvdb::ValueError>([&] { readVdb(q); });
    EXPECT_CONTAINS(m, "no primary grid");

    const std::string r = dir.file("two.vdb");
    writeWithOpenVdb(r, {makeGrid("a", 1.0, Vec3d(0.0), "primary", "w"),
                            makeGrid("b", 1.0, Vec3d(0.0), "primary", "w"),
                            makeGrid("c", 1.0, Vec3d(0.5), "secondary", "w")});
    m = messageOf<openvdb::ValueError>([&] { readVdb(r); });
    EXPECT_CONTAINS(m, "two primary grids ('a' and 'b')");
}

TEST(VdbIO, RefusesPairsOfDifferentOrNonFloatValueTypes)
{
    TempDir dir("vdb");
    const std::string p = dir.file("mixed.vdb");
    writeWithOpenVdb(p, {makeGrid("m.primary", 1.0, Vec3d(0.0)),
                            makeGrid<openvdb::DoubleGrid>("m.secondary", 1.0, Vec3d(0.5))});
    std::string m = messageOf<openvdb::ValueError>([&] { readVdb(p); });
    EXPECT_CONTAINS(m, "'m'");
    EXPECT_CONTAINS(m, "Tree_float_5_4_3");
    EXPECT_CONTAINS(m, "Tree_double_5_4_3");

    const std::string q = dir.file("int.vdb");
    writeWithOpenVdb(q, {makeGrid<openvdb::Int32Grid>("i.primary", 1.0, Vec3d(0.0)),
                            makeGrid<openvdb::Int32Grid>("i.secondary", 1.0, Vec3d(0.5))});
    m = messageOf<openvdb::ValueError>([&] { readVdb(q); });
    EXPECT_CONTAINS(m, "Tree_int32_5_4_3");
    EXPECT_CONTAINS(m, "float (or double)");

    const std::string r = dir.file("lattice.vdb");
    writeWithOpenVdb(r, {makeGrid("g", 1.0, Vec3d(0.0), "tertiary", "t")});
    m = messageOf<openvdb::ValueError>([&] { readVdb(r); });
    EXPECT_CONTAINS(m, "'tertiary'");
}

TEST(VdbIO, DoublePrecisionPairsAreConvertedToFloat)
{
    TempDir dir("vdb");
    const std::string p = dir.file("double.vdb");
    auto a = makeGrid<openvdb::DoubleGrid>("d.primary", 0.5, Vec3d(1.0), "primary", "d");
    auto b = makeGrid<openvdb::DoubleGrid>("d.secondary", 0.5, Vec3d(1.25), "secondary", "d");
    a->tree().setValue(Coord(-4, 0, 9), 0.1);
    writeWithOpenVdb(p, {a, b});
    const BccFloatGrid g = readBccVolume(p, "d");
    EXPECT_EQ(g.getValue(Lattice::Primary, Coord(-4, 0, 9)), 0.1f);
    EXPECT_EQ(g.getValue(Lattice::Secondary, Coord(1, 2, 3)), 4.0f);
    EXPECT_EQ(g.activeSampleCount(Lattice::Primary), 2u);
    EXPECT_DOUBLE_EQ(g.spacing(), 0.5);
}

TEST(VdbIO, DamagedOrForeignFilesGiveOneLineIoErrorsNamingTheFile)
{
    TempDir dir("vdb");
    auto check = [&](const std::string& path, const char* part) {
        const std::string m = messageOf<openvdb::IoError>([&] { readVdb(path); });
        EXPECT_CONTAINS(m, path);
        if (part) {
            EXPECT_CONTAINS(m, part);
        }
        EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    };
    check(dir.file("missing.vdb"), "No such file");
    writeText(dir.file("empty.vdb"), "");
    check(dir.file("empty.vdb"), "empty");
    writeText(dir.file("text.vdb"), "this is not a VDB file at all, just some words\nand lines\n");
    check(dir.file("text.vdb"), nullptr);
    check(dir.path.string(), "folder");

    // Truncated copies of a good file, cut at many places.
    const std::string good = dir.file("good.vdb");
    writeVdb(good, {makeVolume("t", 1.0, Vec3d(0.0), 0.0f)});
    const std::string bytes = readText(good);
    ASSERT_GT(bytes.size(), 200u);
    for (size_t cut : {size_t(4), size_t(8), size_t(40), size_t(100), bytes.size() / 3,
             bytes.size() / 2, bytes.size() - 100, bytes.size() - 10, bytes.size() - 1}) {
        const std::string p = dir.file("cut" + std::to_string(cut) + ".vdb");
        writeText(p, bytes.substr(0, cut));
        check(p, nullptr);
    }

    // A grid of a type no one registered.
    std::string corrupt = bytes;
    const size_t at = corrupt.find("Tree_float_5_4_3");
    ASSERT_NE(at, std::string::npos);
    corrupt.replace(at, 16, "Tree_flaot_5_4_3");
    writeText(dir.file("corrupt.vdb"), corrupt);
    check(dir.file("corrupt.vdb"), nullptr);
}

TEST(VdbIO, WriteRefusesDuplicateVolumesAndLookalikeCartesianGrids)
{
    TempDir dir("vdb");
    const BccFloatGrid a = makeVolume("same", 1.0, Vec3d(0.0), 0.0f);
    const BccFloatGrid b = makeVolume("same", 2.0, Vec3d(0.0), 0.0f);
    const std::string p = dir.file("dup.vdb");
    std::string m = messageOf<openvdb::ValueError>([&] { writeVdb(p, {a, b}); });
    EXPECT_CONTAINS(m, "'same'");
    auto look = openvdb::FloatGrid::create();
    look->setName("fake.primary");
    m = messageOf<openvdb::ValueError>([&] { writeVdb(p, {a}, {look}); });
    EXPECT_CONTAINS(m, "'fake.primary'");
    auto tagged = openvdb::FloatGrid::create();
    tagged->setName("t");
    tagged->insertMeta(kBccLatticeMeta, openvdb::StringMetadata("primary"));
    m = messageOf<openvdb::ValueError>([&] { writeVdb(p, {a}, {tagged}); });
    EXPECT_CONTAINS(m, "'t'");
    EXPECT_FALSE(fs::exists(p));
}

TEST(VdbIO, VdbPrintListsEveryGrid)
{
    const char* tool = "/usr/bin/vdb_print";
    if (!fs::exists(tool)) GTEST_SKIP() << tool << " is not installed (Debian: libopenvdb-tools)";
    TempDir dir("vdb");
    const std::string p = dir.file("print.vdb");
    auto cart = openvdb::FloatGrid::create();
    cart->setName("cartesian_density");
    cart->tree().setValue(Coord(3, 3, 3), 1.0f);
    writeVdb(p,
        {makeVolume("alpha", 1.0, Vec3d(0.0), 0.0f), makeVolume("beta", 0.5, Vec3d(1.0), 1.0f)},
        {cart});
    const std::string out = dir.file("print.txt");
    const std::string cmd = std::string(tool) + " -l '" + p + "' > '" + out + "' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << readText(out);
    const std::string text = readText(out);
    for (const char* name : {"alpha.primary", "alpha.secondary", "beta.primary", "beta.secondary",
             "cartesian_density"}) {
        EXPECT_CONTAINS(text, name);
    }
}

TEST(VdbIO, ReadsABccPairWrittenByPyopenvdb)
{
    if (std::system("/usr/bin/python3 -c 'import pyopenvdb' > /dev/null 2>&1") != 0) {
        GTEST_SKIP() << "python3 module pyopenvdb is not installed (Debian: python3-openvdb)";
    }
    TempDir dir("vdb");
    const std::string script = dir.file("make.py");
    const std::string p = dir.file("py.vdb");
    writeText(script, R"(import sys
import pyopenvdb as vdb
T = 0.5
def xf(shift):
    o = [1.0 + shift, 2.0 + shift, 3.0 + shift]
    return vdb.createLinearTransform([[T, 0, 0, 0], [0, T, 0, 0], [0, 0, T, 0], o + [1]])
def grid(name, lattice, volume, shift, sign):
    g = vdb.FloatGrid(0.0)
    g.name = name
    if lattice:
        g['bcc_lattice'] = lattice
    if volume:
        g['bcc_volume'] = volume
    g.transform = xf(shift)
    acc = g.getAccessor()
    for i in range(4):
        for j in range(3):
            for k in range(2):
                acc.setValueOn((i, j, k), sign * float(i + 10 * j + 100 * k))
    return g
grids = [grid('p', 'primary', 'ml', 0.0, 1.0), grid('s', 'secondary', 'ml', T / 2, -1.0),
         grid('n.primary', None, None, 0.0, 2.0), grid('n.secondary', None, None, T / 2, 3.0),
         vdb.createLevelSetSphere(radius=1.0, voxelSize=0.25)]
vdb.write(sys.argv[1], grids=grids)
)");
    const std::string cmd = "/usr/bin/python3 '" + script + "' '" + p + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);

    const VdbContents c = readVdb(p);
    EXPECT_EQ(c.bccNames(), (std::vector<std::string>{"ml", "n"}));
    ASSERT_EQ(c.cartesian.size(), 1u);
    EXPECT_EQ(c.cartesian[0]->getGridClass(), openvdb::GRID_LEVEL_SET);
    const BccFloatGrid& ml = c.bccVolume("ml");
    EXPECT_DOUBLE_EQ(ml.spacing(), 0.5);
    EXPECT_TRUE(ml.origin().eq(Vec3d(1, 2, 3), 1e-12));
    EXPECT_EQ(ml.activeSampleCount(Lattice::Primary), 24u);
    EXPECT_EQ(ml.activeSampleCount(Lattice::Secondary), 24u);
    EXPECT_EQ(ml.getValue(Lattice::Primary, Coord(3, 2, 1)), 123.0f);
    EXPECT_EQ(ml.getValue(Lattice::Secondary, Coord(3, 2, 1)), -123.0f);
    EXPECT_TRUE(ml.worldPosition(Lattice::Secondary, Coord(0)).eq(Vec3d(1.25, 2.25, 3.25), 1e-12));
    EXPECT_EQ(c.bccVolume("n").getValue(Lattice::Secondary, Coord(1, 1, 1)), 3.0f * 111.0f);
}

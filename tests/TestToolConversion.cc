// TestToolConversion.cc: what vdb_bcc's conversions promise a user: a file that -tobcc wrote
// reads back as the one volume with both lattices it was, grid by grid as written; -write
// lattice= chooses what is written; level sets and fog volumes need no isovalue.
#include <bccvdb/io/VdbIO.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <openvdb/io/File.h>

#include <cstring>
#include <map>
#include <string>

using namespace bccvdb;
using namespace bccvdb::testutil;

namespace {

/// Every grid of a .vdb file of value type GridT, by name.
template <typename GridT = openvdb::FloatGrid>
std::map<std::string, typename GridT::Ptr> gridsOf(const std::string& path)
{
    openvdb::io::File f(path);
    f.open();
    std::map<std::string, typename GridT::Ptr> out;
    const openvdb::GridPtrVecPtr grids = f.getGrids();
    for (const auto& base : *grids) {
        auto g = openvdb::gridPtrCast<GridT>(base);
        EXPECT_TRUE(g) << base->getName() << " is a " << base->valueType() << " grid";
        if (g) out[g->getName()] = g;
    }
    return out;
}

/// A grid's metadata @a key as text, or "" when it has none.
std::string metaText(const openvdb::GridBase& g, const std::string& key)
{
    const openvdb::Metadata::ConstPtr m = g[key];
    return m ? m->str() : std::string();
}

/// Same values and active states everywhere either grid stores something, bit for bit.
template <typename GridT> bool sameVoxels(const GridT& a, const GridT& b)
{
    using ValueT = typename GridT::ValueType;
    if (a.activeVoxelCount() != b.activeVoxelCount() || a.tree().leafCount() != b.tree().leafCount()) return false;
    auto acc = b.getConstAccessor();
    for (auto it = a.cbeginValueAll(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        const ValueT va = *it, vb = acc.getValue(c);
        if (std::memcmp(&va, &vb, sizeof va) != 0 || it.isValueOn() != acc.isValueOn(c)) return false;
    }
    return true;
}

} // namespace

TEST(ToolConversion, AFileThatToBccWroteReadsBackAsOneVolumeWithBothLatticesAsWritten)
{
    TempDir dir("roundtrip");
    ToolRun r = runToolWords(dir, "-ml dim=24 lattice=cartesian bits=8 -tobcc -write a.vdb");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    // Read back: BCC methods take its BCC lattice, mc its Cartesian grid.
    for (const char* m : {"mt", "mmo", "mmh", "mc"}) {
        r = runToolWords(dir, std::string("-read a.vdb -mesh method=") + m + " iso=100.5");
        EXPECT_EQ(r.exitCode, 0) << m << ": " << r.err;
        EXPECT_CONTAINS(r.out, "triangles");
    }
    r = runToolWords(dir, "-read a.vdb -info");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    // Written again, grid by grid the same: names, classes, backgrounds, transforms, metadata,
    // values.
    r = runToolWords(dir, "-read a.vdb -write b.vdb");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto a = gridsOf(dir.file("a.vdb")), b = gridsOf(dir.file("b.vdb"));
    ASSERT_EQ(a.size(), 3u); // mlobb, mlobb.primary, mlobb.secondary
    ASSERT_EQ(b.size(), a.size());
    for (const auto& [name, ga] : a) {
        ASSERT_TRUE(b.count(name)) << name;
        const auto& gb = b.at(name);
        EXPECT_EQ(ga->getGridClass(), gb->getGridClass()) << name;
        EXPECT_EQ(ga->background(), gb->background()) << name;
        EXPECT_EQ(ga->transform(), gb->transform()) << name;
        for (const char* key : {"bcc_lattice", "bcc_volume", "class", "name"}) {
            EXPECT_EQ(metaText(*ga, key), metaText(*gb, key)) << name << " " << key;
        }
        EXPECT_TRUE(sameVoxels(*ga, *gb)) << name;
    }
    // lattice= chooses what is written.
    r = runToolWords(dir, "-read a.vdb -write lattice=bcc c.vdb");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(gridsOf(dir.file("c.vdb")).size(), 2u);
    r = runToolWords(dir, "-read a.vdb -write lattice=cartesian d.vdb");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(gridsOf(dir.file("d.vdb")).size(), 1u);
    r = runToolWords(dir, "-read a.vdb -write lattice=cubic e.vdb");
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_CONTAINS(r.err, "lattice=cubic");
}

TEST(ToolConversion, LevelSetsAndFogVolumesNeedNoIsovalue)
{
    TempDir dir("iso");
    ToolRun r = runToolWords(dir, "-sphere radius=12 -mesh");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_CONTAINS(r.out, "iso=0:");
    r = runToolWords(dir, "-sphere radius=12 lattice=bcc -mesh method=mt");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_CONTAINS(r.out, "iso=0:");
    // A fog volume written by plain OpenVDB: 1 inside a ball, 0 outside.
    auto fog = openvdb::FloatGrid::create(0.0f);
    fog->setName("fog");
    fog->setGridClass(openvdb::GRID_FOG_VOLUME);
    for (auto c = openvdb::CoordBBox(openvdb::Coord(-8), openvdb::Coord(8)).begin(); c; ++c) {
        fog->tree().setValue(*c, (*c).asVec3d().length() < 6.0 ? 1.0f : 0.0f);
    }
    openvdb::io::File(dir.file("fog.vdb")).write({fog});
    r = runToolWords(dir, "-read fog.vdb -mesh method=mc");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_CONTAINS(r.out, "iso=0.5:");
    // Other grids still need it, and the message says when it is not needed.
    r = runToolWords(dir, "-ml -mesh");
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_CONTAINS(r.err, "iso=VALUE");
    EXPECT_CONTAINS(r.err, "level set");
}

TEST(ToolConversion, DoubleGridsStayDoubleThroughReadResampleAndWrite)
{
    TempDir dir("double");
    // A double fog volume with user metadata, written by plain OpenVDB; values 1/3 apart that a
    // float cannot hold exactly.
    auto fog = openvdb::DoubleGrid::create(0.0);
    fog->setName("density");
    fog->setGridClass(openvdb::GRID_FOG_VOLUME);
    fog->insertMeta("units", openvdb::StringMetadata("g/cm3"));
    fog->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
    for (auto c = openvdb::CoordBBox(openvdb::Coord(-6), openvdb::Coord(6)).begin(); c; ++c) {
        fog->tree().setValue(*c, std::max(0.0, 1.0 - (*c).asVec3d().length() / 5.0) / 3.0 * 2.0);
    }
    openvdb::io::File(dir.file("in.vdb")).write({fog});

    // Read and written back: still double, bit for bit.
    ToolRun r = runToolWords(dir, "-read in.vdb -write same.vdb");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    {
        const auto a = gridsOf<openvdb::DoubleGrid>(dir.file("in.vdb"));
        const auto b = gridsOf<openvdb::DoubleGrid>(dir.file("same.vdb"));
        ASSERT_EQ(b.size(), 1u);
        EXPECT_TRUE(sameVoxels(*a.at("density"), *b.at("density")));
        EXPECT_EQ(metaText(*b.at("density"), "units"), "g/cm3");
        EXPECT_EQ(b.at("density")->getGridClass(), openvdb::GRID_FOG_VOLUME);
    }
    // Resampled: the BCC pair is double too, with the class and metadata; meshes with no iso=.
    r = runToolWords(dir, "-read in.vdb -tobcc -write bcc.vdb");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto bcc = gridsOf<openvdb::DoubleGrid>(dir.file("bcc.vdb"));
    ASSERT_EQ(bcc.size(), 3u);
    for (const char* name : {"density", "density.primary", "density.secondary"}) {
        ASSERT_TRUE(bcc.count(name)) << name;
        EXPECT_EQ(bcc.at(name)->getGridClass(), openvdb::GRID_FOG_VOLUME) << name;
        EXPECT_EQ(metaText(*bcc.at(name), "units"), "g/cm3") << name;
    }
    for (const char* m : {"mt", "mmh", "mc"}) {
        r = runToolWords(dir, std::string("-read bcc.vdb -mesh method=") + m);
        EXPECT_EQ(r.exitCode, 0) << m << ": " << r.err;
        EXPECT_CONTAINS(r.out, "iso=0.5:");
    }
    // -sweep resamples the missing lattice in the volume's precision too.
    r = runToolWords(dir, "-read in.vdb -sweep out=sweep boundary=open -write swept.vdb");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(gridsOf<openvdb::DoubleGrid>(dir.file("swept.vdb")).size(), 3u);
    // And back again, bit for bit, grid by grid.
    r = runToolWords(dir, "-read bcc.vdb -write again.vdb");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto again = gridsOf<openvdb::DoubleGrid>(dir.file("again.vdb"));
    ASSERT_EQ(again.size(), bcc.size());
    for (const auto& [name, g] : bcc) {
        ASSERT_TRUE(again.count(name)) << name;
        EXPECT_TRUE(sameVoxels(*g, *again.at(name))) << name;
        EXPECT_EQ(g->transform(), again.at(name)->transform()) << name;
    }
}

TEST(ToolConversion, FloatGridsSavedAsHalfAreWrittenBackAsHalf)
{
    TempDir dir("half");
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName("half");
    g->setSaveFloatAsHalf(true);
    for (auto c = openvdb::CoordBBox(openvdb::Coord(-5), openvdb::Coord(5)).begin(); c; ++c) {
        g->tree().setValue(*c, float((*c).asVec3d().length()) / 3.0f);
    }
    openvdb::io::File(dir.file("in.vdb")).write({g});
    const ToolRun r = runToolWords(dir, "-read in.vdb -write out.vdb");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto a = gridsOf(dir.file("in.vdb")), b = gridsOf(dir.file("out.vdb"));
    ASSERT_TRUE(b.count("half"));
    EXPECT_TRUE(a.at("half")->saveFloatAsHalf());
    EXPECT_TRUE(b.at("half")->saveFloatAsHalf());
    // The values as read: the half-precision ones, the same from both files.
    EXPECT_TRUE(sameVoxels(*a.at("half"), *b.at("half")));
}

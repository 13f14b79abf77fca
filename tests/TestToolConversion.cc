// TestToolConversion.cc: what vdb_bcc's conversions promise a user: a file that -tobcc wrote
// reads back as the one volume with both lattices it was, grid by grid as written; -write
// lattice= chooses what is written; level sets and fog volumes need no isovalue.
#include <bccvdb/VdbIO.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <openvdb/io/File.h>

#include <cstring>
#include <map>
#include <string>

using namespace bccvdb;
using namespace bccvdb::testutil;

namespace {

struct VdbInit {
    VdbInit() { openvdb::initialize(); }
} sInit;

/// Every grid of a .vdb file by name.
std::map<std::string, openvdb::FloatGrid::Ptr> gridsOf(const std::string& path)
{
    openvdb::io::File f(path);
    f.open();
    std::map<std::string, openvdb::FloatGrid::Ptr> out;
    const openvdb::GridPtrVecPtr grids = f.getGrids();
    for (const auto& base : *grids) {
        auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
        EXPECT_TRUE(g) << base->getName() << " is not a float grid";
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
bool sameVoxels(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b)
{
    if (a.activeVoxelCount() != b.activeVoxelCount() || a.tree().leafCount() != b.tree().leafCount()) return false;
    auto acc = b.getConstAccessor();
    for (auto it = a.cbeginValueAll(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        const float va = *it, vb = acc.getValue(c);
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

// TestResampleVdbFile.cc: a Cartesian .vdb file resampled to BCC slab by slab
// (ResampleVdbFile.h) gives the file writeVdb() writes for resampleToBcc() of the whole grid,
// for slabs that cut through leaves, lower nodes and the surface; level sets (tiles filled),
// integer data (rounded and clamped to the whole grid's range), double grids, other filters and
// spacings; and what it cannot do is refused in one line.
#include <bccvdb/io/VdbIO.h>
#include <bccvdb/io/VdbSlabReader.h>
#include <bccvdb/outofcore/ResampleVdbFile.h>
#include <bccvdb/resample/Resample.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>

using namespace bccvdb;
using namespace bccvdb::testutil;

namespace {

/// Resample @a grid (written to DIR/in.vdb) in memory and out of core with @a width, and compare
/// the two files.
template <typename GridT>
OutOfCoreResampleResult expectSameAsInMemory(
    const TempDir& dir, const typename GridT::Ptr& grid, const ResampleOptions& options, int width)
{
    const std::string in = dir.file("in.vdb");
    writeVdb(in, {}, openvdb::GridCPtrVec{grid});
    const auto whole = resampleToBcc(*grid, options);
    VdbOutput out;
    if constexpr (std::is_same_v<GridT, openvdb::DoubleGrid>) {
        out.bccDouble.push_back(&whole);
    } else {
        out.bcc.push_back(&whole);
    }
    writeVdb(dir.file("whole.vdb"), out);
    const VdbSlabReader file(in);
    OutOfCoreResampleOptions opt;
    opt.resample = options;
    opt.slabWidth = width;
    const OutOfCoreResampleResult r = resampleVdbFileToBcc(file, file.cartesian(grid->getName()), dir.file("slabs.vdb"), opt);
    expectSameVdbFiles<GridT>(dir.file("whole.vdb"), dir.file("slabs.vdb"));
    EXPECT_EQ(r.leaves[0], whole.primary().tree().leafCount());
    EXPECT_EQ(r.leaves[1], whole.secondary().tree().leafCount());
    EXPECT_EQ(r.samples[0], whole.primary().activeVoxelCount());
    EXPECT_DOUBLE_EQ(r.spacing, whole.spacing());
    return r;
}

/// A dense block of 8-bit-like integer values (0…255) whose surface meets every face of the box.
openvdb::FloatGrid::Ptr integerBlock(const openvdb::Coord& dim)
{
    auto g = openvdb::FloatGrid::create(0.f);
    g->setName("block");
    auto acc = g->getAccessor();
    for (int x = 0; x < dim.x(); ++x) {
        for (int y = 0; y < dim.y(); ++y) {
            for (int z = 0; z < dim.z(); ++z) {
                const double v = 127.5 + 127.5 * std::sin(0.21 * x) * std::cos(0.17 * y + 0.3) * std::sin(0.13 * z + 1.0);
                acc.setValue(openvdb::Coord(x, y, z), float(std::floor(v)));
            }
        }
    }
    return g;
}

} // namespace

TEST(ResampleVdbFile, LevelSetSlabBySlabIsTheWholeResampling)
{
    // A sphere about the origin: eight upper nodes, tiles inside, leaves cut by every slab.
    const TempDir dir("oocresample");
    auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(45.f, openvdb::Vec3f(0.5f, -3.f, 2.f), 1.f);
    sphere->setName("ball");
    const OutOfCoreResampleResult r = expectSameAsInMemory<openvdb::FloatGrid>(dir, sphere, {}, 16);
    EXPECT_GE(r.slabs, 5u);
    EXPECT_GT(r.spoolBytes, 0u);
    // The inside of the BCC sphere reads negative, through the tiles the writer filled.
    const BccFloatGrid back = readBccVolume(dir.file("slabs.vdb"), "ball");
    EXPECT_LT(back.primary().tree().getValue(openvdb::Coord(0)), 0.f);
    EXPECT_GT(back.primary().tree().activeTileCount() + back.primary().tree().leafCount(), 0u);
    // Width 8 and the width picked from memory give it too.
    expectSameAsInMemory<openvdb::FloatGrid>(dir, sphere, {}, 8);
    expectSameAsInMemory<openvdb::FloatGrid>(dir, sphere, {}, 0);
}

TEST(ResampleVdbFile, IntegerDataRoundsAndClampsToTheWholeRange)
{
    // Odd and even sizes; the rounding's range comes from the whole grid, not from a slab.
    const TempDir dir("oocresample");
    expectSameAsInMemory<openvdb::FloatGrid>(dir, integerBlock(openvdb::Coord(37, 20, 24)), {}, 8);
    ResampleOptions unclipped;
    unclipped.clipToBox = false;
    expectSameAsInMemory<openvdb::FloatGrid>(dir, integerBlock(openvdb::Coord(24, 31, 9)), unclipped, 16);
}

TEST(ResampleVdbFile, DoubleGridsFiltersAndSpacings)
{
    const TempDir dir("oocresample");
    auto d = openvdb::tools::createLevelSetSphere<openvdb::DoubleGrid>(20.0, openvdb::Vec3f(1.f, 2.f, -1.f), 0.5f);
    d->setName("dball");
    expectSameAsInMemory<openvdb::DoubleGrid>(dir, d, {}, 8);
    ResampleOptions linear;
    linear.filter = ResampleFilter::Linear;
    linear.scale = 1.0;
    expectSameAsInMemory<openvdb::DoubleGrid>(dir, d, linear, 24);
    ResampleOptions nearest;
    nearest.filter = ResampleFilter::Nearest;
    nearest.scale = 2.0;
    expectSameAsInMemory<openvdb::FloatGrid>(dir, integerBlock(openvdb::Coord(30, 12, 17)), nearest, 8);
}

TEST(ResampleVdbFile, RefusesWhatItCannotResample)
{
    const TempDir dir("oocresample");
    auto empty = openvdb::FloatGrid::create(0.f);
    empty->setName("empty");
    auto vec = openvdb::Vec3SGrid::create();
    vec->setName("wind");
    vec->tree().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(1.f));
    writeVdb(dir.file("in.vdb"), {}, openvdb::GridCPtrVec{empty, vec});
    const VdbSlabReader file(dir.file("in.vdb"));
    OutOfCoreResampleOptions opt;
    EXPECT_CONTAINS(messageOf<openvdb::ValueError>([&] { resampleVdbFileToBcc(file, file.cartesian("empty"), dir.file("o.vdb"), opt); }),
        "has no active voxels");
    EXPECT_CONTAINS(messageOf<openvdb::ValueError>([&] { resampleVdbFileToBcc(file, file.cartesian("wind"), dir.file("o.vdb"), opt); }),
        "holds vec3s values");
    EXPECT_CONTAINS(messageOf<openvdb::ValueError>([&] { file.cartesian("nothing"); }), "holds no Cartesian grid 'nothing'");
    opt.slabWidth = 12;
    auto g = integerBlock(openvdb::Coord(9));
    writeVdb(dir.file("b.vdb"), {}, openvdb::GridCPtrVec{g});
    const VdbSlabReader block(dir.file("b.vdb"));
    EXPECT_CONTAINS(messageOf<openvdb::ValueError>([&] { resampleVdbFileToBcc(block, block.cartesian(""), dir.file("o.vdb"), opt); }),
        "multiple of 8");
    // Writing over the input is refused, and leaves it as it was.
    opt.slabWidth = 0;
    const std::string before = readText(dir.file("b.vdb"));
    EXPECT_THROW(resampleVdbFileToBcc(block, block.cartesian(""), dir.file("b.vdb"), opt), openvdb::IoError);
    EXPECT_TRUE(readText(dir.file("b.vdb")) == before);
    EXPECT_FALSE(std::filesystem::exists(dir.file("o.vdb")));
}

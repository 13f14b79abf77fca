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
#include <openvdb/tools/MeshToVolume.h>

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
    opt.readWidth = width;
    const OutOfCoreResampleResult r = resampleVdbFileToBcc(file, file.cartesian(grid->getName()), dir.file("slabs.vdb"), opt);
    expectSameVdbFiles<GridT>(dir.file("whole.vdb"), dir.file("slabs.vdb"));
    EXPECT_EQ(r.leaves[0], whole.primary().tree().leafCount());
    EXPECT_EQ(r.leaves[1], whole.secondary().tree().leafCount());
    EXPECT_EQ(r.samples[0], whole.primary().activeVoxelCount());
    EXPECT_DOUBLE_EQ(r.spacing, whole.spacing());
    return r;
}

/// A level-set box long along x (about 650 voxels, through several reads), with tiles inside.
template <typename GridT> typename GridT::Ptr longBox(double voxel)
{
    const openvdb::math::BBox<openvdb::Vec3s> box(openvdb::Vec3s(-310.3f, -20.6f, -17.2f), openvdb::Vec3s(340.8f, 19.1f, 25.4f));
    const auto xform = openvdb::math::Transform::createLinearTransform(1.0);
    auto g = openvdb::tools::createLevelSetBox<GridT>(box, *xform);
    g->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
    g->setName("bar");
    return g;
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
    // A bar through eight upper nodes, tiles inside, its leaves and surface cut by the reads.
    const TempDir dir("oocresample");
    const auto bar = longBox<openvdb::FloatGrid>(1.0);
    const OutOfCoreResampleResult r = expectSameAsInMemory<openvdb::FloatGrid>(dir, bar, {}, 256);
    EXPECT_GE(r.slabs, 4u);
    EXPECT_GT(r.spoolBytes, 0u);
    // The inside of the BCC bar reads negative, through the tiles the writer filled.
    const BccFloatGrid back = readBccVolume(dir.file("slabs.vdb"), "bar");
    EXPECT_LT(back.primary().tree().getValue(openvdb::Coord(0)), 0.f);
    EXPECT_LT(back.secondary().tree().getValue(openvdb::Coord(150, 0, 0)), 0.f);
    // Other reads and the width picked from memory give it too; so does a sphere in one read.
    expectSameAsInMemory<openvdb::FloatGrid>(dir, bar, {}, 384);
    expectSameAsInMemory<openvdb::FloatGrid>(dir, bar, {}, 0);
    auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(45.f, openvdb::Vec3f(0.5f, -3.f, 2.f), 1.f);
    sphere->setName("ball");
    expectSameAsInMemory<openvdb::FloatGrid>(dir, sphere, {}, 0);
}

TEST(ResampleVdbFile, IntegerDataRoundsAndClampsToTheWholeRange)
{
    // Odd and even sizes; the rounding's range comes from the whole grid, not from a slab.
    const TempDir dir("oocresample");
    const OutOfCoreResampleResult r =
        expectSameAsInMemory<openvdb::FloatGrid>(dir, integerBlock(openvdb::Coord(601, 20, 13)), {}, 256);
    EXPECT_GE(r.slabs, 4u);
    ResampleOptions unclipped;
    unclipped.clipToBox = false;
    expectSameAsInMemory<openvdb::FloatGrid>(dir, integerBlock(openvdb::Coord(24, 31, 9)), unclipped, 0);
}

TEST(ResampleVdbFile, IntegerGridsResampleAsTheirFloatCopy)
{
    // An int32 grid resamples as float, as the tool converts it (toFloatGrid).
    const TempDir dir("oocresample");
    const auto block = integerBlock(openvdb::Coord(300, 9, 11));
    auto ints = openvdb::Int32Grid::create(0);
    ints->setName("ints");
    for (auto it = block->cbeginValueOn(); it; ++it) ints->tree().setValueOn(it.getCoord(), int(*it));
    writeVdb(dir.file("in.vdb"), {}, openvdb::GridCPtrVec{ints});
    const auto whole = resampleToBcc(*toFloatGrid(ints));
    writeVdb(dir.file("whole.vdb"), std::vector<BccFloatGrid>{whole});
    const VdbSlabReader file(dir.file("in.vdb"));
    OutOfCoreResampleOptions opt;
    opt.readWidth = 256;
    resampleVdbFileToBcc(file, file.cartesian("ints"), dir.file("slabs.vdb"), opt);
    expectSameVdbFiles<openvdb::FloatGrid>(dir.file("whole.vdb"), dir.file("slabs.vdb"));
}

TEST(ResampleVdbFile, DoubleGridsFiltersAndSpacings)
{
    const TempDir dir("oocresample");
    const auto d = longBox<openvdb::DoubleGrid>(0.5);
    expectSameAsInMemory<openvdb::DoubleGrid>(dir, d, {}, 256);
    ResampleOptions linear;
    linear.filter = ResampleFilter::Linear;
    linear.scale = 1.0;
    expectSameAsInMemory<openvdb::DoubleGrid>(dir, d, linear, 512);
    ResampleOptions nearest;
    nearest.filter = ResampleFilter::Nearest;
    nearest.scale = 2.0;
    expectSameAsInMemory<openvdb::FloatGrid>(dir, integerBlock(openvdb::Coord(330, 12, 17)), nearest, 256);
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
    opt.readWidth = 200;
    auto g = integerBlock(openvdb::Coord(9));
    writeVdb(dir.file("b.vdb"), {}, openvdb::GridCPtrVec{g});
    const VdbSlabReader block(dir.file("b.vdb"));
    EXPECT_CONTAINS(messageOf<openvdb::ValueError>([&] { resampleVdbFileToBcc(block, block.cartesian(""), dir.file("o.vdb"), opt); }),
        "multiple of 128");
    // Writing over the input is refused, and leaves it as it was.
    opt.readWidth = 0;
    const std::string before = readText(dir.file("b.vdb"));
    EXPECT_THROW(resampleVdbFileToBcc(block, block.cartesian(""), dir.file("b.vdb"), opt), openvdb::IoError);
    EXPECT_TRUE(readText(dir.file("b.vdb")) == before);
    EXPECT_FALSE(std::filesystem::exists(dir.file("o.vdb")));
}

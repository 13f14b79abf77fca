// BccGrid copies as openvdb::Grid does: a copy is deep, shallowCopy() shares, a const grid hands
// out only const grids.
#include <bccvdb/core/BccGrid.h>

#include <gtest/gtest.h>

#include <type_traits>

using namespace bccvdb;
using openvdb::Coord;

namespace {

BccFloatGrid twoSamples()
{
    BccFloatGrid g(0.5, openvdb::Vec3d(1.0, 2.0, 3.0), -1.0f);
    g.setName("pair");
    g.setValue(Lattice::Primary, Coord(1, 2, 3), 4.0f);
    g.setValue(Lattice::Secondary, Coord(-1, 0, 7), 5.0f);
    return g;
}

} // namespace

TEST(BccGridCopy, ACopyIsDeep)
{
    BccFloatGrid a = twoSamples();
    BccFloatGrid b = a; // copy constructor
    EXPECT_NE(&a.primary().tree(), &b.primary().tree());
    EXPECT_NE(&a.secondary().tree(), &b.secondary().tree());
    EXPECT_EQ(b.name(), "pair");
    EXPECT_DOUBLE_EQ(b.spacing(), 0.5);
    EXPECT_EQ(b.origin(), a.origin());
    EXPECT_EQ(b.background(), -1.0f);
    EXPECT_EQ(b.getValue(Lattice::Primary, Coord(1, 2, 3)), 4.0f);
    b.setValue(Lattice::Primary, Coord(1, 2, 3), 9.0f);
    b.setValue(Lattice::Secondary, Coord(5, 5, 5), 9.0f);
    EXPECT_EQ(a.getValue(Lattice::Primary, Coord(1, 2, 3)), 4.0f) << "the copy changed the original";
    EXPECT_EQ(a.activeSampleCount(), 2u);
    EXPECT_EQ(b.activeSampleCount(), 3u);
    // The secondary grid still sits half a voxel off the primary one.
    EXPECT_TRUE(BccFloatGrid::checkTransforms(b.primary().transform(), b.secondary().transform()).empty());

    BccFloatGrid c;
    c = a; // copy assignment
    c.setValue(Lattice::Secondary, Coord(-1, 0, 7), 0.0f);
    EXPECT_EQ(a.getValue(Lattice::Secondary, Coord(-1, 0, 7)), 5.0f);
    EXPECT_EQ(c.name(), "pair");
}

TEST(BccGridCopy, SelfAssignmentKeepsTheSamples)
{
    BccFloatGrid a = twoSamples();
    BccFloatGrid& same = a;
    a = same;
    EXPECT_EQ(a.activeSampleCount(), 2u);
    EXPECT_EQ(a.getValue(Lattice::Primary, Coord(1, 2, 3)), 4.0f);
}

TEST(BccGridCopy, AShallowCopySharesTheGrids)
{
    BccFloatGrid a = twoSamples();
    BccFloatGrid s = a.shallowCopy();
    EXPECT_EQ(&a.primary().tree(), &s.primary().tree());
    s.setValue(Lattice::Primary, Coord(0, 0, 0), 7.0f);
    EXPECT_EQ(a.getValue(Lattice::Primary, Coord(0, 0, 0)), 7.0f);
}

TEST(BccGridCopy, AMoveTakesTheGridsWithoutCopying)
{
    BccFloatGrid a = twoSamples();
    const openvdb::FloatTree* tree = &a.primary().tree();
    BccFloatGrid b = std::move(a);
    EXPECT_EQ(&b.primary().tree(), tree);
    EXPECT_EQ(b.activeSampleCount(), 2u);
}

TEST(BccGridCopy, ConstMeansConst)
{
    const BccFloatGrid a = twoSamples();
    static_assert(std::is_same<decltype(a.gridPtr(Lattice::Primary)), BccFloatGrid::GridConstPtr>::value,
        "a const volume hands out const grids");
    BccFloatGrid b = twoSamples();
    static_assert(std::is_same<decltype(b.gridPtr(Lattice::Primary)), BccFloatGrid::GridPtr>::value,
        "a mutable volume hands out mutable grids");
    EXPECT_EQ(a.gridPtr(Lattice::Secondary)->activeVoxelCount(), 1u);
}

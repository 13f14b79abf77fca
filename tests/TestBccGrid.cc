// TestBccGrid.cc: lattice geometry of BccGrid: positions, neighbours, distances, transforms.
#include <bccvdb/core/BccGrid.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace bccvdb;
using openvdb::Coord;
using openvdb::Vec3d;

namespace {
} // namespace

TEST(BccGrid, SamplePositionsFollowTheLatticeDefinition)
{
    const double T = 0.25;
    const Vec3d origin(1.0, -2.0, 3.5);
    BccFloatGrid g(T, origin);
    EXPECT_DOUBLE_EQ(g.spacing(), T);
    EXPECT_TRUE(g.origin().eq(origin));
    const Coord ijk(3, -4, 7);
    EXPECT_TRUE(g.worldPosition(Lattice::Primary, ijk).eq(origin + T * Vec3d(3, -4, 7), 1e-12));
    EXPECT_TRUE(
        g.worldPosition(Lattice::Secondary, ijk).eq(origin + T * Vec3d(3.5, -3.5, 7.5), 1e-12));
    // Each grid's own transform places its voxels at the same world positions.
    EXPECT_TRUE(g.secondary().transform().indexToWorld(ijk).eq(
        g.worldPosition(Lattice::Secondary, ijk), 1e-12));
    EXPECT_TRUE(
        g.primary().transform().indexToWorld(ijk).eq(g.worldPosition(Lattice::Primary, ijk), 1e-12));
}

TEST(BccGrid, NeighboursLieAtTheirDelaunayDistances)
{
    const double T = 0.5;
    BccFloatGrid g(T);
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        const Sample s{l, Coord(2, -1, 5)};
        const Vec3d p = g.worldPosition(s);
        int count = 0;
        for (const Sample& n : BccFloatGrid::diagonalNeighbours(s)) {
            EXPECT_NE(n.lattice, l);
            EXPECT_NEAR((g.worldPosition(n) - p).length(), std::sqrt(3.0) / 2.0 * T, 1e-12);
            ++count;
        }
        EXPECT_EQ(count, 8);
        for (const Sample& n : BccFloatGrid::axisNeighbours(s)) {
            EXPECT_EQ(n.lattice, l);
            EXPECT_NEAR((g.worldPosition(n) - p).length(), T, 1e-12);
        }
    }
}

TEST(BccGrid, RefusesGridsNotHalfAVoxelApart)
{
    auto a = openvdb::FloatGrid::create();
    auto b = openvdb::FloatGrid::create();
    a->setTransform(openvdb::math::Transform::createLinearTransform(1.0));
    b->setTransform(openvdb::math::Transform::createLinearTransform(1.0));
    try {
        BccFloatGrid g(a, b);
        FAIL() << "expected a ValueError";
    } catch (const openvdb::ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("half a voxel"), std::string::npos) << e.what();
    }
    b->transform().postTranslate(Vec3d(0.5));
    EXPECT_NO_THROW(BccFloatGrid(a, b));
}

TEST(BccGrid, ValueRangeAndCountsCoverBothLattices)
{
    BccFloatGrid g(1.0);
    g.setValue(Lattice::Primary, Coord(0, 0, 0), 2.0f);
    g.setValue(Lattice::Secondary, Coord(100, 0, 0), -3.0f);
    g.setValue(Lattice::Secondary, Coord(0, 50, 0), 7.0f);
    EXPECT_EQ(g.activeSampleCount(), 3u);
    EXPECT_EQ(g.activeSampleCount(Lattice::Secondary), 2u);
    const auto range = g.valueRange();
    EXPECT_FLOAT_EQ(range.first, -3.0f);
    EXPECT_FLOAT_EQ(range.second, 7.0f);
    int visited = 0;
    g.foreachActiveSample([&](const Sample&, float) { ++visited; });
    EXPECT_EQ(visited, 3);
    EXPECT_FALSE(g.hasNonFiniteValues());
    g.setValue(Lattice::Secondary, Coord(1, 1, 1), std::nanf(""));
    EXPECT_TRUE(g.hasNonFiniteValues());
}

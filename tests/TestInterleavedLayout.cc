// TestInterleavedLayout.cc: the paper's Eq. 7 array layout and the Cartesian dense layout,
// checked element by element against BccGrid's sample positions.
#include <bccvdb/core/InterleavedLayout.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace bccvdb;
using namespace bccvdb::testutil;
using openvdb::Coord;
using openvdb::Vec3d;

namespace {

std::vector<float> ramp(size_t n)
{
    std::vector<float> v(n);
    for (size_t i = 0; i < n; ++i)
        v[i] = 0.5f * float(i) - 7.0f;
    return v;
}

/// Builds a volume from an nx×ny×nz array and checks every element against Eq. 7.
void checkRoundTrip(int nx, int ny, int nz)
{
    const double T = 0.25;
    const Vec3d origin(1.0, -2.0, 3.5);
    const std::vector<float> data = ramp(size_t(nx) * ny * nz);
    const BccFloatGrid grid = interleavedToBcc(data.data(), nx, ny, nz, T, origin, -100.0f);

    EXPECT_EQ(grid.activeSampleCount(Lattice::Primary), openvdb::Index64(nx) * ny * ((nz + 1) / 2));
    EXPECT_EQ(grid.activeSampleCount(Lattice::Secondary), openvdb::Index64(nx) * ny * (nz / 2));
    EXPECT_DOUBLE_EQ(grid.spacing(), T);
    EXPECT_EQ(grid.background(), -100.0f);

    InterleavedExtent e;
    e.nx = nx;
    e.ny = ny;
    e.nz = nz;
    for (int z = 0; z < nz; ++z) {
        for (int y = 0; y < ny; ++y) {
            for (int x = 0; x < nx; ++x) {
                const Sample s = e.sampleAt(x, y, z);
                ASSERT_EQ(s.lattice, (z % 2) ? Lattice::Secondary : Lattice::Primary);
                ASSERT_TRUE(grid.isActive(s));
                ASSERT_EQ(grid.getValue(s), data[e.offset(x, y, z)]) << x << " " << y << " " << z;
                // Eq. 7: x' = T x + T/2 (z mod 2), y' likewise, z' = T z / 2.
                const double h = 0.5 * (z % 2);
                const Vec3d eq7 = origin + Vec3d(T * (x + h), T * (y + h), T * z / 2.0);
                ASSERT_TRUE(grid.worldPosition(s).eq(eq7, 1e-12)) << grid.worldPosition(s) << eq7;
                // Each grid's own transform agrees, so OpenVDB tools see the same position.
                ASSERT_TRUE(grid.grid(s.lattice).transform().indexToWorld(s.ijk).eq(eq7, 1e-12));
            }
        }
    }

    const InterleavedExtent back = interleavedExtent(grid);
    EXPECT_EQ(back.start, Coord(0));
    EXPECT_EQ(back.nx, nx);
    EXPECT_EQ(back.ny, ny);
    EXPECT_EQ(back.nz, nz);
    EXPECT_EQ(bccToInterleaved(grid, back), data);
}

} // namespace

TEST(InterleavedLayout, RoundTripWithEvenPlaneCountMatchesEq7Positions)
{
    checkRoundTrip(5, 4, 6);
    checkRoundTrip(13, 10, 18); // crosses leaf boundaries on every axis
}

TEST(InterleavedLayout, RoundTripWithOddPlaneCountEndsOnAPrimaryPlane)
{
    checkRoundTrip(5, 4, 7);
    checkRoundTrip(17, 9, 1); // a single primary plane, no secondary samples
    checkRoundTrip(3, 11, 19);
}

TEST(InterleavedLayout, PaperDimensionsGiveTheirSampleCounts)
{
    // Marschner–Lobb 28×28×56: 28³ samples on each lattice.
    {
        const std::vector<float> data(28 * 28 * 56, 1.0f);
        const BccFloatGrid g = interleavedToBcc(data.data(), 28, 28, 56);
        EXPECT_EQ(g.activeSampleCount(Lattice::Primary), 28u * 28u * 28u);
        EXPECT_EQ(g.activeSampleCount(Lattice::Secondary), 28u * 28u * 28u);
    }
    // Tooth 181×181×227: 114 primary and 113 secondary planes.
    {
        const std::vector<float> data(size_t(181) * 181 * 227, 2.0f);
        const BccFloatGrid g = interleavedToBcc(data.data(), 181, 181, 227);
        EXPECT_EQ(g.activeSampleCount(Lattice::Primary), 181u * 181u * 114u);
        EXPECT_EQ(g.activeSampleCount(Lattice::Secondary), 181u * 181u * 113u);
        EXPECT_EQ(g.activeIndexBBox(Lattice::Primary),
            openvdb::CoordBBox(Coord(0), Coord(180, 180, 113)));
        EXPECT_EQ(g.activeIndexBBox(Lattice::Secondary),
            openvdb::CoordBBox(Coord(0), Coord(180, 180, 112)));
    }
}

TEST(InterleavedLayout, ExtentOfASparseVolumeCoversEveryActiveSample)
{
    BccFloatGrid g(0.5, Vec3d(0.0), -1.0f);
    g.setValue(Lattice::Primary, Coord(-3, 2, 4), 1.0f);
    g.setValue(Lattice::Primary, Coord(5, -1, 6), 2.0f);
    g.setValue(Lattice::Secondary, Coord(0, 0, 3), 3.0f); // below the lowest primary plane
    g.setValue(Lattice::Secondary, Coord(7, 9, 6), 4.0f); // on the highest k

    const InterleavedExtent e = interleavedExtent(g);
    EXPECT_EQ(e.start, Coord(-3, -1, 3));
    EXPECT_EQ(e.nx, 11);
    EXPECT_EQ(e.ny, 11);
    EXPECT_EQ(e.nz, 2 * (6 - 3) + 2); // secondary k=6 sits in plane 7

    const std::vector<float> a = bccToInterleaved(g, e);
    ASSERT_EQ(a.size(), e.size());
    size_t found = 0;
    for (int z = 0; z < e.nz; ++z) {
        for (int y = 0; y < e.ny; ++y) {
            for (int x = 0; x < e.nx; ++x) {
                const Sample s = e.sampleAt(x, y, z);
                const float v = a[e.offset(x, y, z)];
                if (g.isActive(s)) {
                    EXPECT_EQ(v, g.getValue(s));
                    ++found;
                } else {
                    EXPECT_EQ(v, -1.0f); // background
                }
            }
        }
    }
    EXPECT_EQ(found, 4u);

    // Back through the array: the same samples at the same world positions.
    const BccFloatGrid h = interleavedToBcc(
        a.data(), e.nx, e.ny, e.nz, 0.5, g.worldPosition(Lattice::Primary, e.start), -1.0f);
    g.foreachActiveSample([&](const Sample& s, float v) {
        const Sample t{s.lattice, s.ijk - e.start};
        EXPECT_EQ(h.getValue(t), v);
        EXPECT_TRUE(h.worldPosition(t).eq(g.worldPosition(s), 1e-12));
    });
}

TEST(InterleavedLayout, EmptyVolumeHasAnEmptyExtent)
{
    const BccFloatGrid g;
    const InterleavedExtent e = interleavedExtent(g);
    EXPECT_TRUE(e.empty());
    EXPECT_EQ(e.size(), 0u);
    const std::string m = messageOf<openvdb::ValueError>([&] { bccToInterleaved(g, e); });
    EXPECT_CONTAINS(m, "empty extent");
}

TEST(InterleavedLayout, RefusesBadDimensionsSpacingAndData)
{
    const std::vector<float> data(8, 0.0f);
    std::string m = messageOf<openvdb::ValueError>([&] { interleavedToBcc(data.data(), 2, 2, 0); });
    EXPECT_CONTAINS(m, "2x2x0");
    m = messageOf<openvdb::ValueError>([&] { interleavedToBcc(data.data(), -2, 2, 2); });
    EXPECT_CONTAINS(m, "-2x2x2");
    m = messageOf<openvdb::ValueError>([&] { interleavedToBcc(nullptr, 2, 2, 2); });
    EXPECT_CONTAINS(m, "null");
    m = messageOf<openvdb::ValueError>([&] { interleavedToBcc(data.data(), 2, 2, 2, 0.0); });
    EXPECT_CONTAINS(m, "spacing");
    m = messageOf<openvdb::ValueError>([&] { denseToGrid(data.data(), 2, 2, 2, -1.0); });
    EXPECT_CONTAINS(m, "-1");
    m = messageOf<openvdb::ValueError>([&] { denseToGrid(data.data(), 0, 2, 2); });
    EXPECT_CONTAINS(m, "0x2x2");
}

TEST(InterleavedLayout, DenseCartesianRoundTripKeepsValuesAndPositions)
{
    const int nx = 9, ny = 3, nz = 17;
    const std::vector<float> data = ramp(size_t(nx) * ny * nz);
    const double h = 0.7;
    const Vec3d origin(-1.0, 0.5, 2.0);
    const openvdb::FloatGrid::Ptr g = denseToGrid(data.data(), nx, ny, nz, h, origin, 3.0f);
    EXPECT_EQ(g->activeVoxelCount(), openvdb::Index64(nx) * ny * nz);
    EXPECT_EQ(g->background(), 3.0f);
    const openvdb::CoordBBox box = g->evalActiveVoxelBoundingBox();
    EXPECT_EQ(box, openvdb::CoordBBox(Coord(0), Coord(nx - 1, ny - 1, nz - 1)));
    auto acc = g->getConstAccessor();
    for (int z = 0; z < nz; ++z) {
        for (int y = 0; y < ny; ++y) {
            for (int x = 0; x < nx; ++x) {
                ASSERT_EQ(acc.getValue(Coord(x, y, z)), data[x + nx * (y + ny * z)]);
            }
        }
    }
    EXPECT_TRUE(g->transform().indexToWorld(Coord(2, 1, 5)).eq(origin + h * Vec3d(2, 1, 5), 1e-12));
    EXPECT_EQ(gridToDense(*g, box), data);
}

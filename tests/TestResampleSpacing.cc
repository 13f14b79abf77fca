// Resampling to BCC at any spacing T = s·h (issue: BCC at any spacing): dimensions, samples that
// coincide with Cartesian ones, the way back, and the sweep at T = h.
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/extract/Sweep.h>
#include <bccvdb/resample/Resample.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace bccvdb;
using openvdb::Coord;
using openvdb::CoordBBox;
using openvdb::Vec3d;

namespace {

/// A random 8-bit Cartesian block, dense, with voxel size @a h at @a origin.
openvdb::FloatGrid::Ptr randomBlock(int n, double h, const Vec3d& origin, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> level(0, 255);
    auto g = openvdb::FloatGrid::create(0.0f);
    auto xf = openvdb::math::Transform::createLinearTransform(h);
    xf->postTranslate(origin);
    g->setTransform(xf);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) g->tree().setValue(Coord(i, j, k), float(level(rng)));
    return g;
}

} // namespace

TEST(ResampleSpacing, DimensionsFollowTheScale)
{
    // (floor(X/s), floor(Y/s), floor(2Z/s)), worked by hand.
    EXPECT_EQ(bccDimensions(Coord(40, 40, 40)), Coord(28, 28, 56));             // s = √2 (Table 1)
    EXPECT_EQ(bccDimensions(Coord(64, 64, 64), 1.0), Coord(64, 64, 128));       // T = h
    EXPECT_EQ(bccDimensions(Coord(64, 64, 64), 2.0), Coord(32, 32, 64));        // T = 2h
    EXPECT_EQ(bccDimensions(Coord(63, 10, 5), 0.5), Coord(126, 20, 20));        // T = h/2
    EXPECT_EQ(bccDimensions(Coord(10, 10, 10), 1.5), Coord(6, 6, 13));          // 10/1.5 = 6.67, 20/1.5 = 13.3
    EXPECT_THROW(bccDimensions(Coord(10), 9.0), openvdb::ValueError);
    EXPECT_THROW(bccDimensions(Coord(10), 0.0), openvdb::ValueError);
    // A dense input fills exactly the derived box at every scale, for the filters whose support
    // reaches the box's last samples (nearest reaches only those whose nearest voxel is in the
    // data: at T = h the last secondary layer, half a voxel past the last voxel, is not).
    auto in = randomBlock(12, 0.5, Vec3d(1.0, 2.0, 3.0), 1);
    for (double s : {1.0, 2.0, 0.75, kOptimalBccScale}) {
        for (ResampleFilter f : {ResampleFilter::Linear, ResampleFilter::Kaiser}) {
            ResampleOptions o;
            o.filter = f;
            o.scale = s;
            const BccFloatGrid out = resampleToBcc(*in, o);
            const Coord n = bccDimensions(Coord(12), s);
            EXPECT_EQ(out.activeSampleCount(), openvdb::Index64(n.x()) * n.y() * n.z()) << s << " " << resampleFilterName(f);
            const BccBox b = bccBoxForCartesianBox(CoordBBox(Coord(0), Coord(11)), s);
            EXPECT_EQ(out.activeIndexBBox(Lattice::Primary), b.primary) << s;
            EXPECT_EQ(out.activeIndexBBox(Lattice::Secondary), b.secondary) << s;
            EXPECT_NEAR(out.spacing(), s * 0.5, 1e-12);
            EXPECT_TRUE(out.origin().eq(Vec3d(1.0, 2.0, 3.0), 1e-12));
        }
    }
    // spacing= in world units sets the same lattice as the scale it implies.
    ResampleOptions bySpacing;
    bySpacing.spacing = 0.5; // = h: scale 1
    EXPECT_EQ(resampleToBcc(*in, bySpacing).activeSampleCount(), 12u * 12u * 24u);
}

TEST(ResampleSpacing, AtTEqualsHThePrimarySamplesAreTheCartesianOnes)
{
    // Primary sample (i,j,k) lies on voxel (i,j,k): nearest and linear give it back exactly, and
    // linear gives each secondary sample the mean of its cube's eight corners (trilinear at the
    // centre), rounded to an integer as the 8-bit input asks.
    auto in = randomBlock(10, 1.0, Vec3d(0.0), 7);
    for (ResampleFilter f : {ResampleFilter::Nearest, ResampleFilter::Linear}) {
        ResampleOptions o;
        o.filter = f;
        o.scale = 1.0;
        const BccFloatGrid out = resampleToBcc(*in, o);
        for (auto it = in->cbeginValueOn(); it; ++it) {
            EXPECT_EQ(out.getValue(Lattice::Primary, it.getCoord()), *it) << resampleFilterName(f) << it.getCoord();
        }
        if (f != ResampleFilter::Linear) continue;
        for (int i = 0; i < 9; ++i) {
            for (int j = 0; j < 9; ++j) {
                for (int k = 0; k < 9; ++k) {
                    double sum = 0.0;
                    for (int c = 0; c < 8; ++c) sum += in->tree().getValue(Coord(i + (c >> 2), j + ((c >> 1) & 1), k + (c & 1)));
                    EXPECT_EQ(out.getValue(Lattice::Secondary, Coord(i, j, k)), float(std::round(sum / 8.0)))
                        << Coord(i, j, k);
                }
            }
        }
    }
    // And back: Cartesian at h = T (scale 1) from that volume, nearest, is the input again.
    ResampleOptions o;
    o.filter = ResampleFilter::Nearest;
    o.scale = 1.0;
    const BccFloatGrid bcc = resampleToBcc(*in, o);
    const auto back = resampleToCartesian(bcc, o);
    EXPECT_NEAR(back->voxelSize().x(), 1.0, 1e-12);
    EXPECT_EQ(back->evalActiveVoxelBoundingBox(), in->evalActiveVoxelBoundingBox());
    for (auto it = in->cbeginValueOn(); it; ++it) EXPECT_EQ(back->tree().getValue(it.getCoord()), *it);
}

TEST(ResampleSpacing, TheSweepAtTEqualsHEqualsExtractionAtEveryIsovalue)
{
    auto in = randomBlock(14, 1.0, Vec3d(0.0), 3);
    ResampleOptions o;
    o.scale = 1.0;
    const BccFloatGrid bcc = resampleToBcc(*in, o);
    const std::vector<double> isos = {20.5, 100.5, 127.5, 200.5};
    ExtractionOptions e;
    e.boundary = Boundary::AllActive;
    for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
        const SweepCounts sw = sweepIsovalues(bcc, m, isos, e);
        for (size_t k = 0; k < isos.size(); ++k) {
            const ExtractionStats st = extractIsosurface(bcc, isos[k], m, e).stats;
            EXPECT_EQ(sw.triangles[k], st.triangles) << methodName(m) << " iso " << isos[k];
            EXPECT_EQ(sw.cellsIntersected[k], st.cellsIntersected) << methodName(m) << " iso " << isos[k];
        }
    }
}

TEST(ResampleSpacing, BadSpacingsAreRefused)
{
    auto in = randomBlock(4, 1.0, Vec3d(0.0), 5);
    ResampleOptions o;
    o.scale = 20.0;
    EXPECT_THROW(resampleToBcc(*in, o), openvdb::ValueError);
    o.scale = kOptimalBccScale;
    o.spacing = -1.0;
    EXPECT_THROW(resampleToBcc(*in, o), openvdb::ValueError);
    o.spacing = 100.0; // T = 100 h
    EXPECT_THROW(resampleToBcc(*in, o), openvdb::ValueError);
}

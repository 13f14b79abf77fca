// TestSynthetic.cc: Marschner–Lobb values, dimensions and positions on both lattices, and the
// BCC narrow-band sphere: distances, signs when probed, sparsity, background and class.
#include <bccvdb/core/Synthetic.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

using namespace bccvdb;
using openvdb::Coord;
using openvdb::CoordBBox;
using openvdb::Vec3d;

namespace {
constexpr double kPi = 3.14159265358979323846;

/// The formula written out again, independently of the library's.
double referenceMarschnerLobb(double x, double y, double z)
{
    const double fM = 6.0, alpha = 0.25;
    const double r = std::hypot(x, y);
    return (1.0 - std::sin(kPi * z / 2.0) +
               alpha * (1.0 + std::cos(2.0 * kPi * fM * std::cos(kPi * r / 2.0)))) /
           (2.0 * (1.0 + alpha));
}
} // namespace

TEST(SyntheticMarschnerLobb, ValuesAtKnownPoints)
{
    // On the z axis r = 0 and cos(2π·6·1) = 1, so ρ = (1 − sin(πz/2) + 2α)/(2(1+α)).
    EXPECT_NEAR(marschnerLobb(Vec3d(0, 0, 0)), 0.6, 1e-12);
    EXPECT_NEAR(marschnerLobb(Vec3d(0, 0, 1)), 0.2, 1e-12);
    EXPECT_NEAR(marschnerLobb(Vec3d(0, 0, -1)), 1.0, 1e-12);
    // r = 1: cos(π/2) = 0, cos(0) = 1: the same as on the axis.
    EXPECT_NEAR(marschnerLobb(Vec3d(1, 0, 0)), 0.6, 1e-12);
    EXPECT_NEAR(marschnerLobb(Vec3d(0.6, 0.8, 0)), 0.6, 1e-12);
    // cos(πr/2) = 1/24 makes the inner cosine cos(π/2) = 0: ρ = (1 + α)/(2(1+α)) = 0.5 at z = 0.
    const double r = 2.0 / kPi * std::acos(1.0 / 24.0);
    EXPECT_NEAR(marschnerLobb(Vec3d(r, 0, 0)), 0.5, 1e-12);
    // cos(πr/2) = 1/12 makes it cos(π) = −1: ρ = 1/(2(1+α)) = 0.4.
    EXPECT_NEAR(marschnerLobb(Vec3d(0, 2.0 / kPi * std::acos(1.0 / 12.0), 0)), 0.4, 1e-12);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 100; ++i) {
        const Vec3d p(u(rng), u(rng), u(rng));
        EXPECT_NEAR(marschnerLobb(p), referenceMarschnerLobb(p.x(), p.y(), p.z()), 1e-12);
        EXPECT_GE(marschnerLobb(p), 0.0);
        EXPECT_LE(marschnerLobb(p), 1.0);
    }
}

TEST(SyntheticMarschnerLobb, Cartesian40CubeCoversTheDomain)
{
    auto grid = createCartesianMarschnerLobb(40);
    EXPECT_EQ(grid->activeVoxelCount(), 40u * 40u * 40u);
    EXPECT_EQ(grid->evalActiveVoxelBoundingBox(), CoordBBox(Coord(0), Coord(39)));
    EXPECT_NEAR(grid->voxelSize()[0], 2.0 / 39.0, 1e-12);
    EXPECT_TRUE(grid->indexToWorld(Coord(0)).eq(Vec3d(-1.0), 1e-12));
    EXPECT_TRUE(grid->indexToWorld(Coord(39)).eq(Vec3d(1.0), 1e-12));
    EXPECT_TRUE(
        grid->indexToWorld(Coord(13, 0, 26)).eq(Vec3d(-1 + 26.0 / 39, -1, -1 + 52.0 / 39), 1e-12));
    auto acc = grid->getConstAccessor();
    for (const Coord& c : {Coord(0), Coord(39), Coord(5, 17, 31), Coord(20, 20, 20)}) {
        const Vec3d p = grid->indexToWorld(c);
        EXPECT_NEAR(acc.getValue(c), referenceMarschnerLobb(p.x(), p.y(), p.z()), 1e-6) << c;
    }
}

TEST(SyntheticMarschnerLobb, Bcc28Is28x28x56WithTheLastSecondaryLayerOutside)
{
    const BccFloatGrid g = createBccMarschnerLobb(28);
    const double T = 2.0 / 27.0;
    EXPECT_NEAR(g.spacing(), T, 1e-12);
    EXPECT_TRUE(g.origin().eq(Vec3d(-1.0), 1e-12));
    EXPECT_EQ(g.activeIndexBBox(Lattice::Primary), CoordBBox(Coord(0), Coord(27)));
    EXPECT_EQ(g.activeIndexBBox(Lattice::Secondary), CoordBBox(Coord(0), Coord(27)));
    // 28 × 28 samples per plane, 56 interleaved planes.
    EXPECT_EQ(g.activeSampleCount(), 28u * 28u * 56u);
    EXPECT_TRUE(g.worldPosition(Lattice::Primary, Coord(27)).eq(Vec3d(1.0), 1e-12));
    EXPECT_TRUE(g.worldPosition(Lattice::Secondary, Coord(0)).eq(Vec3d(-1.0 + T / 2), 1e-12));
    EXPECT_TRUE(g.worldPosition(Lattice::Secondary, Coord(27)).eq(Vec3d(1.0 + T / 2), 1e-12));
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        for (const Coord& c : {Coord(0), Coord(27), Coord(3, 14, 25)}) {
            const Vec3d p = g.worldPosition(l, c);
            EXPECT_NEAR(g.getValue(l, c), referenceMarschnerLobb(p.x(), p.y(), p.z()), 1e-6);
        }
    }
}

TEST(SyntheticMarschnerLobb, EightBitQuantisationStoresRoundedIntegers)
{
    auto grid = createCartesianMarschnerLobb(20, /*eightBit=*/true);
    const BccFloatGrid bcc = createBccMarschnerLobb(14, /*eightBit=*/true);
    int count = 0;
    for (auto it = grid->cbeginValueOn(); it; ++it, ++count) {
        const Vec3d p = grid->indexToWorld(it.getCoord());
        EXPECT_EQ(*it, float(std::round(255.0 * referenceMarschnerLobb(p.x(), p.y(), p.z()))));
    }
    EXPECT_EQ(count, 20 * 20 * 20);
    bcc.foreachActiveSample([&](const Sample& s, float v) {
        EXPECT_EQ(v, std::round(v));
        EXPECT_GE(v, 0.0f);
        EXPECT_LE(v, 255.0f);
        const Vec3d p = bcc.worldPosition(s);
        EXPECT_EQ(v, float(std::round(255.0 * referenceMarschnerLobb(p.x(), p.y(), p.z()))));
    });
}

TEST(SyntheticMarschnerLobb, RefusesTooFewSamples)
{
    EXPECT_THROW(createCartesianMarschnerLobb(1), openvdb::ValueError);
    EXPECT_THROW(createBccMarschnerLobb(0), openvdb::ValueError);
}

TEST(SyntheticSphere, BccBandHoldsSignedDistancesAtSamplePositions)
{
    const double radius = 10.0, T = 0.5, halfWidth = 3.0;
    const Vec3d center(0.3, -0.7, 1.1), origin(0.25, 0.0, -0.5);
    const BccFloatGrid g = createBccLevelSetSphere(radius, center, T, halfWidth, origin);
    const double w = halfWidth * T;
    EXPECT_FLOAT_EQ(g.background(), float(w));
    EXPECT_EQ(g.primary().getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(g.secondary().getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_TRUE(g.origin().eq(origin, 1e-12));
    std::uint64_t n = 0;
    g.foreachActiveSample([&](const Sample& s, float v) {
        const double d = (g.worldPosition(s) - center).length() - radius;
        ASSERT_LT(std::abs(d), w);
        ASSERT_NEAR(v, d, 1e-5);
        ++n;
    });
    // Every sample within the band is active: walk the band's bounding box on both lattices.
    std::uint64_t expected = 0;
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        const double s = l == Lattice::Primary ? 0.0 : 0.5;
        const Vec3d c = (center - origin) / T - Vec3d(s);
        const int R = int(std::ceil((radius + w) / T)) + 1;
        for (int i = int(c.x()) - R; i <= int(c.x()) + R; ++i) {
            for (int j = int(c.y()) - R; j <= int(c.y()) + R; ++j) {
                for (int k = int(c.z()) - R; k <= int(c.z()) + R; ++k) {
                    const double d =
                        (g.worldPosition(l, Coord(i, j, k)) - center).length() - radius;
                    if (std::abs(d) < w) {
                        ++expected;
                        ASSERT_TRUE(g.isActive(Sample{l, Coord(i, j, k)})) << Coord(i, j, k);
                    }
                }
            }
        }
    }
    EXPECT_EQ(n, expected);
}

TEST(SyntheticSphere, BccInsideIsNegativeWhenProbed)
{
    const double radius = 20.0, T = 1.0;
    const BccFloatGrid g = createBccLevelSetSphere(radius, Vec3d(0.0), T, 3.0);
    const float bg = g.background();
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        // Centre, well inside: an inactive tile or value of −background.
        EXPECT_EQ(g.getValue(l, Coord(0)), -bg);
        EXPECT_FALSE(g.isActive(Sample{l, Coord(0)}));
        EXPECT_EQ(g.getValue(l, Coord(10, -5, 3)), -bg);
        EXPECT_EQ(g.getValue(l, Coord(40, 0, 0)), bg);
        EXPECT_EQ(g.getValue(l, Coord(1000, 1000, -1000)), bg);
    }
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-40.0, 40.0);
    for (int i = 0; i < 2000; ++i) {
        const Coord c(int(u(rng)), int(u(rng)), int(u(rng)));
        for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
            const double d = (g.worldPosition(l, c)).length() - radius;
            const float v = g.getValue(l, c);
            if (std::abs(d) > 1e-3) {
                EXPECT_EQ(v < 0.0f, d < 0.0) << c << " d=" << d << " v=" << v;
            }
        }
    }
}

TEST(SyntheticSphere, BccBandIsSparse)
{
    const double radius = 120.0, T = 1.0, halfWidth = 3.0;
    const BccFloatGrid g = createBccLevelSetSphere(radius, Vec3d(0.5, 0.25, 0.0), T, halfWidth);
    // Band volume (4/3)π((r+w)³ − (r−w)³) at 2 samples per T³.
    const double w = halfWidth * T;
    const double bandSamples = 2.0 * 4.0 / 3.0 * kPi *
                               (std::pow(radius + w, 3) - std::pow(radius - w, 3)) / std::pow(T, 3);
    const double count = double(g.activeSampleCount());
    EXPECT_NEAR(count / bandSamples, 1.0, 0.01) << count << " vs " << bandSamples;
    const double cube = 2.0 * std::pow(2.0 * (radius + w) / T, 3);
    EXPECT_LT(count, 0.1 * cube);
    // Memory follows the band (in 8³ leaves), not the cube.
    EXPECT_LT(double(g.memUsage()), 0.3 * cube * sizeof(float));
}

TEST(SyntheticSphere, WorldBandMatchesCartesianBandWidth)
{
    const float h = 0.5f;
    auto cart = createCartesianLevelSetSphere(8.0f, openvdb::Vec3f(0.0f), h, 3.0f);
    EXPECT_EQ(cart->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_FLOAT_EQ(cart->background(), 3.0f * h);
    const double T = std::sqrt(2.0) * h;
    const BccFloatGrid bcc =
        createBccLevelSetSphereWorldBand(8.0, Vec3d(0.0), T, /*worldHalfWidth=*/3.0 * h);
    EXPECT_NEAR(bcc.background(), cart->background(), 1e-6);
    EXPECT_NEAR(bcc.spacing(), T, 1e-12);
    bcc.foreachActiveSample([&](const Sample& s, float v) {
        EXPECT_LT(std::abs(v), 3.0 * h);
        EXPECT_NEAR(v, bcc.worldPosition(s).length() - 8.0, 1e-5);
    });
    // A band of 3h is 3/√2 ≈ 2.1 > 1 spacings of T: valid. Narrower than one spacing is not.
    EXPECT_THROW(
        createBccLevelSetSphereWorldBand(8.0, Vec3d(0.0), T, 0.9 * T), openvdb::ValueError);
    EXPECT_THROW(createBccLevelSetSphere(-1.0, Vec3d(0.0), T), openvdb::ValueError);
}

TEST(SyntheticSphere, BccRadius200IsBuiltFromTheBandOnly)
{
    // Work follows the band: 2·4π·200²·6 ≈ 6·10⁶ samples, against 2·406³ ≈ 1.3·10⁸ in the
    // bounding cube. A loop over the cube would be 20× slower than the bound below allows for.
    const auto t0 = std::chrono::steady_clock::now();
    const BccFloatGrid g = createBccLevelSetSphere(200.0, Vec3d(0.0), 1.0, 3.0);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double bandSamples = 2.0 * 4.0 / 3.0 * kPi * (std::pow(203.0, 3) - std::pow(197.0, 3));
    EXPECT_NEAR(double(g.activeSampleCount()) / bandSamples, 1.0, 0.01);
    EXPECT_EQ(g.getValue(Lattice::Secondary, Coord(100, 100, 0)), -3.0f);
    std::cout << "[ timing   ] BCC sphere radius 200, half-width 3: " << g.activeSampleCount()
              << " samples in " << seconds << " s\n";
    EXPECT_LT(seconds, 30.0);
}

// Radius 800 (the size the brief asks to be fast): about 4.8·10⁷ samples and 0.9 GiB at
// half-width 1.5, a few seconds of CPU. Too heavy for every test run (and for sanitizer builds);
// run with --gtest_also_run_disabled_tests.
TEST(SyntheticSphere, DISABLED_BccRadius800IsBuiltFromTheBandOnly)
{
    const auto t0 = std::chrono::steady_clock::now();
    const BccFloatGrid g = createBccLevelSetSphere(800.0, Vec3d(0.0), 1.0, 1.5);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double bandSamples = 2.0 * 4.0 / 3.0 * kPi * (std::pow(801.5, 3) - std::pow(798.5, 3));
    EXPECT_NEAR(double(g.activeSampleCount()) / bandSamples, 1.0, 0.01);
    EXPECT_EQ(g.getValue(Lattice::Primary, Coord(0)), -1.5f);
    EXPECT_EQ(g.getValue(Lattice::Secondary, Coord(500, 400, 0)), -1.5f);
    EXPECT_EQ(g.getValue(Lattice::Secondary, Coord(600, 600, 0)), 1.5f);
    std::cout << "[ timing   ] BCC sphere radius 800, half-width 1.5: " << g.activeSampleCount()
              << " samples in " << seconds << " s, " << g.memUsage() / (1 << 20) << " MiB\n";
    // A loop over the bounding cube (2·1603³ ≈ 8·10⁹ samples) would take minutes.
    EXPECT_LT(seconds, 60.0);
}

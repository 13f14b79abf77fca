// TestResample.cc: Cartesian ↔ BCC resampling: the paper's dimensions, accuracy per filter
// against direct sampling of smooth functions, exact constants, integer (8-bit) rounding and
// clamping, and sparse in → sparse out.
#include <bccvdb/resample/Resample.h>
#include <bccvdb/core/Synthetic.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

using namespace bccvdb;
using openvdb::Coord;
using openvdb::CoordBBox;
using openvdb::Vec3d;

namespace {
constexpr double kPi = 3.14159265358979323846;
const double kSqrt2 = std::sqrt(2.0);

struct ErrorStats {
    double max = 0.0, sumSq = 0.0;
    std::uint64_t n = 0;
    void add(double e)
    {
        max = std::max(max, std::abs(e));
        sumSq += e * e;
        ++n;
    }
    double rms() const { return n ? std::sqrt(sumSq / double(n)) : 0.0; }
};

const char* filterName(ResampleFilter f)
{
    switch (f) {
    case ResampleFilter::Nearest:
        return "nearest";
    case ResampleFilter::Linear:
        return "linear";
    case ResampleFilter::Kaiser:
        return "kaiser";
    }
    return "?";
}

ResampleOptions withFilter(ResampleFilter f)
{
    ResampleOptions o;
    o.filter = f;
    return o;
}

/// A smooth test function in voxel units: three plane waves of at most 0.07 cycles per voxel
/// (the Cartesian Nyquist limit is 0.5, the BCC one along the axes 1/(2√2) ≈ 0.35).
double smooth(const Vec3d& p)
{
    return std::cos(2 * kPi * (0.031 * p.x() + 0.047 * p.y() + 0.023 * p.z())) +
           0.5 * std::cos(2 * kPi * (0.043 * p.x() - 0.029 * p.y() + 0.052 * p.z()) + 1.0) +
           0.25 * std::cos(2 * kPi * 0.061 * p.z() + 0.5);
}

/// Volume of the shell of half-thickness w around a sphere of radius r.
double shellVolume(double r, double w)
{
    return 4.0 / 3.0 * kPi * (std::pow(r + w, 3) - std::pow(std::max(0.0, r - w), 3));
}

bool insideBox(const Vec3d& p, double lo, double hi)
{
    return p.x() >= lo && p.y() >= lo && p.z() >= lo && p.x() <= hi && p.y() <= hi && p.z() <= hi;
}

/// Cartesian → BCC error of each filter against sampling @a f directly at the BCC positions,
/// over samples at least @a margin world units inside [lo, hi]³.
ErrorStats toBccError(const openvdb::FloatGrid& input, ResampleFilter filter,
    const ScalarFunction& f, double lo, double hi, double margin)
{
    const BccFloatGrid out = resampleToBcc(input, withFilter(filter));
    ErrorStats e;
    out.foreachActiveSample([&](const Sample& s, float v) {
        const Vec3d p = out.worldPosition(s);
        if (insideBox(p, lo + margin, hi - margin)) e.add(double(v) - f(p));
    });
    return e;
}

ErrorStats toCartesianError(const BccFloatGrid& input, ResampleFilter filter,
    const ScalarFunction& f, double lo, double hi, double margin)
{
    const auto out = resampleToCartesian(input, withFilter(filter));
    ErrorStats e;
    for (auto it = out->cbeginValueOn(); it; ++it) {
        const Vec3d p = out->indexToWorld(it.getCoord());
        if (insideBox(p, lo + margin, hi - margin)) e.add(double(*it) - f(p));
    }
    return e;
}

void report(const char* what, ResampleFilter f, const ErrorStats& e)
{
    std::printf("[ accuracy ] %-28s %-8s max %.3e  rms %.3e  (%llu samples)\n", what, filterName(f),
        e.max, e.rms(), static_cast<unsigned long long>(e.n));
}

} // namespace

// ---------------------------------------------------------------------------------------------
// Dimensions

TEST(ResampleDimensions, MatchThePapersTable1)
{
    EXPECT_EQ(bccDimensions(Coord(40, 40, 40)), Coord(28, 28, 56));
    EXPECT_EQ(bccDimensions(Coord(64, 64, 64)), Coord(45, 45, 90));
    EXPECT_EQ(bccDimensions(Coord(120, 120, 34)), Coord(84, 84, 48));
    EXPECT_EQ(bccDimensions(Coord(256, 256, 161)), Coord(181, 181, 227));
    EXPECT_EQ(bccDimensions(Coord(256, 256, 256)), Coord(181, 181, 362));
}

TEST(ResampleDimensions, BoxesSplitThePlanesIntoPrimaryAndSecondary)
{
    for (const Coord& d : {Coord(40, 40, 40), Coord(64, 64, 64), Coord(120, 120, 34),
             Coord(256, 256, 161), Coord(256, 256, 256)}) {
        const BccBox b = bccBoxForCartesianBox(CoordBBox(Coord(0), d - Coord(1)));
        const Coord n = bccDimensions(d);
        EXPECT_EQ(b.primary.min(), Coord(0));
        EXPECT_EQ(b.secondary.min(), Coord(0));
        EXPECT_EQ(b.primary.dim().x(), n.x());
        EXPECT_EQ(b.primary.dim().y(), n.y());
        EXPECT_EQ(b.secondary.dim().x(), n.x());
        EXPECT_EQ(b.secondary.dim().y(), n.y());
        // Even planes primary, odd secondary.
        EXPECT_EQ(b.primary.dim().z(), (n.z() + 1) / 2);
        EXPECT_EQ(b.secondary.dim().z(), n.z() / 2);
        EXPECT_EQ(b.volume(), openvdb::Index64(n.x()) * n.y() * n.z());
    }
    // The inverse gives the smallest Cartesian box with these BCC dimensions.
    const BccBox b40 = bccBoxForCartesianBox(CoordBBox(Coord(0), Coord(39)));
    EXPECT_EQ(cartesianBoxForBccBox(b40), CoordBBox(Coord(0), Coord(39)));
    const BccBox b161 = bccBoxForCartesianBox(CoordBBox(Coord(0), Coord(255, 255, 160)));
    EXPECT_EQ(cartesianBoxForBccBox(b161), CoordBBox(Coord(0), Coord(255, 255, 160)));
    // 119 and 120 both give 84 samples; the inverse picks 119.
    const BccBox b120 = bccBoxForCartesianBox(CoordBBox(Coord(0), Coord(119, 119, 33)));
    EXPECT_EQ(cartesianBoxForBccBox(b120), CoordBBox(Coord(0), Coord(118, 118, 33)));
}

TEST(ResampleDimensions, DenseInputGivesExactlyThePapersBox)
{
    for (const Coord& d : {Coord(40, 40, 40), Coord(64, 64, 64), Coord(120, 120, 34)}) {
        auto in = sampleCartesian([](const Vec3d&) { return 1.0; },
            CoordBBox(Coord(0), d - Coord(1)), 0.5, Vec3d(3.0, -2.0, 1.0));
        for (ResampleFilter f : {ResampleFilter::Nearest, ResampleFilter::Kaiser}) {
            const BccFloatGrid out = resampleToBcc(*in, withFilter(f));
            const BccBox b = bccBoxForCartesianBox(CoordBBox(Coord(0), d - Coord(1)));
            EXPECT_EQ(out.activeIndexBBox(Lattice::Primary), b.primary) << d;
            EXPECT_EQ(out.activeIndexBBox(Lattice::Secondary), b.secondary) << d;
            const Coord n = bccDimensions(d);
            EXPECT_EQ(out.activeSampleCount(), openvdb::Index64(n.x()) * n.y() * n.z()) << d;
            // T = √2·h, primary (0,0,0) at voxel (0,0,0).
            EXPECT_NEAR(out.spacing(), kSqrt2 * 0.5, 1e-12);
            EXPECT_TRUE(out.origin().eq(Vec3d(3.0, -2.0, 1.0), 1e-12));
        }
    }
}

TEST(ResampleDimensions, BccToCartesianRoundTripsThe40Cube)
{
    const BccFloatGrid ml = createBccMarschnerLobb(28);
    const auto out = resampleToCartesian(ml, withFilter(ResampleFilter::Linear));
    EXPECT_EQ(out->evalActiveVoxelBoundingBox(), CoordBBox(Coord(0), Coord(39)));
    EXPECT_EQ(out->activeVoxelCount(), 40u * 40u * 40u);
    EXPECT_NEAR(out->voxelSize()[0], ml.spacing() / kSqrt2, 1e-12);
    EXPECT_TRUE(out->indexToWorld(Coord(0)).eq(Vec3d(-1.0), 1e-12));
    // An explicit box overrides the derived one.
    ResampleOptions o = withFilter(ResampleFilter::Nearest);
    o.cartesianBox = CoordBBox(Coord(2), Coord(30));
    EXPECT_EQ(resampleToCartesian(ml, o)->evalActiveVoxelBoundingBox(), o.cartesianBox);
}

// ---------------------------------------------------------------------------------------------
// Kernel

TEST(ResampleKernel, KaiserWindowedSincInterpolatesAndVanishesAtTheRadius)
{
    EXPECT_DOUBLE_EQ(kaiserWindowedSinc(0.0, 3.0, 8.93), 1.0);
    for (double d : {1.0, 2.0, -1.0, -2.0})
        EXPECT_NEAR(kaiserWindowedSinc(d, 3.0, 8.93), 0.0, 1e-15);
    EXPECT_EQ(kaiserWindowedSinc(3.0, 3.0, 8.93), 0.0);
    EXPECT_EQ(kaiserWindowedSinc(-3.5, 3.0, 8.93), 0.0);
    EXPECT_GT(kaiserWindowedSinc(0.5, 3.0, 8.93), 0.5);
    EXPECT_LT(kaiserWindowedSinc(1.5, 3.0, 8.93), 0.0); // the sinc's first negative lobe
    EXPECT_DOUBLE_EQ(kaiserWindowedSinc(0.7, 3.0, 8.93), kaiserWindowedSinc(-0.7, 3.0, 8.93));
    // Unnormalised weights sum to nearly, but not exactly, one: hence the normalisation.
    for (double f : {0.1, 0.25, 0.5, 0.8}) {
        double sum = 0.0;
        for (int n = -3; n <= 3; ++n)
            sum += kaiserWindowedSinc(f - n, 3.0, 8.93);
        EXPECT_NEAR(sum, 1.0, 0.02) << f;
    }
}

TEST(ResampleKernel, RefusesBadOptions)
{
    auto in = sampleCartesian([](const Vec3d&) { return 1.0; }, CoordBBox(Coord(0), Coord(3)), 1.0);
    ResampleOptions o;
    o.kaiserRadius = 0.5;
    EXPECT_THROW(resampleToBcc(*in, o), openvdb::ValueError);
    o.kaiserRadius = 3.0;
    o.kaiserAlpha = -1.0;
    EXPECT_THROW(resampleToBcc(*in, o), openvdb::ValueError);
    // A rotated transform is not a Cartesian lattice we can factor per axis.
    auto rotated = in->deepCopy();
    auto xf = openvdb::math::Transform::createLinearTransform(1.0);
    xf->postRotate(0.3, openvdb::math::Z_AXIS);
    rotated->setTransform(xf);
    EXPECT_THROW(resampleToBcc(*rotated, ResampleOptions()), openvdb::ValueError);
}

// ---------------------------------------------------------------------------------------------
// Accuracy
//
// Bounds: each threshold is the error measured on this test (printed as "[ accuracy ]", and
// quoted beside the bounds) times about 1.5, rounded up, so that it catches a regression of the
// filter (a wrong weight table or offset raises the error by an order of magnitude) but not a
// change in summation order. The orderings kaiser < linear < nearest are checked separately.
// The Kaiser errors (~10⁻³) are the kernel's own: with α = 8.93 over radius 3 the window is
// narrow and its pass band droops; in 1D, a cosine of 0.07 cycles per sample comes back with an
// error of up to 1.7·10⁻³ (computed independently of this code), matching what is measured.

TEST(ResampleAccuracy, CartesianToBccOnASmoothFunctionOrdersTheFilters)
{
    // 64³ voxels, h = 1; compare samples whose kernel support lies inside (4 voxels margin).
    auto in = sampleCartesian(smooth, CoordBBox(Coord(0), Coord(63)), 1.0);
    ErrorStats e[3];
    const ResampleFilter filters[3] = {
        ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser};
    for (int i = 0; i < 3; ++i) {
        e[i] = toBccError(*in, filters[i], smooth, 0.0, 63.0, 4.0);
        report("smooth, Cartesian->BCC", filters[i], e[i]);
        EXPECT_GT(e[i].n, 100000u);
    }
    EXPECT_LT(e[2].max, e[1].max);
    EXPECT_LT(e[1].max, e[0].max);
    EXPECT_LT(e[2].rms(), e[1].rms());
    EXPECT_LT(e[1].rms(), e[0].rms());
    // Measured: nearest 0.402 / 0.0923, linear 0.0351 / 0.0112, kaiser 2.04e-3 / 5.40e-4.
    EXPECT_LT(e[0].max, 0.60);
    EXPECT_LT(e[0].rms(), 0.14);
    EXPECT_LT(e[1].max, 0.053);
    EXPECT_LT(e[1].rms(), 0.017);
    EXPECT_LT(e[2].max, 3.1e-3);
    EXPECT_LT(e[2].rms(), 8.1e-4);
}

TEST(ResampleAccuracy, BccToCartesianOnASmoothFunctionOrdersTheFilters)
{
    // BCC samples of the same function over the 64³ region (T = √2), back to h = 1.
    const BccBox box = bccBoxForCartesianBox(CoordBBox(Coord(0), Coord(63)));
    const BccFloatGrid in = sampleBcc(smooth, box, kSqrt2);
    ErrorStats e[3];
    const ResampleFilter filters[3] = {
        ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser};
    for (int i = 0; i < 3; ++i) {
        // Margin: the Kaiser radius 3·T plus one voxel.
        e[i] = toCartesianError(in, filters[i], smooth, 0.0, 62.5, 3.0 * kSqrt2 + 1.0);
        report("smooth, BCC->Cartesian", filters[i], e[i]);
        EXPECT_GT(e[i].n, 100000u);
    }
    EXPECT_LT(e[2].max, e[1].max);
    EXPECT_LT(e[1].max, e[0].max);
    EXPECT_LT(e[2].rms(), e[1].rms());
    EXPECT_LT(e[1].rms(), e[0].rms());
    // Measured: nearest 0.376 / 0.101, linear 0.0351 / 0.0118, kaiser 2.50e-3 / 1.09e-3.
    EXPECT_LT(e[0].max, 0.57);
    EXPECT_LT(e[0].rms(), 0.152);
    EXPECT_LT(e[1].max, 0.053);
    EXPECT_LT(e[1].rms(), 0.018);
    EXPECT_LT(e[2].max, 3.8e-3);
    EXPECT_LT(e[2].rms(), 1.7e-3);
}

TEST(ResampleAccuracy, MarschnerLobbAt121CubedOrdersTheFilters)
{
    // At n = 121 (h = 1/60) the function's highest local frequency, about 9.4 cycles per unit,
    // is 0.16 cycles per voxel: band-limited enough for interpolation to be meaningful (at the
    // paper's 40³ it is 0.48, at the Nyquist limit).
    const int n = 121;
    const double h = 2.0 / (n - 1);
    auto in = createCartesianMarschnerLobb(n);
    const ScalarFunction ml = [](const Vec3d& p) { return marschnerLobb(p); };
    ErrorStats e[3];
    const ResampleFilter filters[3] = {
        ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser};
    for (int i = 0; i < 3; ++i) {
        e[i] = toBccError(*in, filters[i], ml, -1.0, 1.0, 4.0 * h);
        report("Marschner-Lobb, Cart->BCC", filters[i], e[i]);
    }
    EXPECT_LT(e[2].rms(), e[1].rms());
    EXPECT_LT(e[1].rms(), e[0].rms());
    EXPECT_LT(e[2].max, e[1].max);
    EXPECT_LT(e[1].max, e[0].max);
    // Measured: nearest 0.0691 / 0.0171, linear 0.0116 / 4.63e-3, kaiser 1.81e-3 / 5.56e-4.
    EXPECT_LT(e[0].max, 0.104);
    EXPECT_LT(e[0].rms(), 0.026);
    EXPECT_LT(e[1].max, 0.018);
    EXPECT_LT(e[1].rms(), 7.0e-3);
    EXPECT_LT(e[2].max, 2.8e-3);
    EXPECT_LT(e[2].rms(), 8.4e-4);

    // And back: Marschner–Lobb sampled on the BCC lattice of that grid, to Cartesian.
    const BccBox box = bccBoxForCartesianBox(CoordBBox(Coord(0), Coord(n - 1)));
    const BccFloatGrid bcc = sampleBcc(ml, box, kSqrt2 * h, Vec3d(-1.0));
    ErrorStats b[3];
    for (int i = 0; i < 3; ++i) {
        b[i] = toCartesianError(bcc, filters[i], ml, -1.0, 1.0 - h, (3.0 * kSqrt2 + 1.0) * h);
        report("Marschner-Lobb, BCC->Cart", filters[i], b[i]);
    }
    EXPECT_LT(b[2].rms(), b[1].rms());
    EXPECT_LT(b[1].rms(), b[0].rms());
    EXPECT_LT(b[2].max, b[1].max);
    EXPECT_LT(b[1].max, b[0].max);
    // Measured: nearest 0.0714 / 0.0185, linear 0.0209 / 4.78e-3, kaiser 3.21e-3 / 1.31e-3.
    EXPECT_LT(b[0].max, 0.11);
    EXPECT_LT(b[0].rms(), 0.028);
    EXPECT_LT(b[1].max, 0.032);
    EXPECT_LT(b[1].rms(), 7.2e-3);
    EXPECT_LT(b[2].max, 4.9e-3);
    EXPECT_LT(b[2].rms(), 2.0e-3);
}

TEST(ResampleAccuracy, LinearFiltersReproduceAffineFunctions)
{
    const ScalarFunction affine = [](const Vec3d& p) {
        return 0.2 * p.x() - 0.3 * p.y() + 0.05 * p.z() + 1.0;
    };
    auto in = sampleCartesian(affine, CoordBBox(Coord(0), Coord(23)), 1.0);
    EXPECT_LT(toBccError(*in, ResampleFilter::Linear, affine, 0.0, 23.0, 1.0).max, 1e-5);
    // Barycentric interpolation on the Delaunay tetrahedra is exact for affine functions.
    const BccFloatGrid bcc =
        sampleBcc(affine, bccBoxForCartesianBox(CoordBBox(Coord(0), Coord(23))), kSqrt2);
    const ErrorStats e = toCartesianError(bcc, ResampleFilter::Linear, affine, 0.0, 22.0, 1.5);
    EXPECT_GT(e.n, 5000u);
    EXPECT_LT(e.max, 1e-5);
}

// ---------------------------------------------------------------------------------------------
// Constants, integers

TEST(ResampleValues, ConstantsAreReproducedExactly)
{
    const float c = 7.25f;
    for (ResampleFilter f :
        {ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser}) {
        // Background equal to the constant: every output sample is exact.
        auto in = sampleCartesian([&](const Vec3d&) { return double(c); },
            CoordBBox(Coord(0), Coord(30)), 1.0, Vec3d(0.0), c);
        ResampleOptions o = withFilter(f);
        o.integerValues = IntegerValues::No;
        const BccFloatGrid bcc = resampleToBcc(*in, o);
        ASSERT_GT(bcc.activeSampleCount(), 0u);
        bcc.foreachActiveSample([&](const Sample&, float v) { ASSERT_EQ(v, c) << filterName(f); });
        const auto back = resampleToCartesian(bcc, o);
        ASSERT_GT(back->activeVoxelCount(), 0u);
        for (auto it = back->cbeginValueOn(); it; ++it)
            ASSERT_EQ(*it, c) << filterName(f);
        // Background 0: exact wherever the support lies inside the data.
        auto in0 = sampleCartesian(
            [&](const Vec3d&) { return double(c); }, CoordBBox(Coord(0), Coord(30)), 1.0);
        const BccFloatGrid bcc0 = resampleToBcc(*in0, o);
        bcc0.foreachActiveSample([&](const Sample& s, float v) {
            if (insideBox(bcc0.worldPosition(s), 3.0, 27.0)) {
                ASSERT_EQ(v, c) << filterName(f);
            }
        });
    }
}

TEST(ResampleValues, EightBitInputIsRoundedAndClampedToItsRange)
{
    // A step from 0 to 255 makes the windowed sinc overshoot on both sides.
    const ScalarFunction step = [](const Vec3d& p) {
        return p.x() + 0.3 * p.y() < 12.0 ? 0.0 : 255.0;
    };
    auto in = sampleCartesian(step, CoordBBox(Coord(0), Coord(23)), 1.0);
    ResampleOptions raw;
    raw.integerValues = IntegerValues::No;
    const BccFloatGrid unrounded = resampleToBcc(*in, raw);
    bool fractional = false, overshoot = false;
    unrounded.foreachActiveSample([&](const Sample&, float v) {
        fractional = fractional || v != std::round(v);
        overshoot = overshoot || v < 0.0f || v > 255.0f;
    });
    EXPECT_TRUE(fractional);
    EXPECT_TRUE(overshoot);

    for (const BccFloatGrid& out : {resampleToBcc(*in), resampleToBcc(*in, [] {
                                        ResampleOptions o;
                                        o.integerValues = IntegerValues::Yes;
                                        return o;
                                    }())}) {
        bool between = false;
        out.foreachActiveSample([&](const Sample&, float v) {
            ASSERT_EQ(v, std::round(v));
            ASSERT_GE(v, 0.0f);
            ASSERT_LE(v, 255.0f);
            between = between || (v > 0.0f && v < 255.0f);
        });
        EXPECT_TRUE(between);
        // Back to Cartesian: integers in range as well.
        const auto back = resampleToCartesian(out);
        for (auto it = back->cbeginValueOn(); it; ++it) {
            ASSERT_EQ(*it, std::round(*it));
            ASSERT_GE(*it, 0.0f);
            ASSERT_LE(*it, 255.0f);
        }
    }
    // The paper's data: 8-bit Marschner–Lobb 40³ → 28×28×56 integers.
    const BccFloatGrid ml = resampleToBcc(*createCartesianMarschnerLobb(40, true));
    EXPECT_EQ(ml.activeSampleCount(), 28u * 28u * 56u);
    ml.foreachActiveSample([&](const Sample&, float v) { ASSERT_EQ(v, std::round(v)); });
}

TEST(ResampleValues, NonIntegerInputIsNotRounded)
{
    auto in = sampleCartesian(smooth, CoordBBox(Coord(0), Coord(15)), 1.0);
    bool fractional = false;
    resampleToBcc(*in).foreachActiveSample(
        [&](const Sample&, float v) { fractional = fractional || v != std::round(v); });
    EXPECT_TRUE(fractional);
}

// ---------------------------------------------------------------------------------------------
// Sparsity

TEST(ResampleSparse, NarrowBandInputGivesANarrowBandOutput)
{
    const float radius = 80.0f;
    auto sphere = createCartesianLevelSetSphere(radius, openvdb::Vec3f(0.0f), 1.0f, 3.0f);
    const CoordBBox inBox = sphere->evalActiveVoxelBoundingBox();
    for (ResampleFilter f :
        {ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser}) {
        const BccFloatGrid out = resampleToBcc(*sphere, withFilter(f));
        EXPECT_EQ(out.primary().getGridClass(), openvdb::GRID_LEVEL_SET);
        EXPECT_EQ(out.background(), sphere->background());
        // Expected: the input's band (half-width 3) widened on both sides by the kernel's
        // support, a box of half-width R per axis, so by R (along the axes) to R√3 (along the
        // diagonals), at the BCC density of 1/√2 samples per voxel volume.
        const double R =
            f == ResampleFilter::Kaiser ? 3.0 : (f == ResampleFilter::Linear ? 1.0 : 0.5);
        const double count = double(out.activeSampleCount());
        const double lo = shellVolume(radius, 3.0 + R) / kSqrt2;
        const double hi = shellVolume(radius, 3.0 + std::sqrt(3.0) * R) / kSqrt2;
        const double cube = double(inBox.volume()) / kSqrt2;
        std::printf("[ sparse   ] Cartesian->BCC %-8s active %.0f, widened shell %.0f to %.0f, "
                    "bounding cube %.0f\n",
            filterName(f), count, lo, hi, cube);
        EXPECT_GT(count, 0.7 * lo) << filterName(f);
        EXPECT_LT(count, hi) << filterName(f);
        EXPECT_LT(count, 0.25 * cube) << filterName(f);
        // Inside reads negative, outside positive, when probed.
        EXPECT_LT(out.getValue(Lattice::Primary, Coord(0)), 0.0f);
        EXPECT_LT(out.getValue(Lattice::Secondary, Coord(30, -20, 10)), 0.0f);
        EXPECT_GT(out.getValue(Lattice::Secondary, Coord(70, 0, 0)), 0.0f);
        EXPECT_GT(out.getValue(Lattice::Primary, Coord(1000, 0, 0)), 0.0f);
        // Values near the zero crossing are distances (the input is a distance field); nearest
        // is off by up to half a voxel diagonal.
        const double tol = f == ResampleFilter::Nearest ? 0.9 : 0.05;
        out.foreachActiveSample([&](const Sample& s, float v) {
            const double d = out.worldPosition(s).length() - radius;
            if (std::abs(d) < 1.0) {
                ASSERT_NEAR(v, d, tol) << filterName(f);
            }
        });
    }
}

TEST(ResampleSparse, ActiveOutputsAreExactlyThoseWhoseSupportTouchesActiveInput)
{
    // A few scattered active voxels in an otherwise empty grid.
    auto in = openvdb::FloatGrid::create(0.0f);
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> u(-40, 40);
    std::vector<Coord> voxels;
    for (int i = 0; i < 25; ++i) {
        voxels.emplace_back(u(rng), u(rng), u(rng));
        in->tree().setValue(voxels.back(), 1.0f);
    }
    for (ResampleFilter f :
        {ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser}) {
        ResampleOptions o = withFilter(f);
        o.clipToBox = false;
        const BccFloatGrid out = resampleToBcc(*in, o);
        // Brute force over a box around the data: active ⇔ some active voxel has |u − n| < R
        // on every axis (nearest: is the nearest voxel).
        for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
            const double s = l == Lattice::Primary ? 0.0 : 0.5;
            for (int i = -34; i <= 34; ++i) {
                for (int j = -34; j <= 34; ++j) {
                    for (int k = -34; k <= 34; ++k) {
                        const Vec3d p((i + s) * kSqrt2, (j + s) * kSqrt2, (k + s) * kSqrt2);
                        bool touches = false;
                        const Coord nearest(int(std::floor(p.x() + 0.5)),
                            int(std::floor(p.y() + 0.5)), int(std::floor(p.z() + 0.5)));
                        const double R = f == ResampleFilter::Kaiser ? 3.0 : 1.0;
                        for (const Coord& v : voxels) {
                            const Vec3d d = p - v.asVec3d();
                            touches =
                                touches || (f == ResampleFilter::Nearest
                                                   ? nearest == v
                                                   : std::abs(d.x()) < R && std::abs(d.y()) < R &&
                                                         std::abs(d.z()) < R);
                        }
                        ASSERT_EQ(out.isActive(Sample{l, Coord(i, j, k)}), touches)
                            << filterName(f) << " " << latticeName(l) << Coord(i, j, k);
                    }
                }
            }
        }
        // The same input clipped to its box is a subset.
        const BccFloatGrid clipped = resampleToBcc(*in, withFilter(f));
        EXPECT_LE(clipped.activeSampleCount(), out.activeSampleCount());
    }
}

TEST(ResampleSparse, BccNarrowBandGivesACartesianNarrowBand)
{
    const double radius = 80.0, T = kSqrt2, band = 3.0 * T; // h = 1 on the Cartesian side
    const BccFloatGrid sphere = createBccLevelSetSphere(radius, Vec3d(0.0), T, 3.0);
    for (ResampleFilter f :
        {ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser}) {
        const auto out = resampleToCartesian(sphere, withFilter(f));
        EXPECT_EQ(out->getGridClass(), openvdb::GRID_LEVEL_SET);
        // As above; linear and nearest read within one spacing T of the point.
        const double R = f == ResampleFilter::Kaiser ? 3.0 * T : 0.5 * T;
        const double count = double(out->activeVoxelCount());
        const double lo = shellVolume(radius, band + R);
        const double hi = shellVolume(radius, band + std::sqrt(3.0) * R);
        const double cube = std::pow(2.0 * (radius + band), 3);
        std::printf("[ sparse   ] BCC->Cartesian %-8s active %.0f, widened shell %.0f to %.0f, "
                    "bounding cube %.0f\n",
            filterName(f), count, lo, hi, cube);
        EXPECT_GT(count, 0.7 * lo) << filterName(f);
        EXPECT_LT(count, hi) << filterName(f);
        EXPECT_LT(count, 0.35 * cube) << filterName(f);
        EXPECT_LT(out->tree().getValue(Coord(0)), 0.0f);
        EXPECT_LT(out->tree().getValue(Coord(40, 30, -20)), 0.0f);
        EXPECT_GT(out->tree().getValue(Coord(100, 0, 0)), 0.0f);
        const double tol = f == ResampleFilter::Nearest ? 1.0 : 0.05;
        for (auto it = out->cbeginValueOn(); it; ++it) {
            const double d = out->indexToWorld(it.getCoord()).length() - radius;
            if (std::abs(d) < 1.0) {
                ASSERT_NEAR(*it, d, tol) << filterName(f);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Reconstruction details

TEST(ResampleLinear, BccToCartesianInterpolatesOnTheContainingDelaunayTetrahedron)
{
    // Random values on a BCC block; each output voxel must equal barycentric interpolation on
    // the tetrahedron of docs/cell-geometry.md ({p, p+e_a, q_m, q_m+1}) that contains it, found
    // by brute force over all tetrahedra near the point.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const BccBox box{CoordBBox(Coord(-2), Coord(12)), CoordBBox(Coord(-3), Coord(12))};
    BccFloatGrid bcc(1.0);
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        const CoordBBox& b = l == Lattice::Primary ? box.primary : box.secondary;
        for (auto c = b.begin(); c; ++c)
            bcc.setValue(l, *c, float(u(rng)));
    }
    ResampleOptions o = withFilter(ResampleFilter::Linear);
    o.cartesianBox = CoordBBox(Coord(0), Coord(14)); // x = j/√2 ∈ [0, 9.9]: well inside
    const auto out = resampleToCartesian(bcc, o);
    ASSERT_EQ(out->activeVoxelCount(), 15u * 15u * 15u);
    int checked = 0;
    for (auto it = out->cbeginValueOn(); it; ++it) {
        const Vec3d x = it.getCoord().asVec3d() / kSqrt2; // primary index space (T = 1)
        const Coord f(int(std::floor(x.x())), int(std::floor(x.y())), int(std::floor(x.z())));
        bool found = false;
        double expected = 0.0;
        for (auto pc = CoordBBox(f - Coord(1), f + Coord(1)).begin(); pc && !found; ++pc) {
            const Coord p = *pc;
            for (int a = 0; a < 3 && !found; ++a) {
                const int b = (a + 1) % 3, c = (a + 2) % 3;
                Coord eb(0), ec(0), ea(0);
                ea[a] = 1;
                eb[b] = 1;
                ec[c] = 1;
                const Coord q[4] = {p, p - eb, p - eb - ec, p - ec};
                for (int m = 0; m < 4 && !found; ++m) {
                    const Vec3d v0 = p.asVec3d(), v1 = (p + ea).asVec3d();
                    const Vec3d v2 = q[m].asVec3d() + Vec3d(0.5),
                                v3 = q[(m + 1) % 4].asVec3d() + Vec3d(0.5);
                    const openvdb::math::Mat3d M(v1 - v0, v2 - v0, v3 - v0); // rows
                    const Vec3d l = M.transpose().inverse() * (x - v0);
                    const double l0 = 1.0 - l[0] - l[1] - l[2];
                    if (l0 < -1e-9 || l[0] < -1e-9 || l[1] < -1e-9 || l[2] < -1e-9) continue;
                    found = true;
                    expected = l0 * bcc.getValue(Lattice::Primary, p) +
                               l[0] * bcc.getValue(Lattice::Primary, p + ea) +
                               l[1] * bcc.getValue(Lattice::Secondary, q[m]) +
                               l[2] * bcc.getValue(Lattice::Secondary, q[(m + 1) % 4]);
                }
            }
        }
        ASSERT_TRUE(found) << it.getCoord();
        ASSERT_NEAR(*it, expected, 1e-5) << it.getCoord();
        ++checked;
    }
    EXPECT_EQ(checked, 15 * 15 * 15);
}

TEST(ResampleSparse, ActiveTilesResampleLikeTheirVoxels)
{
    // The same data held as active tiles plus a few leaves, and fully voxelised.
    auto tiled = openvdb::FloatGrid::create(0.0f);
    tiled->tree().fill(CoordBBox(Coord(-16), Coord(47)), 3.0f, true);
    for (const Coord& c : {Coord(5, 6, 7), Coord(20, -3, 33), Coord(47, 47, 47)}) {
        tiled->tree().setValue(c, 10.0f);
    }
    auto voxels = tiled->deepCopy();
    voxels->tree().voxelizeActiveTiles();
    ASSERT_GT(tiled->tree().activeTileCount(), 0u);
    ASSERT_EQ(voxels->tree().activeTileCount(), 0u);
    for (ResampleFilter f :
        {ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser}) {
        const BccFloatGrid a = resampleToBcc(*tiled, withFilter(f));
        const BccFloatGrid b = resampleToBcc(*voxels, withFilter(f));
        ASSERT_EQ(a.activeSampleCount(), b.activeSampleCount()) << filterName(f);
        b.foreachActiveSample([&](const Sample& s, float v) {
            ASSERT_TRUE(a.isActive(s));
            ASSERT_EQ(a.getValue(s), v) << filterName(f);
        });
    }
}

// The BCC lattice's own gradient (bccGradient: 4/3·G₈ + 1/3·G₆ − 2/3·G₁₂ at each sample, blended
// on the Delaunay tetrahedra; docs/gradients.md) and the point location it rests on
// (containingTetrahedron).
#include <bccvdb/analysis/MeshError.h>
#include <bccvdb/core/DelaunayTetrahedron.h>
#include <bccvdb/core/Gradient.h>
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

using namespace bccvdb;
using openvdb::Vec3d;

TEST(DelaunayTetrahedron, WeightsAreBarycentricAndTheVerticesAreNeighbours)
{
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> u(-5.0, 5.0);
    for (int n = 0; n < 20000; ++n) {
        const Vec3d x(u(rng), u(rng), u(rng));
        const DelaunayTetrahedron t = containingTetrahedron(x);
        Vec3d p(0.0);
        double sum = 0.0;
        int primaries = 0;
        for (int k = 0; k < 4; ++k) {
            EXPECT_GE(t.weights[size_t(k)], -1e-12) << x;
            sum += t.weights[size_t(k)];
            p += t.weights[size_t(k)] * t.vertices[size_t(k)].indexPosition();
            primaries += t.vertices[size_t(k)].lattice == Lattice::Primary ? 1 : 0;
        }
        EXPECT_NEAR(sum, 1.0, 1e-12);
        EXPECT_TRUE(p.eq(x, 1e-9)) << x << " rebuilt as " << p;
        EXPECT_EQ(primaries, 2);
        // Edges of a Delaunay tetrahedron: T between same-lattice vertices, √3/2·T across.
        for (int i = 0; i < 4; ++i) {
            for (int j = i + 1; j < 4; ++j) {
                const Sample& a = t.vertices[size_t(i)];
                const Sample& b = t.vertices[size_t(j)];
                const double d = (a.indexPosition() - b.indexPosition()).length();
                EXPECT_NEAR(d, a.lattice == b.lattice ? 1.0 : std::sqrt(0.75), 1e-12);
            }
        }
    }
}

TEST(BccGradient, ExactOnQuadraticFields)
{
    // Every stencil is exact for quadratics at every sample, and the linear blend of a linear
    // gradient is exact in between.
    auto f = [](const Vec3d& p) {
        return 0.3 * p.x() * p.x() - 0.2 * p.y() * p.y() + 0.1 * p.z() * p.z() + 0.4 * p.x() * p.y() -
               0.25 * p.y() * p.z() + p.x() - 2.0 * p.z();
    };
    auto grad = [](const Vec3d& p) {
        return Vec3d(0.6 * p.x() + 0.4 * p.y() + 1.0, -0.4 * p.y() + 0.4 * p.x() - 0.25 * p.z(),
            0.2 * p.z() - 0.25 * p.y() - 2.0);
    };
    const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(15));
    const double T = 0.5;
    const BccFloatGrid g = sampleBcc(f, BccBox{box, box}, T, Vec3d(-4.0));
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(-4.0 + 2 * T, -4.0 + 13 * T);
    for (int n = 0; n < 2000; ++n) {
        const Vec3d p(u(rng), u(rng), u(rng));
        const Vec3d got = bccGradient(g, p), want = grad(p);
        EXPECT_TRUE(got.eq(want, 2e-4)) << p << ": " << got << " against " << want;
    }
}

TEST(BccGradient, ExactOnCubicFieldsAtTheSamples)
{
    // The weights cancel the T² error terms of the three stencils (f_xxx and f_xyy + f_xzz), so
    // a cubic's gradient is exact at every sample, on both lattices. Each stencil alone is not:
    // the test fails for G₈ alone (error T²/24·(f_xxx + 3 f_xyy + 3 f_xzz)).
    auto f = [](const Vec3d& p) {
        const double x = p.x(), y = p.y(), z = p.z();
        return 0.05 * x * x * x - 0.04 * y * y * y + 0.03 * z * z * z + 0.06 * x * y * y - 0.05 * x * z * z +
               0.07 * y * x * x + 0.02 * z * y * y - 0.03 * x * y * z + 0.2 * x * x - y;
    };
    auto grad = [](const Vec3d& p) {
        const double x = p.x(), y = p.y(), z = p.z();
        return Vec3d(0.15 * x * x + 0.06 * y * y - 0.05 * z * z + 0.14 * x * y - 0.03 * y * z + 0.4 * x,
            -0.12 * y * y + 0.12 * x * y + 0.07 * x * x + 0.04 * z * y - 0.03 * x * z - 1.0,
            0.09 * z * z - 0.10 * x * z + 0.02 * y * y - 0.03 * x * y);
    };
    const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(15));
    const double T = 0.5;
    // Double samples: the check is of the stencil's algebra, not of float rounding.
    const BccFloatGrid g = sampleBcc(f, BccBox{box, box}, T, Vec3d(-4.0));
    for (int i = 3; i <= 12; i += 3) {
        for (int j = 3; j <= 12; j += 3) {
            for (int k = 3; k <= 12; k += 3) {
                for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
                    const Vec3d p = g.worldPosition(l, openvdb::Coord(i, j, k));
                    const Vec3d got = bccGradient(g, p), want = grad(p);
                    EXPECT_TRUE(got.eq(want, 2e-3 * (1.0 + want.length()))) << p << ": " << got << " against " << want;
                }
            }
        }
    }
}

TEST(BccGradient, NormalsOnMarschnerLobbBeatCartesianCentralDifferences)
{
    // 45×45×90, the paper's BCC density for a 64³ Cartesian grid, at ρ = 0.5 (issue 15's
    // comparison): mmh's BCC gradient normals against mc's central-difference normals on 64³.
    // The first BCC estimator (central differences on each cubic sub-lattice, spanning 2T)
    // measured 25.7° here, the 8 nearest neighbours alone 10.4°, mc 8.4°.
    AnalyticSurface s = marschnerLobbSurface(0.5);
    const BccFloatGrid g = createBccMarschnerLobb(45);
    const openvdb::FloatGrid::Ptr c = createCartesianMarschnerLobb(64);
    const double margin = 2.0 * c->voxelSize().x(); // caps close the sampled surface at the box
    s.domain = openvdb::BBoxd(s.domain.min() + Vec3d(margin), s.domain.max() - Vec3d(margin));
    const PolygonMesh bccMesh = extractIsosurface(g, 0.5, Method::MMH);
    const PolygonMesh cartMesh = marchingCubes(*c, 0.5);
    const ErrorStats bcc = vertexNormalError(bccMesh, gradientNormals(g, bccMesh), s);
    const ErrorStats cart = vertexNormalError(cartMesh, gradientNormals(*c, cartMesh), s);
    EXPECT_LT(bcc.mean, cart.mean);
    EXPECT_LT(bcc.mean, 8.0);
    EXPECT_LT(bcc.p95, cart.p95);
}

TEST(BccGradient, NormalsOnASphereAreWithinADegree)
{
    // A smooth level set: the normals' error falls with the spacing (T = 1, radius 12 T).
    const BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(12.0, Vec3d(0.3, -0.2, 0.1), 1.0, 3.0);
    for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
        ExtractionOptions options;
        options.gradientNormals = true;
        const ExtractionResult r = extractIsosurface(g, 0.0, m, options);
        ASSERT_EQ(r.normals.size(), r.mesh.points.size());
        const ErrorStats e = vertexNormalError(r.mesh, r.normals, sphereSurface(Vec3d(0.3, -0.2, 0.1), 12.0));
        EXPECT_LT(e.mean, 1.0) << methodName(m);
        EXPECT_LT(e.max, 5.0) << methodName(m);
    }
}

TEST(BccGradient, ExtractionReturnsTheSameNormalsAsGradientNormals)
{
    const BccFloatGrid g = createBccMarschnerLobb(21);
    ExtractionOptions options;
    options.gradientNormals = true;
    options.threads = 2;
    const ExtractionResult r = extractIsosurface(g, 0.5, Method::MMO, options);
    EXPECT_EQ(r.normals, gradientNormals(g, r.mesh));
    EXPECT_TRUE(extractIsosurface(g, 0.5, Method::MMO, ExtractionOptions()).normals.empty());
    const openvdb::FloatGrid::Ptr c = createCartesianMarschnerLobb(24);
    const ExtractionResult m = marchingCubes(*c, 0.5, options);
    EXPECT_EQ(m.normals, gradientNormals(*c, m.mesh));
}

TEST(BccGradient, NormalsAreEachPointsGradientBitForBit)
{
    // gradientNormals() reuses the samples' gradients across points (Gradient.cc); each normal
    // must still be exactly the normalised bccGradient() at its point, computed on its own.
    // Points in a shuffled order (the reuse is then rare) and in the mesh's (frequent), a
    // sphere through samples (points on samples, where tetrahedron weights vanish) and off them,
    // float and double.
    auto expectEach = [](const auto& g, double iso, const char* what) {
        for (Method m : {Method::MT, Method::MMH}) {
            PolygonMesh mesh = extractIsosurface(g, iso, m, ExtractionOptions()).mesh;
            ASSERT_GT(mesh.points.size(), 1000u) << what;
            for (bool shuffled : {false, true}) {
                if (shuffled) std::shuffle(mesh.points.begin(), mesh.points.end(), std::mt19937(5));
                const std::vector<openvdb::Vec3s> normals = gradientNormals(g, mesh);
                ASSERT_EQ(normals.size(), mesh.points.size());
                size_t differ = 0;
                for (size_t i = 0; i < mesh.points.size(); ++i) {
                    const openvdb::Vec3s& p = mesh.points[i];
                    const Vec3d v = bccGradient(g, Vec3d(p.x(), p.y(), p.z()));
                    const double len = v.length();
                    const Vec3d u = len > 0.0 ? v / len : Vec3d(0.0);
                    differ += normals[i] == openvdb::Vec3s(float(u.x()), float(u.y()), float(u.z())) ? 0 : 1;
                }
                EXPECT_EQ(differ, 0u) << what << " " << methodName(m) << (shuffled ? " shuffled" : "");
            }
        }
    };
    expectEach(createBccLevelSetSphere<openvdb::FloatTree>(18.0, Vec3d(0.0), 1.0, 3.0), 0.0, "on samples");
    expectEach(createBccLevelSetSphere<openvdb::DoubleTree>(20.3, Vec3d(0.3, -0.2, 0.1), 1.0, 3.0), 0.0, "double");
    expectEach(createBccMarschnerLobb(21), 0.5, "Marschner-Lobb");
}

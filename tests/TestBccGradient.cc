// The BCC lattice's own gradient (bccGradient: the 8 nearest neighbours of each sample, blended
// on the Delaunay tetrahedra) and the point location it rests on (containingTetrahedron).
#include <bccvdb/analysis/MeshError.h>
#include <bccvdb/core/DelaunayTetrahedron.h>
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>

#include <gtest/gtest.h>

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
    // The symmetric 8-neighbour stencil is exact for quadratics at every sample, and the linear
    // blend of a linear gradient is exact in between.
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

TEST(BccGradient, NormalsOnMarschnerLobbAreWithin12Degrees)
{
    // 45×45×90, the paper's BCC density for a 64³ Cartesian grid; mmh at ρ = 0.5. The old
    // estimator (central differences on each cubic sub-lattice, spanning 2T) measured 25.7° here.
    const BccFloatGrid g = createBccMarschnerLobb(45);
    const PolygonMesh mesh = extractIsosurface(g, 0.5, Method::MMH);
    AnalyticSurface s = marschnerLobbSurface(0.5);
    const double margin = 2.0 * g.spacing(); // caps close the sampled surface at the box
    s.domain = openvdb::BBoxd(s.domain.min() + Vec3d(margin), s.domain.max() - Vec3d(margin));
    const ErrorStats e = vertexNormalError(mesh, gradientNormals(g, mesh), s);
    EXPECT_LT(e.mean, 12.0);
    EXPECT_LT(e.p95, 30.0);
}

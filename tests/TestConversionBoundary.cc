// TestConversionBoundary.cc: resampled volumes whose data meets every face of the box, on odd
// and even extents, for every filter and both directions: no data-like value is left in an
// inactive voxel, and the meshes are closed, with the topology of brute-force meshers run on a
// copy that holds only the active samples (so every other vertex reads the background).
#include <bccvdb/extract/Extract.h>
#include <bccvdb/analysis/MeshTopology.h>
#include <bccvdb/resample/Resample.h>
#include <bccvdb/extract/Sweep.h>
#include <bccvdb/core/Synthetic.h>

#include "ReferenceMeshers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

using namespace bccvdb;
using namespace bccvdb::testref;
using openvdb::Coord;
using openvdb::CoordBBox;
using openvdb::Vec3d;

namespace {

constexpr double kIso = 80.5;

/// 8-bit values falling by 20 per @a spacing of distance from the box centre @a c: the
/// isosurface is a sphere of radius about 6 spacings, which the extents below (10 to 12 samples)
/// cut on all six faces while keeping the corners outside.
ScalarFunction blob(const Vec3d& c, double spacing)
{
    return [c, spacing](const Vec3d& p) {
        return std::round(std::max(0.0, std::min(255.0, 200.0 - 20.0 * (p - c).length() / spacing)));
    };
}

/// Inactive values (in leaves and tiles) that differ from the background.
template <typename TreeT> std::uint64_t dataInInactiveVoxels(const TreeT& tree)
{
    std::uint64_t bad = 0;
    for (auto it = tree.cbeginValueOff(); it; ++it) {
        if (*it != tree.background()) ++bad;
    }
    return bad;
}

/// A grid with the active voxels of @a g only: every other voxel reads the background.
openvdb::FloatGrid::Ptr activeOnly(const openvdb::FloatGrid& g)
{
    auto out = openvdb::FloatGrid::create(g.background());
    out->setTransform(g.transform().copy());
    auto acc = out->getAccessor();
    for (auto it = g.cbeginValueOn(); it; ++it) acc.setValue(it.getCoord(), *it);
    return out;
}

BccFloatGrid activeOnly(const BccFloatGrid& g)
{
    BccFloatGrid out(activeOnly(g.primary()), activeOnly(g.secondary()));
    return out;
}

void expectSameTopology(const PolygonMesh& mesh, const PolygonMesh& reference, const std::string& what)
{
    const MeshTopology t = analyseMeshTopology(mesh), r = analyseMeshTopology(reference);
    EXPECT_GT(t.faces, 0u) << what;
    EXPECT_TRUE(t.closedManifold()) << what << ": " << t.boundaryEdges << " boundary edges";
    EXPECT_TRUE(r.closedManifold()) << what << " (reference)";
    EXPECT_EQ(t.eulerCharacteristic, r.eulerCharacteristic) << what;
    EXPECT_EQ(t.components, r.components) << what;
}

struct Extent {
    int x, y, z;
};
const Extent kExtents[] = {{11, 10, 12}, {12, 11, 10}};
const ResampleFilter kFilters[] = {ResampleFilter::Nearest, ResampleFilter::Linear, ResampleFilter::Kaiser};
const char* filterText(ResampleFilter f)
{
    return f == ResampleFilter::Nearest ? "nearest" : (f == ResampleFilter::Linear ? "linear" : "kaiser");
}

} // namespace

TEST(ConversionBoundary, CartesianToBccLeavesTheBackgroundInInactiveVoxelsAndClosedSurfaces)
{
    for (const Extent& e : kExtents) {
        const CoordBBox box(Coord(0), Coord(e.x - 1, e.y - 1, e.z - 1));
        const auto cart = sampleCartesian(blob(Vec3d(e.x - 1, e.y - 1, e.z - 1) * 0.5, 1.0), box, 1.0);
        for (ResampleFilter f : kFilters) {
            std::ostringstream what;
            what << e.x << "x" << e.y << "x" << e.z << " " << filterText(f);
            ResampleOptions opt;
            opt.filter = f;
            const BccFloatGrid bcc = resampleToBcc(*cart, opt);
            EXPECT_EQ(dataInInactiveVoxels(bcc.primary().tree()), 0u) << what.str() << " primary";
            EXPECT_EQ(dataInInactiveVoxels(bcc.secondary().tree()), 0u) << what.str() << " secondary";
            // The surface meets all six faces of the sampled box.
            const auto [lo, hi] = bcc.valueRange();
            ASSERT_LT(lo, kIso);
            ASSERT_GT(hi, kIso);
            const BccFloatGrid clean = activeOnly(bcc);
            const CoordBBox anchors(Coord(-2), Coord(std::max({e.x, e.y, e.z}) + 2));
            const PolygonMesh reference = referenceMarchingTetrahedra(clean, kIso, anchors, CellRule::AnyActive);
            for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
                expectSameTopology(extractIsosurface(bcc, kIso, m), reference,
                    what.str() + " " + methodName(m));
            }
        }
    }
}

TEST(ConversionBoundary, BccToCartesianLeavesTheBackgroundInInactiveVoxelsAndClosedSurfaces)
{
    for (const Extent& e : kExtents) {
        // A BCC box of the extent's primary samples, the secondary ones within it.
        const CoordBBox pbox(Coord(0), Coord(e.x - 1, e.y - 1, e.z - 1));
        const CoordBBox sbox(Coord(0), Coord(e.x - 2, e.y - 2, e.z - 2));
        const double T = std::sqrt(2.0);
        const BccFloatGrid bcc = sampleBcc(blob(Vec3d(e.x - 1, e.y - 1, e.z - 1) * (0.5 * T), T), BccBox{pbox, sbox}, T);
        for (ResampleFilter f : kFilters) {
            std::ostringstream what;
            what << e.x << "x" << e.y << "x" << e.z << " " << filterText(f);
            ResampleOptions opt;
            opt.filter = f;
            const auto cart = resampleToCartesian(bcc, opt);
            EXPECT_EQ(dataInInactiveVoxels(cart->tree()), 0u) << what.str();
            const auto clean = activeOnly(*cart);
            const CoordBBox active = cart->evalActiveVoxelBoundingBox();
            const CoordBBox anchors(active.min() - Coord(2), active.max() + Coord(2));
            expectSameTopology(marchingCubes(*cart, kIso),
                referenceMarchingCubes(*clean, kIso, anchors, CellRule::AnyActive), what.str() + " mc");
        }
    }
}

TEST(ConversionBoundary, DoubleGridsResampleMeshAndSweepWithTheFloatCounts)
{
    // 8-bit values are exact in both types: every count must agree.
    const Extent e = kExtents[0];
    const CoordBBox box(Coord(0), Coord(e.x - 1, e.y - 1, e.z - 1));
    const ScalarFunction f = blob(Vec3d(e.x - 1, e.y - 1, e.z - 1) * 0.5, 1.0);
    const auto cartF = sampleCartesian(f, box, 1.0);
    auto cartD = openvdb::DoubleGrid::create(0.0);
    cartD->setTransform(cartF->transform().copy());
    for (auto it = cartF->cbeginValueOn(); it; ++it) cartD->tree().setValue(it.getCoord(), double(*it));
    const BccFloatGrid bccF = resampleToBcc(*cartF);
    const BccDoubleGrid bccD = resampleToBcc(*cartD);
    EXPECT_EQ(bccD.activeSampleCount(), bccF.activeSampleCount());
    for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
        const PolygonMesh a = extractIsosurface(bccF, kIso, m), b = extractIsosurface(bccD, kIso, m);
        EXPECT_EQ(a.triangles.size(), b.triangles.size()) << methodName(m);
        EXPECT_EQ(a.points.size(), b.points.size()) << methodName(m);
        EXPECT_GT(b.triangles.size(), 0u);
        const SweepCounts sf = sweepIsovalues(bccF, m, {40.5, kIso, 150.5});
        const SweepCounts sd = sweepIsovalues(bccD, m, {40.5, kIso, 150.5});
        EXPECT_EQ(sf.triangles, sd.triangles) << methodName(m);
        EXPECT_EQ(sd.triangles[1], b.triangles.size()) << methodName(m);
    }
    EXPECT_EQ(marchingCubes(*cartF, kIso).triangles.size(), marchingCubes(*cartD, kIso).triangles.size());
    EXPECT_EQ(sweepIsovaluesCartesian(*cartF, {kIso}).triangles, sweepIsovaluesCartesian(*cartD, {kIso}).triangles);
    const auto backF = resampleToCartesian(bccF);
    const auto backD = resampleToCartesian(bccD);
    EXPECT_EQ(backF->activeVoxelCount(), backD->activeVoxelCount());
}

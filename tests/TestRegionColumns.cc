// TestRegionColumns.cc: stretches of a mesh between cut planes (RegionColumns.h) and the slab
// partition by leaves (SlabPartition.h), the two halves of the MPI tool's work that need no MPI
// (issue 14, part 3). Stretches made on their own from only the slabs around them, put one
// after the other with their corners resolved by key, are the whole extraction's mesh, weld and
// snapping included; the partition's largest part is the least a brute force finds.
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/extract/Region.h>
#include <bccvdb/extract/RegionColumns.h>
#include <bccvdb/outofcore/SlabPartition.h>

#include "RegionTestVolumes.h"
#include "TestUtil.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

using namespace bccvdb;
using bccvdb::testutil::bccMethods;
using openvdb::Coord;
using openvdb::CoordBBox;

namespace {

/// Slabs of 8 anchors on the block grid that tile @a domain along x and span it along y and z.
std::vector<CoordBBox> blockSlabs(const CoordBBox& domain)
{
    CoordBBox d = domain;
    d.min().setX(d.min().x() & ~7);
    return partitionRegion(d, Coord(8, d.dim().y(), d.dim().z()));
}

/// The slabs of @a all whose anchors meet [x0, x1].
std::vector<RegionMesh> slabsMeeting(const std::vector<RegionMesh>& all, std::int64_t x0, std::int64_t x1)
{
    std::vector<RegionMesh> out;
    for (const RegionMesh& s : all) {
        if (s.region.max().x() >= x0 && s.region.min().x() <= x1) out.push_back(s);
    }
    return out;
}

/// Cut the mesh at @a cuts (block planes between the domain's first and last), make each
/// stretch from only the slabs within one block of it, and expect the stretches, concatenated,
/// to be the whole extraction's mesh.
template <typename TreeT>
void expectStretchesAreTheWhole(const BccGrid<TreeT>& g, double iso, Method m, const ExtractionOptions& o,
    const std::vector<std::int64_t>& cuts, const std::string& what)
{
    ExtractionOptions counting = o;
    counting.countVisitedCells = true;
    const ExtractionResult whole = extractIsosurface(g, iso, m, counting);
    const CoordBBox domain = regionDomain(g, m);
    std::vector<RegionMesh> slabs;
    for (const CoordBBox& b : blockSlabs(domain)) slabs.push_back(extractRegion(g, b, iso, m, counting));
    std::vector<std::int64_t> planes = {std::int64_t(slabs.front().region.min().x()) >> 3};
    planes.insert(planes.end(), cuts.begin(), cuts.end());
    planes.push_back((std::int64_t(slabs.back().region.max().x()) >> 3) + 1);

    std::vector<MeshColumns> parts;
    for (size_t i = 0; i + 1 < planes.size(); ++i) {
        parts.push_back(meshColumns(slabsMeeting(slabs, planes[i] * 8 - 8, planes[i + 1] * 8 + 7), planes[i], planes[i + 1]));
    }
    // Each point lies in its own stretch by stretchOfPointKey(), also among empty stretches
    // (every inner plane twice: stretch i becomes 2i).
    std::vector<std::int64_t> doubled = {planes.front()};
    for (size_t i = 1; i + 1 < planes.size(); ++i) doubled.insert(doubled.end(), {planes[i], planes[i]});
    doubled.push_back(planes.back());
    for (size_t i = 0; i < parts.size(); ++i) {
        for (std::uint64_t key : parts[i].pointKeys) {
            ASSERT_EQ(stretchOfPointKey(planes, key), int(i)) << what;
            ASSERT_EQ(stretchOfPointKey(doubled, key), int(2 * i)) << what;
        }
    }
    // Keys before the first plane, and at or after the last, are in none.
    for (const MeshColumns& p : parts) {
        for (std::uint64_t key : p.pointKeys) {
            ASSERT_EQ(stretchOfPointKey({planes.back(), planes.back() + 1}, key), -1) << what;
            ASSERT_EQ(stretchOfPointKey({planes.front() - 2, planes.front() - 1}, key), -1) << what;
        }
    }
    // Every key to its index in the concatenation, then the triangles by key.
    PolygonMesh mesh;
    ExtractionStats stats;
    std::map<std::uint64_t, openvdb::Index32> index;
    for (const MeshColumns& p : parts) {
        ASSERT_EQ(p.points.size(), p.pointKeys.size()) << what;
        for (size_t i = 0; i < p.points.size(); ++i) {
            EXPECT_TRUE(index.emplace(p.pointKeys[i], openvdb::Index32(mesh.points.size())).second) << what << ": a key twice";
            mesh.points.push_back(p.points[i]);
        }
        stats.points += p.stats.points;
        stats.triangles += p.stats.triangles;
        stats.cellsIntersected += p.stats.cellsIntersected;
        stats.cellsVisited += p.stats.cellsVisited;
        stats.weldedPoints += p.stats.weldedPoints;
        stats.weldedTriangles += p.stats.weldedTriangles;
        stats.pointsKeptApart += p.stats.pointsKeptApart;
    }
    size_t unresolved = 0, first = 0, localForeign = 0;
    for (const MeshColumns& p : parts) {
        size_t f = 0;
        for (const openvdb::Vec3I& t : p.triangles) {
            openvdb::Vec3I tri;
            for (int k = 0; k < 3; ++k) {
                if (t[k] != MeshColumns::kForeignCorner) {
                    EXPECT_LT(t[k], p.points.size()) << what;
                    tri[k] = openvdb::Index32(first + t[k]);
                    continue;
                }
                ASSERT_LT(f, p.foreignKeys.size()) << what;
                const std::uint64_t key = p.foreignKeys[f++];
                // A foreign corner is another stretch's point.
                localForeign += std::binary_search(p.pointKeys.begin(), p.pointKeys.end(), key) ? 1 : 0;
                auto it = index.find(key);
                if (it == index.end()) {
                    ++unresolved;
                    tri[k] = 0;
                } else {
                    tri[k] = it->second;
                }
            }
            mesh.triangles.push_back(tri);
        }
        EXPECT_EQ(f, p.foreignKeys.size()) << what;
        first += p.points.size();
    }
    EXPECT_EQ(localForeign, 0u) << what << ": a corner named by key that is the stretch's own";
    EXPECT_EQ(unresolved, 0u) << what << ": a corner no stretch holds";
    ASSERT_EQ(mesh.points.size(), whole.mesh.points.size()) << what;
    ASSERT_EQ(mesh.triangles.size(), whole.mesh.triangles.size()) << what;
    size_t badPoints = 0, badTriangles = 0;
    for (size_t i = 0; i < mesh.points.size(); ++i) badPoints += mesh.points[i] == whole.mesh.points[i] ? 0 : 1;
    for (size_t i = 0; i < mesh.triangles.size(); ++i) badTriangles += mesh.triangles[i] == whole.mesh.triangles[i] ? 0 : 1;
    EXPECT_EQ(badPoints, 0u) << what;
    EXPECT_EQ(badTriangles, 0u) << what;
    bccvdb::testutil::expectSameMeshStats(stats, whole.stats, what);
}

/// The cut planes of @a g's mesh that the block slabs can judge (24 indices inside its domain).
template <typename TreeT>
std::vector<std::int64_t> cutPlanes(const BccGrid<TreeT>& g, double iso, Method m, const ExtractionOptions& o)
{
    std::vector<RegionMesh> slabs;
    for (const CoordBBox& b : blockSlabs(regionDomain(g, m))) slabs.push_back(extractRegion(g, b, iso, m, o));
    const std::int64_t first = (std::int64_t(slabs.front().region.min().x()) >> 3) + 3;
    const std::int64_t last = (std::int64_t(slabs.back().region.max().x()) - 23) >> 3;
    return regionCutPlanes(slabs, first, last);
}

/// Every other cut plane, and every one.
std::vector<std::vector<std::int64_t>> cutChoices(const std::vector<std::int64_t>& planes)
{
    std::vector<std::int64_t> everyOther;
    for (size_t i = 0; i < planes.size(); i += 2) everyOther.push_back(planes[i]);
    return {planes, everyOther};
}

} // namespace

TEST(RegionColumns, StretchesBetweenCutPlanesAreTheWholeMesh)
{
    // Radius 40.3: no sample on the surface, so every block plane is a cut plane.
    const BccFloatGrid sphere = createBccLevelSetSphere<openvdb::FloatTree>(40.3, openvdb::Vec3d(0.0), 1.0, 3.0);
    for (Method m : bccMethods()) {
        const std::vector<std::int64_t> planes = cutPlanes(sphere, 0.0, m, {});
        EXPECT_GE(planes.size(), 5u) << methodName(m);
        for (const auto& cuts : cutChoices(planes)) {
            expectStretchesAreTheWhole(sphere, 0.0, m, {}, cuts, std::string("sphere 40.3 ") + methodName(m));
        }
    }
}

TEST(RegionColumns, WeldedSamplesAndSaddlesDecideTheCutPlanes)
{
    // Dimples of samples at the isovalue, and random fields with saddles there: the planes near
    // them are not cut planes, and cutting at the others still gives the whole mesh, points kept
    // apart included.
    const BccFloatGrid dimples = testutil::sphereWithDimples(50.3);
    const BccFloatGrid saddles = testutil::longRandomField(7, 200, {{30, 60}, {120, 126}});
    for (Method m : bccMethods()) {
        const std::vector<std::int64_t> dp = cutPlanes(dimples, 0.0, m, {});
        const RegionMesh all = extractRegion(dimples, regionDomain(dimples, m), 0.0, m, {});
        ASSERT_FALSE(all.samplePoints.empty());
        const size_t judged = size_t(((regionDomain(dimples, m).max().x() - 23) >> 3) -
                                     ((regionDomain(dimples, m).min().x() & ~7) >> 3) - 2);
        EXPECT_LT(dp.size(), judged) << methodName(m) << ": the dimples make some planes uncuttable";
        for (const auto& cuts : cutChoices(dp)) {
            expectStretchesAreTheWhole(dimples, 0.0, m, {}, cuts, std::string("dimples ") + methodName(m));
        }
        const std::vector<std::int64_t> sp = cutPlanes(saddles, 0.0, m, {});
        for (std::int64_t p : sp) {
            EXPECT_FALSE(p * 8 >= 30 - 40 - 16 && p * 8 <= 60 - 40 + 16) << "a cut plane beside the saddles at x = " << p * 8;
        }
        expectStretchesAreTheWhole(saddles, 0.0, m, {}, sp, std::string("saddles ") + methodName(m));
    }
}

TEST(RegionColumns, SnappingLeavesNoCutPlaneAndDoubleGridsCutAsFloat)
{
    // Snapping puts records all over the surface: no plane inside can be cut, and the one
    // stretch is the whole mesh.
    const BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(20.3, openvdb::Vec3d(0.0), 1.0, 3.0);
    ExtractionOptions snap;
    snap.snap = 0.3;
    for (Method m : {Method::MT, Method::MMH}) {
        const std::vector<std::int64_t> planes = cutPlanes(g, 0.0, m, snap);
        for (std::int64_t p : planes) EXPECT_GT(std::abs(p * 8), 20 + 16) << "a cut plane through the snapped sphere";
        expectStretchesAreTheWhole(g, 0.0, m, snap, planes, std::string("snapped sphere ") + methodName(m));
    }
    const BccDoubleGrid d = createBccLevelSetSphere<openvdb::DoubleTree>(30.3, openvdb::Vec3d(0.5), 1.0, 3.0);
    expectStretchesAreTheWhole(d, 0.0, Method::MMO, {}, cutPlanes(d, 0.0, Method::MMO, {}), "double sphere mmo");
}

TEST(RegionColumns, CuttingWhereTheWeldWorksIsRefused)
{
    const BccFloatGrid g = testutil::sphereWithDimples(50.3);
    const Method m = Method::MT;
    std::vector<RegionMesh> slabs;
    for (const CoordBBox& b : blockSlabs(regionDomain(g, m))) slabs.push_back(extractRegion(g, b, 0.0, m, {}));
    // x = 0 holds a dimple: the planes within 16 indices are not cut planes, x = -24 is, and a
    // stretch from there to x = 0 is refused when the slabs show it.
    const std::vector<std::int64_t> planes = regionCutPlanes(slabs, -3, 3);
    EXPECT_EQ(planes, (std::vector<std::int64_t>{-3, 3}));
    try {
        meshColumns(slabs, -3, 0);
        FAIL() << "a stretch ending beside welded samples was made";
    } catch (const openvdb::ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("cannot be cut at x = 0"), std::string::npos) << e.what();
    }
    EXPECT_THROW(meshColumns(slabs, 2, 1), openvdb::ValueError);
    // Too few slabs to judge a plane, or to hold the stretch.
    EXPECT_THROW(regionCutPlanes(slabsMeeting(slabs, -8, 7), 0, 0), openvdb::ValueError);
    EXPECT_THROW(meshColumns(slabsMeeting(slabs, 0, 7), -1, 1), openvdb::ValueError);
    // Slabs with a gap.
    std::vector<RegionMesh> gap = slabsMeeting(slabs, -16, 15);
    gap.erase(gap.begin() + 1);
    EXPECT_THROW(meshColumns(gap, -1, 1), openvdb::ValueError);
}

TEST(SlabPartition, TheLargestSlabHoldsTheFewestLeavesAnyCutAllows)
{
    // Four equal columns into two parts; one heavy column leaves a part empty.
    const SlabPartition even = partitionColumns({{0, 10}, {1, 10}, {2, 10}, {3, 10}}, 0, 4, 2);
    EXPECT_EQ(even.begins, (std::vector<std::int64_t>{0, 16, 32}));
    EXPECT_EQ(even.leaves, (std::vector<std::uint64_t>{20, 20}));
    EXPECT_DOUBLE_EQ(even.imbalance(), 1.0);
    const SlabPartition heavy = partitionColumns({{0, 1}, {1, 100}, {2, 1}}, 0, 3, 3);
    EXPECT_EQ(heavy.leaves.size(), 3u);
    EXPECT_EQ(heavy.leaves[0] + heavy.leaves[1] + heavy.leaves[2], 102u);
    EXPECT_EQ(heavy.leaves, (std::vector<std::uint64_t>{1, 100, 1}));
    EXPECT_NEAR(heavy.imbalance(), 100.0 * 3 / 102, 1e-12);
    // More parts than columns: empty parts, every leaf still in one.
    const SlabPartition many = partitionColumns({{-2, 5}, {7, 5}}, -3, 9, 6);
    EXPECT_EQ(many.begins.front(), -24);
    EXPECT_EQ(many.begins.back(), 72);
    EXPECT_EQ(many.leaves[0] + many.leaves[1] + many.leaves[2] + many.leaves[3] + many.leaves[4] + many.leaves[5], 10u);
    EXPECT_THROW(partitionColumns({{0, 1}}, 0, 1, 0), openvdb::ValueError);
    EXPECT_THROW(partitionColumns({{0, 1}}, 1, 1, 2), openvdb::ValueError);

    // Random columns against a brute force: the largest part holds exactly the fewest leaves any
    // cut into that many runs of columns allows (dynamic programming over every plane), the
    // parts hold every leaf once, and the cuts do not go back.
    std::mt19937 rng(3);
    for (int trial = 0; trial < 300; ++trial) {
        const int n = 1 + int(rng() % 40), parts = 1 + int(rng() % 12);
        std::vector<std::pair<int, std::uint64_t>> columns;
        for (int c = 0; c < n; ++c) {
            if (rng() % 4 != 0) columns.emplace_back(c - 10, std::uint64_t(rng() % 50));
        }
        const SlabPartition p = partitionColumns(columns, -10, n - 10, parts);
        ASSERT_EQ(p.begins.size(), size_t(parts) + 1);
        ASSERT_EQ(p.leaves.size(), size_t(parts));
        auto below = [&](std::int64_t plane) {
            std::uint64_t s = 0;
            for (const auto& c : columns) s += c.first < plane ? c.second : 0;
            return s;
        };
        const std::uint64_t total = below(n - 10);
        // best[k][i]: the least largest part over cuts of the columns below plane i into k runs.
        const std::uint64_t kInf = std::numeric_limits<std::uint64_t>::max();
        std::vector<std::vector<std::uint64_t>> best(size_t(parts) + 1, std::vector<std::uint64_t>(size_t(n) + 1, kInf));
        best[0][0] = 0;
        for (int k = 1; k <= parts; ++k) {
            for (int i = 0; i <= n; ++i) {
                for (int j = 0; j <= i; ++j) {
                    if (best[size_t(k) - 1][size_t(j)] == kInf) continue;
                    const std::uint64_t part = below(i - 10) - below(j - 10);
                    best[size_t(k)][size_t(i)] = std::min(best[size_t(k)][size_t(i)], std::max(best[size_t(k) - 1][size_t(j)], part));
                }
            }
        }
        std::uint64_t most = 0, sum = 0;
        for (int r = 0; r < parts; ++r) {
            EXPECT_LE(p.begins[size_t(r)], p.begins[size_t(r) + 1]) << "trial " << trial;
            EXPECT_EQ(p.begins[size_t(r)] % 8, 0);
            EXPECT_EQ(p.leaves[size_t(r)], below(p.begins[size_t(r) + 1] / 8) - below(p.begins[size_t(r)] / 8));
            most = std::max(most, p.leaves[size_t(r)]);
            sum += p.leaves[size_t(r)];
        }
        EXPECT_EQ(p.begins.front(), -80);
        EXPECT_EQ(p.begins.back(), (n - 10) * 8);
        EXPECT_EQ(sum, total) << "trial " << trial;
        EXPECT_EQ(most, best[size_t(parts)][size_t(n)]) << "trial " << trial << ": not the least largest part";
    }
}

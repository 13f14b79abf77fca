// The weld of warped samples' points (src/extract/SampleSnap.h, weldWarpedPoints()) on meshes
// built by hand, where what each point's nearest crossing is can be chosen: which point a group
// keeps, a warped sample with one point, and two warped samples at one position.
#include <extract/SampleSnap.h>

#include <bccvdb/analysis/MeshTopology.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <set>
#include <utility>
#include <vector>

using namespace bccvdb;
using namespace bccvdb::detail;

namespace {

constexpr std::uint32_t kNone = SampleGroups::kNone;

/// A regular octahedron, outward triangles: +x, -x, +y, -y, +z, -z.
PolygonMesh octahedron()
{
    PolygonMesh m;
    m.points = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    return m;
}

/// A regular icosahedron (edge 2), outward triangles.
PolygonMesh icosahedron()
{
    const float g = 0.5f * (1.0f + std::sqrt(5.0f));
    PolygonMesh m;
    for (float s : {-1.0f, 1.0f}) {
        for (float t : {-g, g}) {
            m.points.emplace_back(0.0f, s, t);
            m.points.emplace_back(s, t, 0.0f);
            m.points.emplace_back(t, 0.0f, s);
        }
    }
    auto adjacent = [&](std::uint32_t a, std::uint32_t b) { return std::abs((m.points[a] - m.points[b]).length() - 2.0f) < 1e-3f; };
    for (std::uint32_t a = 0; a < 12; ++a)
        for (std::uint32_t b = a + 1; b < 12; ++b)
            for (std::uint32_t c = b + 1; c < 12; ++c) {
                if (!adjacent(a, b) || !adjacent(b, c) || !adjacent(a, c)) continue;
                const openvdb::Vec3s n = (m.points[b] - m.points[a]).cross(m.points[c] - m.points[a]);
                if (n.dot(m.points[a]) > 0) m.triangles.emplace_back(a, b, c);
                else m.triangles.emplace_back(a, c, b);
            }
    return m;
}

std::uint32_t antipode(const PolygonMesh& m, std::uint32_t a)
{
    for (std::uint32_t p = 0; p < m.points.size(); ++p) {
        if ((m.points[p] + m.points[a]).length() < 1e-5f) return p;
    }
    return kNone;
}

/// Targets for a mesh of @a points points where each (p, q) of @a moves sends point p to the
/// warped sample whose nearest crossing is q, and no other point moves.
WarpTargets warpsTo(size_t points, std::initializer_list<std::pair<std::uint32_t, std::uint32_t>> moves)
{
    WarpTargets t;
    t.nearest.assign(points, kNone);
    for (const auto& m : moves) t.nearest[m.first] = m.second;
    return t;
}

std::set<std::vector<float>> positions(const PolygonMesh& m)
{
    std::set<std::vector<float>> s;
    for (const auto& p : m.points) s.insert({p.x(), p.y(), p.z()});
    return s;
}

} // namespace

TEST(WarpedWeld, AGroupKeepsItsNearestCrossingWhereItIs)
{
    // Points +x and +z go to +y's sample, whose nearest crossing is +y itself: the three merge
    // into +y (not into +x, the lowest), and the octahedron becomes a closed tetrahedron.
    PolygonMesh m = octahedron();
    WarpTargets t;
    t.nearest = {2, kNone, 2, kNone, 2, kNone};
    const SampleWeldStats st = weldWarpedPoints(m, std::move(t));
    EXPECT_EQ(st.mergedPoints, 2u);
    EXPECT_EQ(st.keptApart, 0u);
    ASSERT_EQ(m.points.size(), 4u);
    ASSERT_EQ(m.triangles.size(), 4u);
    EXPECT_EQ(positions(m), (std::set<std::vector<float>>{{-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, -1}}));
    // The merged point keeps its place among the others (the order of the extractor's points).
    EXPECT_EQ(m.points[1], openvdb::Vec3s(0, 1, 0));
    const MeshTopology topo = analyseMeshTopology(m);
    EXPECT_TRUE(topo.closedManifold());
    EXPECT_EQ(topo.eulerCharacteristic, 2);
}

TEST(WarpedWeld, AWarpedSampleWithOnePointIsNoGroup)
{
    // A neighbour c of corner a is a warped sample whose only point is its nearest crossing, a
    // crossing exactly at the sample. Beside it, a and its opposite corner b merge, which pinches
    // the surface, so that merge is undone together with those of the corners around a: had c
    // been made a group of its own, it would have been undone too and moved to its kept-apart
    // place. It is no group, so it stays.
    PolygonMesh m = icosahedron();
    const PolygonMesh before = m;
    const std::uint32_t a = 0, b = antipode(m, a);
    std::uint32_t c = kNone;
    for (std::uint32_t p = 1; p < m.points.size() && c == kNone; ++p) {
        if (std::abs((m.points[p] - m.points[a]).length() - 2.0f) < 1e-3f) c = p;
    }
    ASSERT_NE(c, kNone);
    WarpTargets t = warpsTo(m.points.size(), {{a, a}, {b, a}, {c, c}});
    t.exact = {{c, openvdb::Vec3s(0.25f, 0.25f, 0.25f)}};
    std::sort(t.exact.begin(), t.exact.end(), [](const WarpTargets::Apart& x, const WarpTargets::Apart& y) { return x.point < y.point; });
    SampleWeldTrace trace;
    const SampleWeldStats st = weldWarpedPoints(m, std::move(t), &trace);
    EXPECT_EQ(st.mergedPoints, 0u);
    EXPECT_EQ(st.keptApart, 1u);
    ASSERT_EQ(trace.undone.size(), 1u); // a's merge only
    EXPECT_EQ(trace.undone[0].first, a);
    EXPECT_EQ(m.points, before.points);
    EXPECT_EQ(m.triangles, before.triangles);
}

TEST(WarpedWeld, ANearestCrossingThatWentToAnotherWarpedSampleTakesItsGroupAlong)
{
    // +x goes to the sample whose nearest crossing is +y, and +y itself went to the sample whose
    // nearest crossing is +z (a tie of float distances: the two samples lie at one position).
    // All three become one point, +z: no two points are left at one position.
    PolygonMesh m = octahedron();
    WarpTargets t;
    t.nearest = {2, kNone, 4, kNone, 4, kNone};
    const SampleWeldStats st = weldWarpedPoints(m, std::move(t));
    EXPECT_EQ(st.mergedPoints, 2u);
    ASSERT_EQ(m.points.size(), 4u);
    EXPECT_EQ(positions(m), (std::set<std::vector<float>>{{-1, 0, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}));
    EXPECT_TRUE(analyseMeshTopology(m).closedManifold());
}

TEST(WarpedWeld, AMergeThatWouldPinchTheSurfaceIsUndoneAndItsPointsStay)
{
    // Two opposite corners of an icosahedron share no neighbour: merged, the surface would touch
    // itself at one point (the fan around it two cycles), so the merge is undone and both stay
    // where they were, but for a crossing exactly at its sample, which goes to its kept-apart
    // place.
    PolygonMesh m = icosahedron();
    const PolygonMesh before = m;
    ASSERT_EQ(m.triangles.size(), 20u);
    const std::uint32_t a = 0, b = antipode(m, a);
    WarpTargets t = warpsTo(m.points.size(), {{a, a}, {b, a}});
    t.exact = {{b, openvdb::Vec3s(0.5f, 0.5f, 0.5f)}};
    const SampleWeldStats st = weldWarpedPoints(m, std::move(t));
    EXPECT_EQ(st.mergedPoints, 0u);
    EXPECT_EQ(st.keptApart, 1u);
    EXPECT_EQ(m.triangles, before.triangles);
    ASSERT_EQ(m.points.size(), before.points.size());
    EXPECT_EQ(m.points[a], before.points[a]);
    EXPECT_EQ(m.points[b], openvdb::Vec3s(0.5f, 0.5f, 0.5f));
    for (std::uint32_t p = 0; p < m.points.size(); ++p) {
        if (p != b) {
            EXPECT_EQ(m.points[p], before.points[p]);
        }
    }
}

TEST(WarpedWeld, AMergeAcrossTwoTrianglesDropsThemAsAnOppositePairAndStands)
{
    // Two corners of an icosahedron with two neighbours in common: the two triangles on those
    // neighbours become one pair of opposite orientations, which goes, and the rest is one fan:
    // the merge stands and the surface stays a closed sphere, two triangles and a point fewer
    // than the collapse of an edge would leave.
    PolygonMesh m = icosahedron();
    std::uint32_t b = kNone;
    for (std::uint32_t p = 1; p < m.points.size() && b == kNone; ++p) {
        const float d = (m.points[p] - m.points[0]).length();
        if (d > 2.5f && d < 3.5f) b = p; // at two edges' distance, not opposite
    }
    ASSERT_NE(b, kNone);
    WarpTargets t = warpsTo(m.points.size(), {{0, 0}, {b, 0}});
    const SampleWeldStats st = weldWarpedPoints(m, std::move(t));
    EXPECT_EQ(st.mergedPoints, 1u);
    EXPECT_EQ(st.keptApart, 0u);
    EXPECT_EQ(m.points.size(), 11u);
    EXPECT_EQ(m.triangles.size(), 18u);
    const MeshTopology topo = analyseMeshTopology(m);
    EXPECT_TRUE(topo.closedManifold());
    EXPECT_EQ(topo.eulerCharacteristic, 2);
}

TEST(WarpedWeld, AnOpenFanStaysWhereTheSurfaceHadABoundaryAndNotInside)
{
    // A 3 x 3 grid of points, a square of 8 triangles with a boundary. Merging the middle point
    // into a neighbour on the boundary leaves that point an open fan where the surface was open
    // already: the merge stands, and the square stays one disc. Merging two points far apart
    // inside a larger grid would pinch the surface (the fan around the merged point two cycles):
    // that merge is undone.
    auto grid = [](int n) {
        PolygonMesh m;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) m.points.emplace_back(float(i), float(j), 0.0f);
        for (int j = 0; j + 1 < n; ++j)
            for (int i = 0; i + 1 < n; ++i) {
                const std::uint32_t a = std::uint32_t(j * n + i), b = a + 1, c = a + std::uint32_t(n), d = c + 1;
                m.triangles.emplace_back(a, b, d);
                m.triangles.emplace_back(a, d, c);
            }
        return m;
    };
    {
        PolygonMesh m = grid(3);
        // The middle of the bottom side, and the middle.
        WarpTargets t = warpsTo(9, {{1, 1}, {4, 1}});
        const SampleWeldStats st = weldWarpedPoints(m, std::move(t));
        EXPECT_EQ(st.mergedPoints, 1u);
        EXPECT_EQ(st.keptApart, 0u);
        EXPECT_EQ(m.points.size(), 8u);
        const MeshTopology topo = analyseMeshTopology(m);
        EXPECT_EQ(topo.nonManifoldVertices, 0u);
        EXPECT_EQ(topo.nonManifoldEdges, 0u);
        EXPECT_TRUE(topo.orientationConsistent());
        EXPECT_EQ(topo.components, 1u);
        EXPECT_EQ(topo.eulerCharacteristic, 1); // a disc
    }
    {
        // (1, 1) and (4, 4) of a 6 x 6 grid: no neighbour in common.
        PolygonMesh m = grid(6);
        const PolygonMesh before = m;
        WarpTargets t = warpsTo(36, {{7, 7}, {28, 7}});
        const SampleWeldStats st = weldWarpedPoints(m, std::move(t));
        EXPECT_EQ(st.mergedPoints, 0u);
        EXPECT_EQ(st.keptApart, 1u);
        EXPECT_EQ(m.points, before.points);
        EXPECT_EQ(m.triangles, before.triangles);
    }
}

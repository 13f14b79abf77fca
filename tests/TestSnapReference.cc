// Snapping (ExtractionOptions::snap, docs/snapping.md) against a brute-force implementation of
// the rule as docs/snapping.md states it, for Marching Tetrahedra. The reference shares no code
// with src/extract: its crossings come from the naive table mesher (tests/ReferenceMeshers.h:
// the product's MT cells and case table, so that the quads are split as the extractor splits
// them) or from the direct MT (no tables; compared up to the quads' diagonals); the snap rule is
// then applied below with std::map and plain loops.
//
// The rule, with α = snap:
//  1. every lattice edge that a meshed tetrahedron crosses (its samples on different sides, a
//     sample below when value < iso) has a crossing at t = (iso − va) / (vb − va) from its
//     canonical end a (the smaller sample in ReferenceMeshers' sampleLess order: primary before
//     secondary, then x, y, z, i.e. p for an axis edge p — p+e_a and the primary end of a
//     diagonal edge, as the extractor's edge slots have it), at a + t (b − a) in index space,
//     then to world by the primary transform, then to float;
//  2. t < α violates a (fraction t), t > 1 − α violates b (fraction 1 − t);
//  3. each violated sample is warped to its nearest violating crossing's position (smallest
//     fraction; the extractor breaks exact ties by its point numbering, so the meshes are
//     compared whole only on data without ties, which the reference counts);
//  4. every crossing on an edge that ends at a warped sample moves to that sample's warped
//     position; with both ends warped, to the nearer of the two (squared distance in float from
//     the crossing's own float position; equal: end a);
//  5. points moved to one warped sample become one point; triangles with a repeated corner go,
//     then pairs of triangles on the same three points with opposite orientations, then the
//     points no triangle uses.
// The extractor also undoes a sample's merge where the surface around a point would not be one
// fan (ExtractionStats::pointsKeptApart > 0); such cases are not compared whole (the tests fail
// if too few cases remain): where the surface meets the box, they are compared away from the
// box's faces, and the rule's own mesh must then be non-manifold (the undo was needed).
#include <bccvdb/analysis/MeshTopology.h>
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>

#include "ReferenceMeshers.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <map>
#include <random>
#include <stdexcept>
#include <set>
#include <string>
#include <vector>

using namespace bccvdb;
using namespace bccvdb::testref;
using openvdb::Coord;
using openvdb::Vec3d;
using openvdb::Vec3s;

namespace {

const double kAlphas[] = {0.1, 0.2, 0.3, 0.45};

/// What the reference found on the way, for the checks that the data is generic.
struct SnapCounts {
    size_t crossings = 0;      ///< points of the unsnapped mesh
    size_t inputTriangles = 0; ///< triangles of the unsnapped mesh
    size_t violations = 0;     ///< crossings within α of an end
    size_t warpedSamples = 0;
    size_t movedCrossings = 0; ///< crossings on an edge that ends at a warped sample
    size_t bothEndsWarped = 0; ///< of those, on an edge whose two ends are warped
    size_t fractionTies = 0;   ///< warped samples whose nearest violating crossing is not unique
    std::vector<Vec3d> tiedAt; ///< those samples' world positions
    size_t distanceTies = 0;   ///< crossings equally far from both ends' warped positions
    size_t endsAtIso = 0;      ///< crossings with t exactly 0 or 1 (a sample at the isovalue)
    size_t collapsed = 0;      ///< triangles removed for a repeated corner
    size_t oppositePairs = 0;  ///< pairs removed
};

/// @brief The snapped mesh of @a mt, a Marching Tetrahedra mesh made by a reference mesher of
/// ReferenceMeshers.h on @a g at @a iso, whose point i lies on the lattice edge
/// info.pointEdges[i] (canonical end first), by the rule above with α = @a alpha. Every point's
/// position is recomputed from its edge (the reference meshers interpolate in world space);
/// @a alpha = 0 gives @a mt with those positions and nothing merged.
PolygonMesh bruteForceSnap(const BccFloatGrid& g, double iso, double alpha, const PolygonMesh& mt,
    const ReferenceInfo& info, SnapCounts& counts)
{
    counts = SnapCounts();
    const size_t n = mt.points.size();
    if (info.pointEdges.size() != n) throw std::logic_error("bruteForceSnap: one edge per point expected");
    if (!mt.quads.empty()) throw std::logic_error("bruteForceSnap: triangles only");
    const openvdb::math::Transform& xform = g.primary().transform();

    // 1. The crossings.
    std::vector<double> t(n);
    std::vector<Vec3s> position(n);
    for (size_t i = 0; i < n; ++i) {
        const Sample& a = info.pointEdges[i][0];
        const Sample& b = info.pointEdges[i][1];
        const double va = double(g.getValue(a)), vb = double(g.getValue(b));
        t[i] = (iso - va) / (vb - va);
        if (t[i] == 0.0 || t[i] == 1.0) ++counts.endsAtIso;
        const Vec3d pa = a.indexPosition(), pb = b.indexPosition();
        const Vec3d p = xform.indexToWorld(pa + t[i] * (pb - pa));
        position[i] = Vec3s(float(p.x()), float(p.y()), float(p.z()));
    }
    counts.crossings = n;
    counts.inputTriangles = mt.triangles.size();

    // 2-3. The violations, and each violated sample's nearest one.
    struct Nearest {
        double fraction;
        size_t point;
        size_t ties;
    };
    std::map<SampleKey, Nearest> nearest;
    auto violate = [&](const Sample& s, double fraction, size_t i) {
        ++counts.violations;
        auto it = nearest.find(sampleKey(s));
        if (it == nearest.end()) {
            nearest.emplace(sampleKey(s), Nearest{fraction, i, 0});
        } else if (fraction < it->second.fraction) {
            it->second = Nearest{fraction, i, 0};
        } else if (fraction == it->second.fraction) {
            ++it->second.ties; // (kept: the first; the extractor takes its lowest point index)
        }
    };
    for (size_t i = 0; i < n; ++i) {
        if (t[i] < alpha) violate(info.pointEdges[i][0], t[i], i);
        else if (t[i] > 1.0 - alpha) violate(info.pointEdges[i][1], 1.0 - t[i], i);
    }
    std::map<SampleKey, Vec3s> warped;
    for (const auto& [key, v] : nearest) {
        warped.emplace(key, position[v.point]);
        if (v.ties) {
            ++counts.fractionTies;
            const Sample s{key[0] ? Lattice::Secondary : Lattice::Primary, Coord(key[1], key[2], key[3])};
            counts.tiedAt.push_back(g.worldPosition(s));
        }
    }
    counts.warpedSamples = warped.size();

    // 4-5. Each crossing to its warped sample (one point per sample) or to a point of its own.
    PolygonMesh merged;
    std::map<SampleKey, std::uint32_t> pointOfSample;
    std::vector<std::uint32_t> to(n);
    for (size_t i = 0; i < n; ++i) {
        const SampleKey ka = sampleKey(info.pointEdges[i][0]), kb = sampleKey(info.pointEdges[i][1]);
        const auto wa = warped.find(ka), wb = warped.find(kb);
        const bool hasA = wa != warped.end(), hasB = wb != warped.end();
        if (!hasA && !hasB) {
            to[i] = std::uint32_t(merged.points.size());
            merged.points.push_back(position[i]);
            continue;
        }
        ++counts.movedCrossings;
        bool useB = !hasA;
        if (hasA && hasB) {
            ++counts.bothEndsWarped;
            const float da = (wa->second - position[i]).lengthSqr();
            const float db = (wb->second - position[i]).lengthSqr();
            if (da == db) ++counts.distanceTies;
            useB = db < da;
        }
        const auto& w = useB ? *wb : *wa;
        const auto it = pointOfSample.emplace(w.first, std::uint32_t(merged.points.size()));
        if (it.second) merged.points.push_back(w.second);
        to[i] = it.first->second;
    }
    // Triangles: a repeated corner removes one; then opposite pairs on the same three corners;
    // then the unused points.
    ReferenceMergeCounts removed;
    PolygonMesh out = mergeReferencePoints(merged.points, mt.triangles, to, &removed);
    counts.collapsed += removed.collapsed;
    counts.oppositePairs += removed.oppositePairs;
    return out;
}

/// A smooth random field: four cosine waves of random direction, wave number up to 5√3 and
/// random phase, on the unit cube sampled @a n times per axis (spacing 1 / (n − 1)), all active;
/// the background is far above every value. With @a envelope, plus 20 r² (r: the distance from
/// the cube's centre), which keeps every value on the cube's faces above 1, so that the surface
/// at isovalues below 1 stays inside the cube, away from the background.
BccFloatGrid randomWaves(unsigned seed, int n, bool envelope)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::array<Vec3d, 4> k;
    std::array<double, 4> phase;
    for (int i = 0; i < 4; ++i) {
        k[size_t(i)] = Vec3d(u(rng), u(rng), u(rng)) * 5.0;
        phase[size_t(i)] = M_PI * u(rng);
    }
    const ScalarFunction field = [k, phase, envelope](const Vec3d& p) {
        double s = envelope ? 20.0 * (p - Vec3d(0.5)).lengthSqr() : 0.0;
        for (size_t i = 0; i < 4; ++i) s += std::cos(k[i].dot(p) + phase[i]);
        return s;
    };
    const openvdb::CoordBBox box(Coord(0), Coord(n - 1));
    return sampleBcc(field, BccBox{box, box}, 1.0 / (n - 1), Vec3d(0.0), 10.0f);
}

struct Case {
    std::string name;
    BccFloatGrid grid;
    double iso;
    Boundary boundary;
};

std::vector<Case> closedCases()
{
    std::vector<Case> cases;
    // Level-set spheres whose centres sit off the lattice by irrational amounts, so that no
    // symmetry makes two crossings tie.
    cases.push_back({"sphere r 6.3 T 1",
        createBccLevelSetSphere<openvdb::FloatTree>(
            6.3, Vec3d(std::sqrt(2.0) / 10, std::sqrt(3.0) / 10, std::sqrt(5.0) / 10), 1.0, 3.0),
        0.0, Boundary::Active});
    cases.push_back({"sphere r 4.4 T 0.5",
        createBccLevelSetSphere<openvdb::FloatTree>(
            4.4, Vec3d(std::sqrt(2.0) / 7, -std::sqrt(3.0) / 11, M_PI / 13), 0.5, 3.0),
        0.0, Boundary::Active});
    // Random waves in an envelope: closed surfaces inside the box.
    // The isovalue halfway from the lowest value to 1 (below the faces' values).
    for (unsigned seed : {1u, 2u, 3u, 4u}) {
        BccFloatGrid g = randomWaves(seed, 18, true);
        const double lo = double(g.valueRange().first);
        cases.push_back({"waves seed " + std::to_string(seed), std::move(g), lo + 0.5 * (1.0 - lo), Boundary::Active});
    }
    return cases;
}

CellRule cellRuleOf(Boundary b)
{
    return b == Boundary::AllActive ? CellRule::AllActive : CellRule::AnyActive;
}

/// The brute-force snap of the table mesher's MT mesh (crossings on the same edges, quads split
/// as the extractor splits them).
PolygonMesh referenceSnap(const Case& c, double alpha, SnapCounts& counts)
{
    ReferenceInfo info;
    const PolygonMesh mt = referenceTableMesher(c.grid, c.iso, Method::MT, activeAnchorBox(c.grid, 2), cellRuleOf(c.boundary), &info);
    return bruteForceSnap(c.grid, c.iso, alpha, mt, info, counts);
}

ExtractionResult extractSnapped(const Case& c, double alpha)
{
    ExtractionOptions o;
    o.snap = alpha;
    o.boundary = c.boundary;
    return extractIsosurface(c.grid, c.iso, Method::MT, o);
}

void expectOrientedManifold(const PolygonMesh& mesh, bool closed, const std::string& what)
{
    const MeshTopology t = analyseMeshTopology(mesh);
    if (closed) {
        EXPECT_TRUE(t.closedManifold()) << what << "\n" << t.report();
    } else {
        EXPECT_GT(t.boundaryEdges, 0u) << what << ": the surface should meet the box";
    }
    EXPECT_EQ(t.nonManifoldEdges, 0u) << what;
    EXPECT_EQ(t.nonManifoldVertices, 0u) << what;
    EXPECT_EQ(t.inconsistentEdges, 0u) << what;
    EXPECT_EQ(t.unreferencedPoints, 0u) << what;
    EXPECT_EQ(t.duplicatedPoints, 0u) << what;
    EXPECT_EQ(t.degenerateFaces, 0u) << what;
}

/// What the reference did over several cases, and how many were compared whole.
struct Totals {
    size_t compared = 0, warped = 0, moved = 0, bothEnds = 0, distanceTies = 0, collapsed = 0, pairs = 0;
    size_t fractionTies = 0;
    size_t triangles = 0;
    void add(const SnapCounts& c, const PolygonMesh& ref)
    {
        warped += c.warpedSamples;
        moved += c.movedCrossings;
        bothEnds += c.bothEndsWarped;
        distanceTies += c.distanceTies;
        collapsed += c.collapsed;
        pairs += c.oppositePairs;
        fractionTies += c.fractionTies;
        triangles += ref.triangles.size();
    }
};

/// Compare the extractor with the reference on @a c, unsnapped and at every α, whole; skipped
/// (with a line on stdout): the α where the extractor kept points apart.
void compareCase(const Case& c, bool closed, Totals& totals)
{
    // First the unsnapped mesh: the reference's crossings (recomputed positions) are the
    // extractor's, bit for bit, so that positions can be compared exactly below.
    {
        SnapCounts counts;
        const PolygonMesh ref = referenceSnap(c, 0.0, counts);
        const ExtractionResult r = extractSnapped(c, 0.0);
        ASSERT_GT(ref.triangles.size(), 100u) << c.name;
        ASSERT_EQ(counts.endsAtIso, 0u) << c.name << ": a sample lies at the isovalue; pick generic data";
        std::string why;
        EXPECT_TRUE(sameTriangleSets(r.mesh, ref, 0.0, &why)) << c.name << " unsnapped: " << why;
        EXPECT_EQ(r.mesh.points.size(), ref.points.size()) << c.name;
    }
    for (double alpha : kAlphas) {
        const std::string what = c.name + " snap " + std::to_string(alpha);
        const ExtractionResult r = extractSnapped(c, alpha);
        if (r.stats.pointsKeptApart > 0) {
            std::printf("[ SnapReference ] %s: not compared, %llu points kept apart\n", what.c_str(),
                (unsigned long long)r.stats.pointsKeptApart);
            continue;
        }
        SnapCounts counts;
        const PolygonMesh ref = referenceSnap(c, alpha, counts);
        // The extractor breaks exact ties by its point numbering: the data must have none.
        ASSERT_EQ(counts.fractionTies, 0u) << what;
        ASSERT_EQ(counts.endsAtIso, 0u) << what;
        EXPECT_GT(counts.warpedSamples, 0u) << what;
        std::string why;
        EXPECT_TRUE(sameTriangleSets(r.mesh, ref, 0.0, &why)) << what << ": " << why;
        EXPECT_EQ(r.mesh.triangles.size(), ref.triangles.size()) << what;
        EXPECT_EQ(r.mesh.points.size(), ref.points.size()) << what;
        EXPECT_EQ(r.stats.triangles, r.mesh.triangles.size()) << what;
        EXPECT_EQ(r.stats.points, r.mesh.points.size()) << what;
        // The weld's figures: every crossing that is no point of the result, every triangle gone.
        EXPECT_EQ(r.stats.weldedPoints, counts.crossings - ref.points.size()) << what;
        EXPECT_EQ(r.stats.weldedTriangles, counts.inputTriangles - ref.triangles.size()) << what;
        expectOrientedManifold(r.mesh, closed, what);
        ++totals.compared;
        totals.add(counts, ref);
    }
}

void printTotals(const char* what, const Totals& t, size_t total)
{
    std::printf("[ SnapReference ] %s: %zu of %zu cases compared whole; over all cases %zu snapped triangles, "
                "%zu warped samples (%zu by a tie), %zu crossings moved (%zu on edges with both ends warped, %zu "
                "equidistant), %zu triangles collapsed, %zu opposite pairs removed\n",
        what, t.compared, total, t.triangles, t.warped, t.fractionTies, t.moved, t.bothEnds, t.distanceTies,
        t.collapsed, t.pairs);
}

} // namespace

TEST(SnapReference, MtOnSpheresAndRandomFieldsIsTheBruteForceRule)
{
    // Two level-set spheres and four random-wave fields whose surfaces stay inside the box, at
    // α = 0.1, 0.2, 0.3, 0.45 with the default weld: the extractor's mt mesh has the reference's
    // triangles (up to point and triangle order, same orientation, positions equal as floats),
    // triangle and point counts and weld figures, and is a closed oriented 2-manifold without
    // coincident points or degenerate triangles.
    Totals totals;
    size_t total = 0;
    for (const Case& c : closedCases()) {
        compareCase(c, true, totals);
        total += std::size(kAlphas);
    }
    printTotals("closed surfaces", totals, total);
    EXPECT_GE(totals.compared, 3u);
    EXPECT_GE(2 * totals.compared, total) << "most cases should qualify (no points kept apart)";
    // Every part of the rule was exercised.
    EXPECT_GT(totals.bothEnds, 0u);
    EXPECT_GT(totals.collapsed, 0u);
}

TEST(SnapReference, MtMatchesTheRuleOnTheDirectReferenceUpToQuadDiagonals)
{
    // The same rule on the crossings of the direct MT (no case tables at all): its 2-vs-2 quads
    // may be split along the other diagonal, so the meshes are compared up to that.
    size_t compared = 0, flippedQuads = 0;
    for (const Case& c : closedCases()) {
        for (double alpha : kAlphas) {
            const std::string what = c.name + " snap " + std::to_string(alpha);
            const ExtractionResult r = extractSnapped(c, alpha);
            if (r.stats.pointsKeptApart > 0) continue;
            ReferenceInfo info;
            const PolygonMesh mt = referenceMarchingTetrahedra(c.grid, c.iso, activeAnchorBox(c.grid, 2), cellRuleOf(c.boundary), &info);
            SnapCounts counts;
            const PolygonMesh ref = bruteForceSnap(c.grid, c.iso, alpha, mt, info, counts);
            ASSERT_EQ(counts.fractionTies, 0u) << what;
            std::string why;
            size_t flipped = 0;
            EXPECT_TRUE(sameSurfaceUpToQuadDiagonals(r.mesh, ref, 0.0, &why, &flipped)) << what << ": " << why;
            EXPECT_EQ(r.mesh.points.size(), ref.points.size()) << what;
            flippedQuads += flipped;
            ++compared;
        }
    }
    std::printf("[ SnapReference ] direct MT: %zu cases compared, %zu quads split the other way\n", compared, flippedQuads);
    EXPECT_GE(compared, 3u);
}

namespace {

/// The triangles of @a m whose three corners lie farther than @a d from every face of the unit
/// cube (world units), with all of @a m's points.
PolygonMesh awayFromTheFaces(const PolygonMesh& m, double d)
{
    auto inside = [&](const Vec3s& p) {
        for (int k = 0; k < 3; ++k) {
            if (double(p[k]) < d || double(p[k]) > 1.0 - d) return false;
        }
        return true;
    };
    PolygonMesh out;
    out.points = m.points;
    for (const openvdb::Vec3I& t : m.triangles) {
        if (inside(m.points[t[0]]) && inside(m.points[t[1]]) && inside(m.points[t[2]])) out.triangles.push_back(t);
    }
    return out;
}

/// Where the surface meets the box the weld may keep points apart, and the background's constant
/// value makes ties: check that the ties are at samples within T of the box's faces, that where
/// the extractor kept points apart the rule's own mesh is no 2-manifold (so it had to), that the
/// extractor's mesh is one, and that the two meshes are the same: whole where neither happened,
/// else away from the box's faces (farther than @a margin).
void compareMeetingTheBox(const Case& c, double alpha, bool closed, double margin, Totals& totals, size_t& keptApartCases)
{
    const std::string what = c.name + " snap " + std::to_string(alpha);
    const ExtractionResult r = extractSnapped(c, alpha);
    SnapCounts counts;
    const PolygonMesh ref = referenceSnap(c, alpha, counts);
    ASSERT_EQ(counts.endsAtIso, 0u) << what;
    const double T = c.grid.spacing();
    for (const Vec3d& p : counts.tiedAt) {
        double d = 1e300;
        for (int k = 0; k < 3; ++k) d = std::min({d, p[k], 1.0 - p[k]});
        EXPECT_LE(d, T * (1.0 + 1e-9)) << what << ": a tie at " << p << ", inside the box";
    }
    expectOrientedManifold(r.mesh, closed, what);
    std::string why;
    if (r.stats.pointsKeptApart == 0 && counts.fractionTies == 0) {
        EXPECT_TRUE(sameTriangleSets(r.mesh, ref, 0.0, &why)) << what << ": " << why;
        EXPECT_EQ(r.mesh.points.size(), ref.points.size()) << what;
        ++totals.compared;
    } else {
        if (r.stats.pointsKeptApart > 0) {
            ++keptApartCases;
            std::printf("[ SnapReference ] %s: %llu points kept apart, compared farther than %g from the faces\n",
                what.c_str(), (unsigned long long)r.stats.pointsKeptApart, margin);
            const MeshTopology t = analyseMeshTopology(ref);
            EXPECT_GT(t.nonManifoldVertices + t.nonManifoldEdges, 0u)
                << what << ": the extractor kept points apart where the rule gives a 2-manifold";
        }
        const PolygonMesh a = awayFromTheFaces(r.mesh, margin), b = awayFromTheFaces(ref, margin);
        EXPECT_GT(a.triangles.size(), 100u) << what;
        EXPECT_TRUE(sameTriangleSets(a, b, 0.0, &why)) << what << " (away from the faces): " << why;
    }
    totals.add(counts, ref);
}

/// compareMeetingTheBox() on the random waves of seeds 1 and 2 without the envelope, at every α,
/// under @a boundary; @a closed as there; the totals printed as @a label.
void compareWavesMeetingTheBox(const char* label, const std::string& name, Boundary boundary, bool closed)
{
    Totals totals;
    size_t keptApart = 0, total = 0;
    for (unsigned seed : {1u, 2u}) {
        const Case c{name + ", seed " + std::to_string(seed), randomWaves(seed, 16, false), 0.25, boundary};
        for (double alpha : kAlphas) {
            compareMeetingTheBox(c, alpha, closed, 3.0 / 15, totals, keptApart);
            ++total;
        }
    }
    printTotals(label, totals, total);
    std::printf("[ SnapReference ] %s: points kept apart in %zu of %zu cases\n", label, keptApart, total);
}

} // namespace

TEST(SnapReference, MtWhereTheBackgroundClosesTheSurfaceAtTheBoxFaces)
{
    // Random waves without the envelope: the surface meets the box's faces and the background
    // (10, far above) closes it there. A sample on a face that is below has crossings towards the
    // background at t = (iso − v) / (10 − v), mostly under 0.1, so nearly every such sample is
    // warped, at every α; where the surface meets the face this pinches it (the rule's own mesh
    // has non-manifold vertices and edges there), and the extractor keeps points apart. The
    // background's one value also makes exact ties (a face sample's crossings towards several
    // background samples at the same t). Away from the faces (farther than 3 T) the extractor's
    // mesh is the rule's exactly.
    compareWavesMeetingTheBox("closed by the background", "waves meeting the box", Boundary::Active, true);
}

TEST(SnapReference, MtOpenSurfaceEndingAtTheBoxFaces)
{
    // Boundary::AllActive: only the tetrahedra whose samples are all active are meshed, so the
    // surface ends at the box's faces; the weld keeps an open fan there when it was open before
    // the merge.
    compareWavesMeetingTheBox("open surfaces", "open waves", Boundary::AllActive, false);
}

TEST(SnapReference, MtSmallBlobsCollapseAndTheirOppositePairsGo)
{
    // Beside the sphere, three blobs of samples just below the isovalue (−0.04 … −0.01) among
    // neighbours well above it (0.5 … 1.5): three samples on a lattice face of each kind (two
    // primary and one secondary, one primary and two secondary), and the four samples of a
    // tetrahedron. Every crossing of a blob lies within 0.06 of its below end, so at every α the
    // blob's samples are warped and all its crossings go to them: the three-sample blobs become
    // the two triangles on the face's three samples, an opposite pair, and vanish; the
    // tetrahedron's becomes a closed tetrahedron of four triangles.
    BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(
        6.3, Vec3d(std::sqrt(2.0) / 10, std::sqrt(3.0) / 10, std::sqrt(5.0) / 10), 1.0, 3.0);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> above(0.5, 1.5), below(-0.04, -0.01);
    const Coord ex(1, 0, 0), ey(0, 1, 0);
    auto blob = [&](const Coord& p, const std::vector<Sample>& samples) {
        for (Lattice l : {Lattice::Primary, Lattice::Secondary})
            for (int i = -2; i <= 3; ++i)
                for (int j = -2; j <= 3; ++j)
                    for (int k = -2; k <= 3; ++k) g.setValue(l, p + Coord(i, j, k), float(above(rng)));
        for (const Sample& s : samples) g.setValue(s, float(below(rng)));
    };
    const Coord p1(16, 2, 3), p2(16, -6, -3), p3(16, 8, -6);
    // (The tetrahedron {p, p+e_x, secondary p, secondary p−e_y} of docs/cell-geometry.md, axis x,
    // and two of its faces.)
    blob(p1, {{Lattice::Primary, p1}, {Lattice::Primary, p1 + ex}, {Lattice::Secondary, p1}});
    blob(p2, {{Lattice::Primary, p2}, {Lattice::Secondary, p2}, {Lattice::Secondary, p2 - ey}});
    blob(p3, {{Lattice::Primary, p3}, {Lattice::Primary, p3 + ex}, {Lattice::Secondary, p3}, {Lattice::Secondary, p3 - ey}});
    const Case c{"sphere and blobs", std::move(g), 0.0, Boundary::Active};
    Totals totals;
    compareCase(c, true, totals);
    printTotals("sphere and blobs", totals, std::size(kAlphas));
    EXPECT_EQ(totals.compared, std::size(kAlphas));
    EXPECT_GE(totals.pairs, 2 * std::size(kAlphas));
    // What is left of the blobs: the tetrahedron's four triangles, at every α.
    for (double alpha : kAlphas) {
        const ExtractionResult r = extractSnapped(c, alpha);
        size_t far = 0;
        for (const openvdb::Vec3I& t : r.mesh.triangles) far += r.mesh.points[t[0]].x() > 12.0f ? 1 : 0;
        EXPECT_EQ(far, 4u) << alpha;
    }
}

TEST(SnapReference, TheComparisonSeesASlightlyDifferentThreshold)
{
    // The comparison can fail: the rule with α × 1.05 is not the extractor's mesh at α. (It can
    // be, where every crossing with t in [α, 1.05 α) falls on a sample already warped: one of
    // the twelve here.)
    size_t checked = 0, differ = 0;
    for (const Case& c : closedCases()) {
        for (double alpha : {0.2, 0.3}) {
            const ExtractionResult r = extractSnapped(c, alpha);
            if (r.stats.pointsKeptApart > 0) continue;
            SnapCounts counts;
            const PolygonMesh other = referenceSnap(c, 1.05 * alpha, counts);
            differ += sameTriangleSets(r.mesh, other, 0.0) ? 0 : 1;
            ++checked;
        }
    }
    std::printf("[ SnapReference ] with 1.05 alpha: %zu of %zu meshes differ\n", differ, checked);
    EXPECT_GE(checked, 3u);
    EXPECT_GE(differ + 2, checked);
}

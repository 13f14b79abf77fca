// TestRegionExtract.cc: exact chunked extraction (Region.h, docs/regions.md; issue 14). The
// region meshes of a partition, merged by key, are the whole volume's mesh: the same points bit
// for bit and the same triangles in the same order (and so, canonically, the same mesh), for
// every method and Marching Cubes, with and without tiles, with the sample weld and snapping;
// every key has exactly one owner, whose mesh holds the point.
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/extract/Region.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>
#include <set>
#include <sstream>

using namespace bccvdb;
using bccvdb::testutil::bccMethods;
using openvdb::Coord;
using openvdb::CoordBBox;

namespace {


/// A mesh up to the order of its points and triangles: the points sorted by coordinates, each
/// triangle's corners named by their point's place in that order (coincident points share one),
/// rotated so that the smallest comes first (keeping the orientation), and sorted.
struct CanonicalMesh {
    std::vector<std::array<float, 3>> points;
    std::vector<std::array<std::uint32_t, 3>> triangles;
    bool operator==(const CanonicalMesh& o) const
    {
        return points == o.points && triangles == o.triangles;
    }
};

CanonicalMesh canonical(const PolygonMesh& m)
{
    CanonicalMesh c;
    for (const openvdb::Vec3s& p : m.points)
        c.points.push_back({p.x(), p.y(), p.z()});
    std::sort(c.points.begin(), c.points.end());
    auto id = [&](std::uint32_t i) {
        const openvdb::Vec3s& p = m.points[i];
        const std::array<float, 3> a{p.x(), p.y(), p.z()};
        return std::uint32_t(
            std::lower_bound(c.points.begin(), c.points.end(), a) - c.points.begin());
    };
    for (const openvdb::Vec3I& t : m.triangles) {
        std::array<std::uint32_t, 3> r{id(t[0]), id(t[1]), id(t[2])};
        while (r[0] > r[1] || r[0] > r[2])
            std::rotate(r.begin(), r.begin() + 1, r.end());
        c.triangles.push_back(r);
    }
    std::sort(c.triangles.begin(), c.triangles.end());
    return c;
}

/// Where two arrays first differ ("" where they are equal), without printing them whole.
template <typename T> std::string firstDifference(const std::vector<T>& a, const std::vector<T>& b)
{
    std::ostringstream os;
    if (a.size() != b.size()) os << "sizes " << a.size() << " and " << b.size() << "; ";
    for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
        if (!(a[i] == b[i])) {
            os << "element " << i << ": " << a[i] << " and " << b[i];
            break;
        }
    }
    return os.str();
}

/// Boxes that tile @a domain with cuts at the given fractions of each axis of @a focus (uneven
/// on purpose: they cut through leaves, tiles and the surface).
std::vector<CoordBBox> cutInto(
    const CoordBBox& domain, const CoordBBox& focus, const std::vector<double> (&cuts)[3])
{
    std::vector<int> edges[3];
    for (int a = 0; a < 3; ++a) {
        const int lo = domain.min()[a], hi = domain.max()[a];
        edges[a].push_back(lo);
        for (double f : cuts[a]) {
            const int c = focus.min()[a] + int(f * double(focus.max()[a] - focus.min()[a] + 1));
            if (c > edges[a].back() && c <= hi) edges[a].push_back(c);
        }
        edges[a].push_back(hi + 1);
    }
    std::vector<CoordBBox> out;
    for (size_t i = 0; i + 1 < edges[0].size(); ++i)
        for (size_t j = 0; j + 1 < edges[1].size(); ++j)
            for (size_t k = 0; k + 1 < edges[2].size(); ++k) {
                out.emplace_back(Coord(edges[0][i], edges[1][j], edges[2][k]),
                    Coord(edges[0][i + 1] - 1, edges[1][j + 1] - 1, edges[2][k + 1] - 1));
            }
    return out;
}

/// How many partitions a volume is cut into.
enum class Cuts { All, Some };

/// A partition, and whether its cuts go through the surface (so that it must have seams).
struct Partition {
    std::vector<CoordBBox> boxes;
    bool throughFocus = true;
};

/// The partitions a volume is cut into: 2 and 27 boxes, uneven, cut through @a focus (where
/// the surface is), and with Cuts::All also 1 and 8 boxes and boxes of 5 and of 11 × 8 × 3
/// anchors from partitionRegion() (larger on a large domain: at most 5 or 7 boxes a side).
std::vector<Partition> partitions(const CoordBBox& domain, const CoordBBox& focus, Cuts cuts)
{
    std::vector<Partition> out;
    if (cuts == Cuts::All) out.push_back({{domain}, false});
    out.push_back({cutInto(domain, focus, {{0.37}, {}, {}})});
    if (cuts == Cuts::All) out.push_back({cutInto(domain, focus, {{0.43}, {0.61}, {0.29}})});
    out.push_back({cutInto(domain, focus, {{0.21, 0.55}, {0.33, 0.71}, {0.4, 0.52}})});
    if (cuts == Cuts::All) {
        const Coord extent = domain.dim();
        const bool small = focus == domain;
        out.push_back(
            {partitionRegion(domain, Coord::maxComponent(Coord(5),
                                         Coord(extent.x() / 5, extent.y() / 5, extent.z() / 5))),
                small});
        out.push_back(
            {partitionRegion(domain, Coord::maxComponent(Coord(11, 8, 3),
                                         Coord(extent.x() / 4, extent.y() / 5, extent.z() / 7))),
                small});
    }
    return out;
}

/// Checks what a partition's regions promise, merges them, and returns the merged result.
ExtractionResult checkAndMerge(const std::vector<CoordBBox>& boxes, std::vector<RegionMesh> regions,
    const ExtractionResult& whole, const std::string& what, bool mustHaveSeams = true)
{
    // Keys ascending per region (the whole extraction's order), anchors non-decreasing.
    std::vector<std::pair<std::uint64_t, size_t>> holders; // (key, a region whose mesh holds it)
    for (size_t r = 0; r < regions.size(); ++r) {
        const RegionMesh& rm = regions[r];
        EXPECT_EQ(rm.region, boxes[r]) << what;
        EXPECT_EQ(rm.pointKeys.size(), rm.mesh.points.size()) << what;
        EXPECT_EQ(rm.triangleAnchors.size(), rm.mesh.triangles.size()) << what;
        EXPECT_TRUE(std::is_sorted(rm.triangleAnchors.begin(), rm.triangleAnchors.end())) << what;
        EXPECT_TRUE(
            std::adjacent_find(rm.pointKeys.begin(), rm.pointKeys.end(),
                [](std::uint64_t a, std::uint64_t b) { return a >= b; }) == rm.pointKeys.end())
            << what << " region " << r << ": keys not ascending";
        for (std::uint64_t key : rm.pointKeys)
            holders.emplace_back(key, r);
    }
    std::sort(holders.begin(), holders.end());
    // Exactly one owner per key, and the owner's mesh holds the point.
    size_t seamPoints = 0, badOwners = 0, ownerLacks = 0;
    for (size_t i = 0; i < holders.size();) {
        size_t j = i;
        while (j < holders.size() && holders[j].first == holders[i].first)
            ++j;
        const std::uint64_t key = holders[i].first;
        int owners = 0;
        for (const CoordBBox& b : boxes)
            owners += regionOwnsKey(b, key) ? 1 : 0;
        if (owners != 1 && ++badOwners < 5) {
            ADD_FAILURE() << what << ": " << owners << " owners of the key at "
                          << regionKeySample(key);
        }
        const int owner = regionOwnerOfKey(boxes, key);
        bool held = false;
        for (size_t k = i; k < j; ++k)
            held = held || int(holders[k].second) == owner;
        if (!held && ++ownerLacks < 5) {
            ADD_FAILURE() << what << ": the owner (" << owner << ") of the point at "
                          << regionKeySample(key) << " slot " << regionKeySlot(key)
                          << " does not hold it";
        }
        if (j - i > 1) ++seamPoints;
        i = j;
    }
    EXPECT_EQ(badOwners, 0u) << what;
    EXPECT_EQ(ownerLacks, 0u) << what;
    if (mustHaveSeams && boxes.size() > 1 && !whole.mesh.triangles.empty()) {
        EXPECT_GT(seamPoints, 0u) << what << ": no seam was cut";
    }
    std::uint64_t triangles = 0;
    for (const RegionMesh& rm : regions)
        triangles += rm.mesh.triangles.size();
    const ExtractionResult merged = mergeRegionMeshes(std::move(regions));
    // The same mesh, in the same order: points bit for bit, triangles corner for corner.
    EXPECT_EQ(firstDifference(merged.mesh.points, whole.mesh.points), "") << what;
    EXPECT_EQ(firstDifference(merged.mesh.triangles, whole.mesh.triangles), "") << what;
    // And canonically (what "up to order" would need).
    EXPECT_TRUE(canonical(merged.mesh) == canonical(whole.mesh)) << what;
    bccvdb::testutil::expectSameMeshStats(merged.stats, whole.stats, what);
    // Before the weld the regions' triangles are the whole's: one cell, one region.
    EXPECT_EQ(triangles, whole.stats.triangles + whole.stats.weldedTriangles) << what;
    return merged;
}

/// Extract every box of every partition of @a g's domain and check the merge against the whole.
template <typename TreeT>
void expectRegionsMergeToTheWhole(const BccGrid<TreeT>& g, double iso, Method m,
    const ExtractionOptions& o, const std::string& what, Cuts cuts = Cuts::All,
    CoordBBox focus = CoordBBox())
{
    ExtractionOptions counting = o;
    counting.countVisitedCells = true;
    const ExtractionResult whole = extractIsosurface(g, iso, m, counting);
    const CoordBBox domain = regionDomain(g, m);
    if (focus.empty()) focus = domain;
    for (const Partition& p : partitions(domain, focus, cuts)) {
        std::vector<RegionMesh> regions;
        for (const CoordBBox& b : p.boxes)
            regions.push_back(extractRegion(g, b, iso, m, counting));
        checkAndMerge(p.boxes, std::move(regions), whole,
            what + " " + methodName(m) + ", " + std::to_string(p.boxes.size()) + " boxes",
            p.throughFocus);
    }
}

void expectCubeRegionsMergeToTheWhole(const openvdb::FloatGrid& g, double iso,
    const ExtractionOptions& o, const std::string& what, CoordBBox focus = CoordBBox())
{
    ExtractionOptions counting = o;
    counting.countVisitedCells = true;
    const ExtractionResult whole = marchingCubes(g, iso, counting);
    const CoordBBox domain = regionDomain(g);
    if (focus.empty()) focus = domain;
    for (const Partition& p : partitions(domain, focus, Cuts::All)) {
        std::vector<RegionMesh> regions;
        for (const CoordBBox& b : p.boxes)
            regions.push_back(marchingCubesRegion(g, b, iso, counting));
        checkAndMerge(p.boxes, std::move(regions), whole,
            what + " mc, " + std::to_string(p.boxes.size()) + " boxes", p.throughFocus);
    }
}

/// Random samples on both lattices in an odd-sized box off the origin (background +1).
template <typename TreeT> BccGrid<TreeT> randomBcc(unsigned seed, const Coord& size, bool quantised)
{
    using V = typename TreeT::ValueType;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
    std::uniform_int_distribution<int> level(-2, 2);
    BccGrid<TreeT> g(0.5, openvdb::Vec3d(0.25, -1.0, 3.0), V(1));
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        for (int i = 0; i < size.x(); ++i)
            for (int j = 0; j < size.y(); ++j)
                for (int k = 0; k < size.z(); ++k) {
                    const float v = quantised ? 0.5f * float(level(rng)) : uni(rng);
                    g.setValue(l, Coord(i - 7, j - 3, k - 12), V(v));
                }
    }
    return g;
}

ExtractionOptions unwelded()
{
    ExtractionOptions o;
    o.weldSamplePoints = false;
    return o;
}

ExtractionOptions snapping(double snap)
{
    ExtractionOptions o;
    o.snap = snap;
    return o;
}

/// Random leaves beside active 8³ tiles of value -1 (below; the background is above), the
/// surface passing between them and around them; and the configuration that makes the extractor
/// recount (Extract.cc, missingOwners()): inside a secondary 128³ active tile of +1, a block N
/// whose primary samples are an inactive -1 tile, two blocks from a primary leaf W, so that N is
/// no candidate while the block between them is visited and its cells use N's edges.
const CoordBBox kTiledFocus(Coord(-16, -8, -16), Coord(23, 15, -1)); ///< its leaves and small tiles
BccFloatGrid tiledBcc(unsigned seed)
{
    BccFloatGrid g = randomBcc<openvdb::FloatTree>(seed, Coord(19, 13, 11), false);
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        g.grid(l).tree().addTile(1, Coord(16, 0, -8), -1.0f, true); // beside the leaves
        g.grid(l).tree().addTile(1, Coord(-16, -8, -8), -1.0f, true);
        g.grid(l).tree().addTile(1, Coord(-16, 8, -16), -1.0f, true);
    }
    g.grid(Lattice::Secondary).tree().addTile(2, Coord(128, 0, 0), 1.0f, true);
    g.grid(Lattice::Primary).tree().addTile(1, Coord(160, 64, 64), -1.0f, false); // N
    for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j)
            for (int k = 0; k < 8; ++k)
                g.setValue(Lattice::Primary, Coord(144 + i, 64 + j, 64 + k), 1.0f); // W
    return g;
}

} // namespace

TEST(RegionExtract, EveryMethodsRegionsMergeToTheWholeMeshOnRandomFields)
{
    for (unsigned seed = 1; seed <= 2; ++seed) {
        const BccFloatGrid g = randomBcc<openvdb::FloatTree>(seed, Coord(21, 17, 13), seed == 2);
        for (Method m : bccMethods()) {
            expectRegionsMergeToTheWhole(g, 0.0, m, ExtractionOptions(),
                "seed " + std::to_string(seed), seed == 1 ? Cuts::All : Cuts::Some);
        }
    }
}

TEST(RegionExtract, ASphereThroughSamplesMergesExactlyWithTheWeldOnAndOff)
{
    // Radius 18 with T = 1: samples such as primary (18, 0, 0) lie exactly on the surface, so the
    // default weld merges points there (and the merge must weld exactly as the whole does).
    const BccFloatGrid g =
        createBccLevelSetSphere<openvdb::FloatTree>(18.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    for (Method m : bccMethods()) {
        const ExtractionResult whole = extractIsosurface(g, 0.0, m, ExtractionOptions());
        ASSERT_GT(whole.stats.weldedPoints, 0u) << methodName(m) << ": no sample on the surface";
        expectRegionsMergeToTheWhole(g, 0.0, m, ExtractionOptions(), "sphere 18 welded",
            m == Method::MT || m == Method::MMH ? Cuts::All : Cuts::Some);
        expectRegionsMergeToTheWhole(g, 0.0, m, unwelded(), "sphere 18 unwelded", Cuts::Some);
    }
}

TEST(RegionExtract, QuantisedFieldsWithSaddlesAtTheIsovalueMergeExactly)
{
    // A fifth of the samples at the isovalue: many merges, and some kept apart (saddles).
    std::uint64_t keptApart = 0;
    for (unsigned seed = 3; seed <= 5; ++seed) {
        const BccFloatGrid g = randomBcc<openvdb::FloatTree>(seed, Coord(11, 9, 10), true);
        for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
            keptApart += extractIsosurface(g, 0.0, m, ExtractionOptions()).stats.pointsKeptApart;
            expectRegionsMergeToTheWhole(
                g, 0.0, m, ExtractionOptions(), "quantised " + std::to_string(seed));
        }
    }
    EXPECT_GT(keptApart, 0u) << "no merge was undone: the test no longer covers points kept apart";
}

TEST(RegionExtract, SnappedRegionsMergeToTheSnappedWhole)
{
    const BccFloatGrid sphere =
        createBccLevelSetSphere<openvdb::FloatTree>(18.3, openvdb::Vec3d(0.0), 1.0, 3.0);
    const BccFloatGrid through =
        createBccLevelSetSphere<openvdb::FloatTree>(18.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    const BccFloatGrid quantised = randomBcc<openvdb::FloatTree>(6, Coord(11, 9, 10), true);
    for (Method m : {Method::MT, Method::MOAVG, Method::MMO, Method::MMH}) {
        for (double snap : {0.2, 0.45}) {
            const ExtractionResult whole = extractIsosurface(sphere, 0.0, m, snapping(snap));
            ASSERT_GT(whole.stats.weldedPoints, 0u) << methodName(m);
            expectRegionsMergeToTheWhole(sphere, 0.0, m, snapping(snap),
                "sphere 18.3 snap " + std::to_string(snap), Cuts::Some);
            expectRegionsMergeToTheWhole(through, 0.0, m, snapping(snap),
                "sphere 18 snap " + std::to_string(snap), Cuts::Some);
            expectRegionsMergeToTheWhole(quantised, 0.0, m, snapping(snap),
                "quantised snap " + std::to_string(snap), Cuts::Some);
        }
    }
}

TEST(RegionExtract, ActiveTilesAndTilesBesideLeavesMergeExactly)
{
    const BccFloatGrid g = tiledBcc(7);
    for (Method m : bccMethods()) {
        const ExtractionResult whole = extractIsosurface(g, 0.0, m, ExtractionOptions());
        // The primary-only tile makes blocks that only own points of their neighbours: the
        // extractor's recount, which the regions must reproduce.
        EXPECT_EQ(whole.stats.cellPasses, 3u)
            << methodName(m) << ": the recount is no longer covered";
        expectRegionsMergeToTheWhole(
            g, 0.0, m, ExtractionOptions(), "tiles", Cuts::All, kTiledFocus);
    }
}

TEST(RegionExtract, ASurfaceWrappingA128CubedTileMergesExactly)
{
    // A 128³ active tile of -1 in a background of +1 beside random leaves: the surface wraps the
    // tile's border, and boxes of 48 × 37 × 48 anchors cut through the tile.
    BccFloatGrid g = randomBcc<openvdb::FloatTree>(14, Coord(9, 8, 7), false);
    for (Lattice l : {Lattice::Primary, Lattice::Secondary})
        g.grid(l).tree().addTile(2, Coord(128, 0, 0), -1.0f, true);
    const CoordBBox domain = regionDomain(g, Method::MMH);
    EXPECT_GE(domain.max().x(), 255);
    const ExtractionResult whole = extractIsosurface(g, 0.0, Method::MMH, ExtractionOptions());
    std::vector<RegionMesh> regions;
    const std::vector<CoordBBox> boxes = partitionRegion(domain, Coord(48, 37, 48));
    for (const CoordBBox& b : boxes)
        regions.push_back(extractRegion(g, b, 0.0, Method::MMH, ExtractionOptions()));
    checkAndMerge(boxes, std::move(regions), whole, "128³ tile mmh, boxes of 48");
}

TEST(RegionExtract, BoundaryRulesMergeExactly)
{
    const BccFloatGrid g = randomBcc<openvdb::FloatTree>(8, Coord(13, 12, 11), false);
    for (Boundary b : {Boundary::AllActive, Boundary::AllPrimaryActive}) {
        ExtractionOptions o;
        o.boundary = b;
        for (Method m : {Method::MT, Method::MMO, Method::MMH}) {
            expectRegionsMergeToTheWhole(g, 0.0, m, o, std::string("boundary ") + boundaryName(b));
        }
    }
}

TEST(RegionExtract, DoubleGridsMergeExactly)
{
    const BccDoubleGrid g = randomBcc<openvdb::DoubleTree>(9, Coord(15, 10, 9), false);
    for (Method m : {Method::MT, Method::MMH})
        expectRegionsMergeToTheWhole(g, 0.0, m, ExtractionOptions(), "double");
    const BccDoubleGrid sphere =
        createBccLevelSetSphere<openvdb::DoubleTree>(18.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    expectRegionsMergeToTheWhole(sphere, 0.0, Method::MMO, ExtractionOptions(), "double sphere");
}

TEST(RegionExtract, MarchingCubesRegionsMergeExactlyOnCartesianGrids)
{
    // Random samples (odd extents, off the origin), a level set through samples (radius 14, the
    // weld), snapped, and tiles beside and around leaves.
    std::mt19937 rng(10);
    std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
    openvdb::FloatGrid::Ptr random = openvdb::FloatGrid::create(1.0f);
    random->setTransform(openvdb::math::Transform::createLinearTransform(0.7));
    for (int i = -5; i < 14; ++i)
        for (int j = -9; j < 6; ++j)
            for (int k = 3; k < 16; ++k)
                random->tree().setValue(Coord(i, j, k), uni(rng));
    expectCubeRegionsMergeToTheWhole(*random, 0.0, ExtractionOptions(), "random");
    random->tree().addTile(1, Coord(16, -8, 8), -1.0f, true);
    random->tree().addTile(2, Coord(128, 0, 0), -1.0f, true);
    expectCubeRegionsMergeToTheWhole(*random, 0.0, ExtractionOptions(), "random with tiles",
        CoordBBox(Coord(-5, -9, 3), Coord(23, 5, 15)));

    const openvdb::FloatGrid::Ptr sphere =
        createCartesianLevelSetSphere(14.0f, openvdb::Vec3f(0.0f), 1.0f, 3.0f);
    ASSERT_GT(marchingCubes(*sphere, 0.0, ExtractionOptions()).stats.weldedPoints, 0u);
    expectCubeRegionsMergeToTheWhole(*sphere, 0.0, ExtractionOptions(), "sphere 14");
    expectCubeRegionsMergeToTheWhole(*sphere, 0.0, unwelded(), "sphere 14 unwelded");
    expectCubeRegionsMergeToTheWhole(*sphere, 0.0, snapping(0.3), "sphere 14 snap 0.3");
}

TEST(RegionExtract, ARegionWithoutSurfaceOrOutsideTheDataIsEmpty)
{
    const BccFloatGrid g =
        createBccLevelSetSphere<openvdb::FloatTree>(18.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    // Inside the sphere (no surface within a cell's reach), far outside, and beyond the index
    // range.
    for (const CoordBBox& b : {CoordBBox(Coord(-5), Coord(5)), CoordBBox(Coord(1000), Coord(1100)),
             CoordBBox(Coord(-(1 << 30)), Coord(-(1 << 29)))}) {
        const RegionMesh r = extractRegion(g, b, 0.0, Method::MMH, ExtractionOptions());
        EXPECT_TRUE(r.mesh.empty()) << b;
        EXPECT_TRUE(r.mesh.points.empty()) << b;
        EXPECT_TRUE(r.pointKeys.empty()) << b;
        EXPECT_EQ(r.stats.cellsIntersected, 0u) << b;
    }
    // The infinite box is the whole volume.
    const ExtractionResult whole = extractIsosurface(g, 0.0, Method::MT, ExtractionOptions());
    std::vector<RegionMesh> all;
    all.push_back(extractRegion(g, CoordBBox::inf(), 0.0, Method::MT, ExtractionOptions()));
    const ExtractionResult merged = mergeRegionMeshes(std::move(all));
    EXPECT_EQ(firstDifference(merged.mesh.points, whole.mesh.points), "");
    EXPECT_EQ(firstDifference(merged.mesh.triangles, whole.mesh.triangles), "");
    // An isovalue outside the data, and no parts at all.
    EXPECT_TRUE(
        extractRegion(g, CoordBBox(Coord(-30), Coord(30)), 100.0, Method::MT, ExtractionOptions())
            .mesh.empty());
    EXPECT_TRUE(mergeRegionMeshes({}).mesh.points.empty());
    // An empty volume has an empty domain.
    EXPECT_TRUE(regionDomain(BccFloatGrid(), Method::MT).empty());
}

TEST(RegionExtract, BadRegionsAndMismatchedPartsAreRefusedWithAClearMessage)
{
    const BccFloatGrid g = randomBcc<openvdb::FloatTree>(11, Coord(9), false);
    auto message = [](auto&& fn) -> std::string {
        try {
            fn();
        } catch (const openvdb::ValueError& e) {
            return e.what();
        }
        return "(nothing thrown)";
    };
    const std::string inverted = message([&] {
        extractRegion(
            g, CoordBBox(Coord(4, 0, 0), Coord(3, 9, 9)), 0.0, Method::MT, ExtractionOptions());
    });
    EXPECT_NE(inverted.find("is empty: its minimum exceeds its maximum"), std::string::npos)
        << inverted;
    EXPECT_NE(message([&] {
        marchingCubesRegion(g.primary(), CoordBBox(), 0.0, ExtractionOptions());
    }).find("is empty"),
        std::string::npos);
    EXPECT_NE(message([&] {
        extractRegion(g, CoordBBox(Coord(0), Coord(3)), 0.0, Method::MC, ExtractionOptions());
    }).find("meshes Cartesian grids"),
        std::string::npos);
    ExtractionOptions normals;
    normals.gradientNormals = true;
    EXPECT_NE(message([&] {
        extractRegion(g, CoordBBox(Coord(0), Coord(3)), 0.0, Method::MT, normals);
    }).find("gradient normals"),
        std::string::npos);
    ExtractionOptions badSnap;
    badSnap.snap = 0.5;
    EXPECT_NE(message([&] {
        extractRegion(g, CoordBBox(Coord(0), Coord(3)), 0.0, Method::MT, badSnap);
    }).find("snap"),
        std::string::npos);
    EXPECT_NE(message([&] {
        partitionRegion(CoordBBox(Coord(0), Coord(9)), Coord(4, 0, 4));
    }).find("at least 1"),
        std::string::npos);
    // Parts of different isovalues, methods or settings do not merge.
    const CoordBBox a(Coord(-8), Coord(0)), b(Coord(1, -8, -8), Coord(8));
    auto parts = [&](double isoB, Method mB, const ExtractionOptions& oB) {
        std::vector<RegionMesh> p;
        p.push_back(extractRegion(g, a, 0.0, Method::MT, ExtractionOptions()));
        p.push_back(extractRegion(g, b, isoB, mB, oB));
        return p;
    };
    EXPECT_NE(message([&] {
        mergeRegionMeshes(parts(0.1, Method::MT, ExtractionOptions()));
    }).find("cannot merge"),
        std::string::npos);
    EXPECT_NE(message([&] {
        mergeRegionMeshes(parts(0.0, Method::MMH, ExtractionOptions()));
    }).find("cannot merge"),
        std::string::npos);
    EXPECT_NE(
        message([&] { mergeRegionMeshes(parts(0.0, Method::MT, unwelded())); }).find("weld off"),
        std::string::npos);
    // The same edge at two positions: not from the same volume.
    BccFloatGrid other = g.deepCopy();
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        for (auto it = other.grid(l).tree().beginValueOn(); it; ++it)
            it.setValue(*it * 0.5f + 0.1f);
    }
    std::vector<RegionMesh> mixed;
    mixed.push_back(extractRegion(g, a, 0.0, Method::MT, ExtractionOptions()));
    mixed.push_back(extractRegion(other, b, 0.0, Method::MT, ExtractionOptions()));
    EXPECT_NE(
        message([&] { mergeRegionMeshes(std::move(mixed)); }).find("not from the same volume"),
        std::string::npos);
}

TEST(RegionExtract, KeysNameTheirEdgeAndPartitionsTileTheirDomain)
{
    // Each point lies on the edge its key names: between the edge's two samples.
    const BccFloatGrid g = randomBcc<openvdb::FloatTree>(12, Coord(10, 9, 8), false);
    const RegionMesh r = extractRegion(
        g, CoordBBox(Coord(-3, -1, -9), Coord(2, 4, -4)), 0.0, Method::MMH, ExtractionOptions());
    ASSERT_FALSE(r.mesh.points.empty());
    for (size_t i = 0; i < r.pointKeys.size(); ++i) {
        const Coord c = regionKeySample(r.pointKeys[i]);
        const int slot = regionKeySlot(r.pointKeys[i]);
        ASSERT_GE(slot, 0);
        ASSERT_LT(slot, 14);
        openvdb::Vec3d a = c.asVec3d(), b = c.asVec3d();
        if (slot < 6) {
            if (slot >= 3) a += openvdb::Vec3d(0.5), b += openvdb::Vec3d(0.5);
            b[slot % 3] += 1.0;
        } else {
            const int d = slot - 6;
            b = c.asVec3d() - openvdb::Vec3d(d & 1, (d >> 1) & 1, (d >> 2) & 1) +
                openvdb::Vec3d(0.5);
        }
        const openvdb::Vec3d p =
            g.primary().transform().worldToIndex(openvdb::Vec3d(r.mesh.points[i]));
        // p = a + t (b - a), 0 <= t <= 1, to float accuracy.
        const openvdb::Vec3d ab = b - a;
        const double t = (p - a).dot(ab) / ab.lengthSqr();
        EXPECT_GE(t, -1e-5);
        EXPECT_LE(t, 1.0 + 1e-5);
        EXPECT_LT((a + t * ab - p).length(), 1e-4) << "point " << i;
    }
    // A partition tiles its domain: every anchor in exactly one box.
    const CoordBBox domain(Coord(-7, 2, 5), Coord(12, 9, 5));
    const std::vector<CoordBBox> boxes = partitionRegion(domain, Coord(6, 3, 4));
    EXPECT_EQ(boxes.size(), 4u * 3u * 1u);
    std::uint64_t volume = 0;
    for (const CoordBBox& b : boxes) {
        EXPECT_TRUE(domain.isInside(b));
        volume += b.volume();
    }
    EXPECT_EQ(volume, domain.volume());
    EXPECT_TRUE(partitionRegion(CoordBBox(), Coord(4)).empty());
}

TEST(RegionExtract, ARegionIsTheSameForAnyThreadCount)
{
    const BccFloatGrid g = randomBcc<openvdb::FloatTree>(13, Coord(30, 20, 17), false);
    const CoordBBox box(Coord(-2, 1, -9), Coord(13, 11, 3));
    ExtractionOptions one, two;
    one.threads = 1;
    two.threads = 2;
    for (Method m : {Method::MT, Method::MMH}) {
        const RegionMesh a = extractRegion(g, box, 0.0, m, one),
                         b = extractRegion(g, box, 0.0, m, two);
        EXPECT_EQ(a.mesh.points, b.mesh.points);
        EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
        EXPECT_EQ(a.pointKeys, b.pointKeys);
        EXPECT_EQ(a.triangleAnchors, b.triangleAnchors);
        EXPECT_TRUE(a.samplePoints == b.samplePoints);
    }
}

TEST(RegionExtract, TheToolMeshedInChunksWritesTheSamePlyByteForByte)
{
    // vdb_bcc -mesh chunk=N meshes boxes of N³ anchors and merges them: the PLY (points, normals
    // from the volume, triangles) is the one the whole extraction writes, byte for byte.
    using namespace bccvdb::testutil;
    const TempDir dir("chunk");
    const std::string sphere = "-sphere radius=18 voxel=0.7071067811865476 lattice=bcc";
    const std::string ml = "-ml dim=24 lattice=cartesian";
    for (const auto& [volume, mesh] :
        std::vector<std::pair<std::string, std::string>>{{sphere, "-mesh method=mmh"},
            {sphere, "-mesh method=mt snap=0.3"}, {sphere, "-mesh method=mmo weld=off"},
            {ml, "-mesh method=mc iso=0.5"}, {ml, "-mesh method=mc iso=0.5 snap=0.2"}}) {
        const ToolRun whole = runToolWords(dir, volume + " " + mesh + " -write whole.ply");
        ASSERT_EQ(whole.exitCode, 0) << whole.err;
        for (int chunk : {5, 16}) {
            const ToolRun chunked = runToolWords(dir,
                volume + " " + mesh + " chunk=" + std::to_string(chunk) + " -write chunked.ply");
            ASSERT_EQ(chunked.exitCode, 0) << chunked.err;
            const std::string a = readText(dir.file("whole.ply")),
                              b = readText(dir.file("chunked.ply"));
            EXPECT_GT(a.size(), 1000u);
            EXPECT_TRUE(a == b) << volume << " " << mesh << " chunk=" << chunk
                                << ": the PLY files differ";
        }
    }
    const ToolRun bad = runToolWords(dir, sphere + " -mesh chunk=-3");
    EXPECT_EQ(bad.exitCode, 2);
    EXPECT_CONTAINS(bad.err, "chunk=-3");
}

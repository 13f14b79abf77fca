// partition_study: the MPI tool's slab partitioner (SlabPartition.h) on the leaf topology of a
// level-set sphere far too large to build, for many ranks (issue 14, part 4): the balance (the
// most leaves a rank gets over the mean) and the seam bytes each rank exchanges.
//
// usage: partition_study [radius=8000] [ranks=16,256,4096] [check=300.3]
//
// The topology: which 8³ leaves of each BCC lattice hold a sample of the band |d - r| < 3 of
// createBccLevelSetSphere(), decided per leaf from the range of distances over its box (so only
// the leaves are counted, per column of leaves along x, never a value). The model is checked
// against createBccLevelSetSphere()'s own leaves at radius `check` (printed).
// The seam: vdb_bcc_mpi exchanges 16 bytes per request or reply of a point that a triangle
// on one side of a cut uses on the other (a key sent, an index back; each rank asks and is
// asked). Counted with the real code (extractRegion(), meshColumns()) at a cut through the middle
// of a sphere of radius `check`, per leaf of the two columns of leaves beside the cut, then
// scaled by each rank's cuts' seam leaves in the large topology: a model, labelled as such.
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/core/TreeMemory.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/extract/Region.h>
#include <bccvdb/extract/RegionColumns.h>
#include <bccvdb/outofcore/SlabPartition.h>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace {

using namespace bccvdb;

constexpr double kHalfWidth = 3.0; // vdb_bcc -sphere's band, in lattice spacings

std::int64_t floorDiv(std::int64_t a, std::int64_t b)
{
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/// Leaves per column of leaves along x of one lattice of a sphere of radius @a r centred at
/// @a c (index space): the leaves whose box's distances from the centre meet (r - w, r + w).
std::map<int, std::uint64_t> shellLeafColumns(double r, const openvdb::Vec3d& c, double w)
{
    const double ro = r + w, ri = r - w;
    std::map<int, std::uint64_t> columns;
    const std::int64_t b0 = floorDiv(std::int64_t(std::floor(c.x() - ro)), 8), b1 = floorDiv(std::int64_t(std::ceil(c.x() + ro)), 8);
    const std::int64_t y0 = floorDiv(std::int64_t(std::floor(c.y() - ro)), 8), y1 = floorDiv(std::int64_t(std::ceil(c.y() + ro)), 8);
    auto nearFar = [](double lo, double hi, double centre, double& near, double& far) {
        near = std::max({0.0, lo - centre, centre - hi});
        far = std::max(std::abs(lo - centre), std::abs(hi - centre));
    };
    for (std::int64_t bx = b0; bx <= b1; ++bx) {
        double qx, Qx;
        nearFar(8.0 * bx, 8.0 * bx + 7.0, c.x(), qx, Qx);
        std::uint64_t n = 0;
        for (std::int64_t by = y0; by <= y1; ++by) {
            double qy, Qy;
            nearFar(8.0 * by, 8.0 * by + 7.0, c.y(), qy, Qy);
            const double q2 = qx * qx + qy * qy, Q2 = Qx * Qx + Qy * Qy;
            if (q2 >= ro * ro) continue;
            // Leaves of the column whose nearest sample lies inside the outer sphere: z-boxes
            // [8 bz, 8 bz + 7] within h of the centre's z.
            const double h = std::sqrt(ro * ro - q2);
            const std::int64_t z0 = std::int64_t(std::floor((c.z() - h - 7.0) / 8.0)) + 1;
            const std::int64_t z1 = std::int64_t(std::ceil((c.z() + h) / 8.0)) - 1;
            if (z1 < z0) continue;
            std::int64_t count = z1 - z0 + 1;
            // Less those whose farthest sample lies inside the inner sphere (no band sample).
            if (ri > 0 && Q2 < ri * ri) {
                const double g = std::sqrt(ri * ri - Q2);
                const std::int64_t i0 = std::int64_t(std::ceil((c.z() - g) / 8.0));
                const std::int64_t i1 = std::int64_t(std::floor((c.z() + g - 7.0) / 8.0));
                if (i1 >= i0) count -= std::min(i1, z1) - std::max(i0, z0) + 1;
            }
            n += std::uint64_t(std::max<std::int64_t>(count, 0));
        }
        if (n > 0) columns[int(bx)] += n;
    }
    return columns;
}

/// Both lattices of createBccLevelSetSphere(radius, 0, 1, 3): the secondary's samples lie half a
/// spacing further, so its centre lies at -0.5 in its index space.
std::vector<std::pair<int, std::uint64_t>> sphereLeafColumns(double radius)
{
    std::map<int, std::uint64_t> sum = shellLeafColumns(radius, openvdb::Vec3d(0.0), kHalfWidth);
    for (const auto& [bx, n] : shellLeafColumns(radius, openvdb::Vec3d(-0.5), kHalfWidth)) sum[bx] += n;
    return {sum.begin(), sum.end()};
}

std::uint64_t total(const std::vector<std::pair<int, std::uint64_t>>& columns)
{
    std::uint64_t t = 0;
    for (const auto& c : columns) t += c.second;
    return t;
}

std::uint64_t leavesIn(const std::vector<std::pair<int, std::uint64_t>>& columns, std::int64_t bx)
{
    auto it = std::lower_bound(columns.begin(), columns.end(), std::make_pair(int(bx), std::uint64_t(0)));
    return it != columns.end() && it->first == bx ? it->second : 0;
}

std::vector<int> parseList(const std::string& s)
{
    std::vector<int> out;
    size_t at = 0;
    while (at <= s.size()) {
        const size_t comma = s.find(',', at);
        out.push_back(std::atoi(s.substr(at, comma - at).c_str()));
        if (comma == std::string::npos) break;
        at = comma + 1;
    }
    return out;
}

int study(double radius, double check, const std::vector<int>& rankCounts);

} // namespace

int main(int argc, char** argv)
{
    double radius = 8000, check = 300.3; // off the samples: every plane can be cut
    std::vector<int> rankCounts = {16, 256, 4096};
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a.rfind("radius=", 0) == 0) radius = std::atof(a.c_str() + 7);
        else if (a.rfind("ranks=", 0) == 0) rankCounts = parseList(a.substr(6));
        else if (a.rfind("check=", 0) == 0) check = std::atof(a.c_str() + 6);
        else {
            std::fprintf(stderr, "usage: partition_study [radius=8000] [ranks=16,256,4096] [check=300.3]\n");
            return 2;
        }
    }
    openvdb::initialize();
    try {
        return study(radius, check, rankCounts);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "partition_study: %s\n", e.what());
        return 1;
    }
}

namespace {

int study(double radius, double check, const std::vector<int>& rankCounts)
{
    // 1. The model against the real sphere's leaves, column by column.
    const BccFloatGrid real = createBccLevelSetSphere<openvdb::FloatTree>(check, openvdb::Vec3d(0.0), 1.0, kHalfWidth);
    std::map<int, std::uint64_t> realColumns;
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        for (auto it = real.grid(l).tree().cbeginLeaf(); it; ++it) realColumns[it->origin().x() >> 3] += 1;
    }
    const std::vector<std::pair<int, std::uint64_t>> model = sphereLeafColumns(check);
    std::uint64_t realTotal = 0, worstColumn = 0;
    for (const auto& [bx, n] : realColumns) {
        realTotal += n;
        const std::uint64_t m = leavesIn(model, bx);
        worstColumn = std::max(worstColumn, m > n ? m - n : n - m);
    }
    std::printf("topology model at radius %.0f: %llu leaves against createBccLevelSetSphere's %llu (%+.2f%%), "
                "worst column off by %llu leaves\n",
        check, (unsigned long long)total(model), (unsigned long long)realTotal,
        100.0 * (double(total(model)) - double(realTotal)) / double(realTotal), (unsigned long long)worstColumn);

    // 2. Seam bytes per leaf beside a cut, with the real code at x = 0 of that sphere.
    const Method m = Method::MMH;
    const openvdb::CoordBBox domain = regionDomain(real, m);
    std::vector<RegionMesh> slabs;
    for (int x = -32; x < 32; x += 8) {
        openvdb::CoordBBox box = domain;
        box.min().setX(x);
        box.max().setX(x + 7);
        slabs.push_back(extractRegion(real, box, 0.0, m, {}));
    }
    const std::vector<std::int64_t> planes = {-2, 0, 2};
    const MeshColumns left = meshColumns(slabs, -2, 0), right = meshColumns(slabs, 0, 2);
    std::set<std::uint64_t> askedLeft, askedRight;
    for (std::uint64_t k : left.foreignKeys)
        if (stretchOfPointKey(planes, k) == 1) askedLeft.insert(k);
    for (std::uint64_t k : right.foreignKeys)
        if (stretchOfPointKey(planes, k) == 0) askedRight.insert(k);
    const double seamBytes = 16.0 * 2.0 * double(askedLeft.size() + askedRight.size()); // each side: asks, answers
    const double seamLeaves = double(leavesIn(model, -1) + leavesIn(model, 0));
    const double bytesPerSeamLeaf = seamBytes / 2.0 / seamLeaves; // per rank at the cut
    std::printf("seam at x = 0 of radius %.0f (mmh): %zu + %zu points asked across, %.0f bytes exchanged by each "
                "of the two ranks, %.1f bytes per leaf of the two columns beside the cut\n",
        check, askedLeft.size(), askedRight.size(), seamBytes / 2.0, bytesPerSeamLeaf);

    // 3. The large sphere's topology and the partitions.
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<std::pair<int, std::uint64_t>> columns = sphereLeafColumns(radius);
    const double topologySeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::uint64_t leaves = total(columns);
    const double valueBytes = double(leaves) * double(TreeNodeBytes<openvdb::FloatTree>::leaf);
    const std::int64_t begin = columns.front().first, end = std::int64_t(columns.back().first) + 1;
    std::printf("\nradius %.0f: %llu leaves on both lattices in %lld columns along x (counted in %.2f s; their "
                "float leaves would take %.1f GB)\n",
        radius, (unsigned long long)leaves, (long long)(end - begin), topologySeconds, valueBytes / 1e9);
    std::printf("%8s %12s %12s %10s %8s %14s %14s %10s\n", "ranks", "mean leaves", "most leaves", "most/mean",
        "empty", "seam B most", "seam B mean", "seconds");
    for (int n : rankCounts) {
        const auto t1 = std::chrono::steady_clock::now();
        const SlabPartition p = partitionColumns(columns, begin, end, n);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
        std::uint64_t most = 0;
        int empty = 0;
        double seamMost = 0, seamSum = 0;
        for (int r = 0; r < n; ++r) {
            most = std::max(most, p.leaves[size_t(r)]);
            empty += p.leaves[size_t(r)] == 0 ? 1 : 0;
            double seam = 0;
            for (std::int64_t c : {p.begins[size_t(r)], p.begins[size_t(r) + 1]}) {
                const std::int64_t bx = c >> 3;
                if (bx <= begin || bx >= end || p.leaves[size_t(r)] == 0) continue;
                seam += bytesPerSeamLeaf * double(leavesIn(columns, bx - 1) + leavesIn(columns, bx));
            }
            seamMost = std::max(seamMost, seam);
            seamSum += seam;
        }
        std::printf("%8d %12.0f %12llu %10.3f %8d %14.0f %14.0f %10.4f\n", n, double(leaves) / n, (unsigned long long)most,
            p.imbalance(), empty, seamMost, seamSum / n, seconds);
    }
    std::printf("\nmost/mean: the largest rank's leaves over the mean; empty: ranks given no leaves (slabs are whole "
                "columns of leaves, %lld of them here); seam B: a model (bytes per seam leaf measured above, times "
                "the leaves beside each rank's cuts)\n",
        (long long)(end - begin));
    return 0;
}

} // namespace

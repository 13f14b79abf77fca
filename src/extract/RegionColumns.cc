// RegionColumns.cc: a stretch of the mesh between two cut planes (RegionColumns.h,
// docs/regions.md "Many machines"). The same trimming and keyed merge as the streamed merge
// (RegionStream.cc), for one stretch whose both ends are known.
#include "RegionMerge.h"

#include <bccvdb/extract/RegionColumns.h>

#include <algorithm>
#include <sstream>
#include <string>

namespace bccvdb {

using namespace detail;

namespace {

/// How far beyond a plane the slabs must reach to hold every record near it: the band, and the
/// cells that make a point there (within two indices of its sample), rounded up to a block.
constexpr std::int64_t kCutReach = kRegionFreeBand + 8;
static_assert(kCutReach == kRegionCutReach, "RegionColumns.h says how far slabs must reach");

/// Refuse slabs that do not follow each other along x with the same y and z, or that disagree
/// on the settings.
void checkSlabs(const std::vector<RegionMesh>& slabs)
{
    for (size_t i = 0; i < slabs.size(); ++i) {
        checkRegionMesh(slabs[i], slabs.front(), i);
        if (i == 0) continue;
        const openvdb::CoordBBox &a = slabs[i - 1].region, &b = slabs[i].region;
        std::ostringstream os;
        if (std::int64_t(b.min().x()) != std::int64_t(a.max().x()) + 1) {
            os << "the slabs of a mesh's stretch must follow each other along x: " << b << " after " << a;
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
        if (b.min().y() != a.min().y() || b.max().y() != a.max().y() || b.min().z() != a.min().z() ||
            b.max().z() != a.max().z()) {
            os << "the slabs of a mesh's stretch must span the same y and z: " << b << " after " << a;
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
    }
}

/// Whether the slabs hold the anchors from @a x0 to @a x1 (inclusive, along x).
bool reaches(const std::vector<RegionMesh>& slabs, std::int64_t x0, std::int64_t x1)
{
    return !slabs.empty() && std::int64_t(slabs.front().region.min().x()) <= x0 &&
           std::int64_t(slabs.back().region.max().x()) >= x1;
}

/// No record of the slabs names a sample within the band of the plane x = 8 @a blockX.
bool isFree(const std::vector<std::vector<int>>& recordX, std::int64_t blockX)
{
    const std::int64_t lo = blockX * 8 - kRegionFreeBand, hi = blockX * 8 + kRegionFreeBand;
    for (const std::vector<int>& x : recordX) {
        auto it = std::lower_bound(x.begin(), x.end(), lo);
        if (it != x.end() && *it <= hi) return false;
    }
    return true;
}

std::vector<std::vector<int>> recordsOf(const std::vector<RegionMesh>& slabs)
{
    std::vector<std::vector<int>> x;
    for (const RegionMesh& s : slabs) x.push_back(regionRecordX(s));
    return x;
}

} // namespace

std::vector<std::int64_t> regionCutPlanes(
    const std::vector<RegionMesh>& slabs, std::int64_t fromBlock, std::int64_t toBlock)
{
    checkSlabs(slabs);
    std::vector<std::int64_t> planes;
    if (fromBlock > toBlock) return planes;
    if (!reaches(slabs, fromBlock * 8 - kCutReach, toBlock * 8 + kCutReach - 1)) {
        std::ostringstream os;
        os << "to find where a mesh can be cut between x = " << fromBlock * 8 << " and " << toBlock * 8
           << ", its slabs must hold the anchors " << kCutReach << " indices beyond (they hold "
           << (slabs.empty() ? std::string("none") : "x " + std::to_string(slabs.front().region.min().x()) + " to " +
                                                         std::to_string(slabs.back().region.max().x()))
           << ")";
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    const std::vector<std::vector<int>> recordX = recordsOf(slabs);
    for (std::int64_t k = fromBlock; k <= toBlock; ++k) {
        if (isFree(recordX, k)) planes.push_back(k);
    }
    return planes;
}

int stretchOfPointKey(const std::vector<std::int64_t>& planes, std::uint64_t key)
{
    // The last plane whose first key is at most @a key; empty stretches (equal planes) are
    // skipped, since upper_bound passes every plane with that first key.
    auto it = std::upper_bound(planes.begin(), planes.end(), key,
        [](std::uint64_t k, std::int64_t plane) { return k < pointKeyFloor(plane); });
    if (it == planes.begin() || it == planes.end()) return -1;
    return int(it - planes.begin()) - 1;
}

MeshColumns meshColumns(std::vector<RegionMesh> slabs, std::int64_t b, std::int64_t e, int threads)
{
    if (b > e) OPENVDB_THROW(openvdb::ValueError, "a mesh's stretch must not end (block " << e << ") before it begins (" << b << ")");
    checkSlabs(slabs);
    MeshColumns out;
    out.beginBlock = b;
    out.endBlock = e;
    if (b == e) return out;
    // Every column must meet the slabs (the last one may end inside its column, at the domain's
    // end).
    if (!reaches(slabs, b * 8, e * 8 - 8)) {
        std::ostringstream os;
        os << "the slabs do not hold the mesh's stretch x = " << b * 8 << " to " << e * 8 - 1;
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    // The ends must be cut planes wherever the slabs can tell (the check inside the mechanism:
    // a caller that cuts elsewhere gets an error, not a subtly different weld).
    const std::vector<std::vector<int>> recordX = recordsOf(slabs);
    for (std::int64_t plane : {b, e}) {
        if (reaches(slabs, plane * 8 - kCutReach, plane * 8 + kCutReach - 1) && !isFree(recordX, plane)) {
            std::ostringstream os;
            os << "the mesh cannot be cut at x = " << plane * 8 << ": points on, or snapped onto, samples lie within "
               << kRegionFreeBand << " indices of it (regionCutPlanes() gives the planes it can be cut at)";
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
    }

    // The columns with one block of context on each side (as the streamed merge): every
    // triangle at a point of the stretch is there, and no weld decision near the context's outer
    // ends reaches the stretch (its ends are cut planes).
    std::vector<RegionMesh> parts;
    for (RegionMesh& s : slabs) {
        const openvdb::CoordBBox r = s.region;
        const bool inside = std::int64_t(r.min().x()) >= b * 8 && std::int64_t(r.max().x()) < e * 8;
        if (inside) addCellWork(out.stats, s.stats);
        if (std::int64_t(r.max().x()) < (b - 1) * 8 || std::int64_t(r.min().x()) >= (e + 1) * 8) continue;
        // A slab inside the stretch goes to the merge whole: its points all lie within one
        // index of it, and every triangle that uses one is in the merge too (no trimming could
        // drop anything), so it is moved, not copied.
        if (inside) {
            parts.push_back(std::move(s));
        } else {
            parts.push_back(trimRegionMesh(s, b - 1, e + 1));
        }
        s = RegionMesh(); // what is left of the slab goes now
    }
    MergedColumns mc = mergeColumns(parts, b, e, threads);
    ExtractionResult& merged = mc.merged;
    MergedRegionKeys& keys = mc.keys;
    const std::vector<std::uint64_t>& pk = keys.pointKeys;
    const size_t i0 = mc.pointsBegin, i1 = mc.pointsEnd, t0 = mc.trianglesBegin, t1 = mc.trianglesEnd;
    // The stretch's own, in place (the merged mesh is most of it: no copy beside it).
    std::vector<openvdb::Vec3I>& tris = merged.mesh.triangles;
    for (size_t t = t0; t < t1; ++t) {
        openvdb::Vec3I& tri = tris[t];
        for (int k = 0; k < 3; ++k) {
            if (tri[k] >= i0 && tri[k] < i1) {
                tri[k] -= openvdb::Index32(i0);
            } else {
                out.foreignKeys.push_back(pk[tri[k]]);
                tri[k] = MeshColumns::kForeignCorner;
            }
        }
    }
    tris.erase(tris.begin() + std::ptrdiff_t(t1), tris.end());
    tris.erase(tris.begin(), tris.begin() + std::ptrdiff_t(t0));
    out.triangles = std::move(tris);
    std::vector<openvdb::Vec3s>& points = merged.mesh.points;
    points.erase(points.begin() + std::ptrdiff_t(i1), points.end());
    points.erase(points.begin(), points.begin() + std::ptrdiff_t(i0));
    out.points = std::move(points);
    keys.pointKeys.erase(keys.pointKeys.begin() + std::ptrdiff_t(i1), keys.pointKeys.end());
    keys.pointKeys.erase(keys.pointKeys.begin(), keys.pointKeys.begin() + std::ptrdiff_t(i0));
    out.pointKeys = std::move(keys.pointKeys);
    out.stats.points = i1 - i0;
    out.stats.triangles = t1 - t0;
    out.stats.weldedPoints = mc.weld.weldedPoints;
    out.stats.weldedTriangles = mc.weld.weldedTriangles;
    out.stats.pointsKeptApart = mc.weld.pointsKeptApart;
    return out;
}

} // namespace bccvdb

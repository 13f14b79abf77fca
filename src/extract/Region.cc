// Region.cc: merging region meshes into the whole volume's mesh, the ownership rule and the
// domain a partition covers (Region.h, docs/regions.md). The regions themselves are extracted by
// the extractor's own passes (Extract.cc, extractRegion()).
#include "HugePages.h"
#include "RegionKeys.h"
#include "RegionMerge.h"
#include "SampleSnap.h"
#include "SampleWeld.h"

#include <bccvdb/core/CaseTables.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/extract/Region.h>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

namespace bccvdb {

using namespace detail;

openvdb::Coord regionKeySample(std::uint64_t key)
{
    Coord c;
    int slot = 0;
    decodeRegionEdgeKey(key, c, slot);
    return c;
}

int regionKeySlot(std::uint64_t key)
{
    Coord c;
    int slot = 0;
    decodeRegionEdgeKey(key, c, slot);
    return slot;
}

int regionOwnerOfKey(const std::vector<openvdb::CoordBBox>& partition, std::uint64_t key)
{
    const Coord c = regionKeySample(key);
    for (size_t i = 0; i < partition.size(); ++i) {
        if (partition[i].isInside(c)) return int(i);
    }
    return -1;
}

std::vector<openvdb::CoordBBox> partitionRegion(
    const openvdb::CoordBBox& domain, const openvdb::Coord& size)
{
    if (size.x() < 1 || size.y() < 1 || size.z() < 1) {
        std::ostringstream os;
        os << "a region's size must be at least 1 on every axis, not " << size;
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    std::vector<openvdb::CoordBBox> out;
    if (domain.empty()) return out;
    std::int64_t n[3];
    for (int a = 0; a < 3; ++a) {
        const std::int64_t extent = std::int64_t(domain.max()[a]) - domain.min()[a] + 1;
        n[a] = (extent + size[a] - 1) / size[a];
    }
    if (n[0] * n[1] * n[2] > (std::int64_t(1) << 31)) {
        std::ostringstream os;
        os << "partitioning " << domain << " into regions of " << size << " anchors would make "
           << n[0] * n[1] * n[2] << " regions (at most 2^31)";
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    out.reserve(size_t(n[0] * n[1] * n[2]));
    for (std::int64_t i = 0; i < n[0]; ++i) {
        for (std::int64_t j = 0; j < n[1]; ++j) {
            for (std::int64_t k = 0; k < n[2]; ++k) {
                const std::int64_t idx[3] = {i, j, k};
                Coord lo, hi;
                for (int a = 0; a < 3; ++a) {
                    const std::int64_t l = domain.min()[a] + idx[a] * size[a];
                    lo[a] = int(l);
                    hi[a] = int(std::min<std::int64_t>(l + size[a] - 1, domain.max()[a]));
                }
                out.emplace_back(lo, hi);
            }
        }
    }
    return out;
}

namespace {

/// The anchors whose cells can read a sample of @a box (one lattice's active samples), given
/// the offsets [@a lo, @a hi] of the cells' vertices on that lattice: anchor + offset in box.
openvdb::CoordBBox anchorsReading(const openvdb::CoordBBox& box, const Coord& lo, const Coord& hi)
{
    if (box.empty()) return openvdb::CoordBBox();
    return openvdb::CoordBBox(box.min() - hi, box.max() - lo);
}

/// The offsets of a method's cell vertices on one lattice; false when it has none there.
bool vertexOffsets(Method method, Lattice lattice, Coord& lo, Coord& hi)
{
    bool any = false;
    lo = Coord(std::numeric_limits<int>::max());
    hi = Coord(std::numeric_limits<int>::min());
    for (const CellDefinition& cell : methodCells(method).cells) {
        for (const Sample& s : cell.vertices) {
            if (s.lattice != lattice) continue;
            any = true;
            lo = Coord::minComponent(lo, s.ijk);
            hi = Coord::maxComponent(hi, s.ijk);
        }
    }
    return any;
}

openvdb::CoordBBox grownByOne(openvdb::CoordBBox box)
{
    if (!box.empty()) box.expand(1);
    return box;
}

} // namespace

openvdb::CoordBBox regionDomain(
    const openvdb::CoordBBox& primaryActive, const openvdb::CoordBBox& secondaryActive, Method method)
{
    openvdb::CoordBBox out;
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        Coord lo, hi;
        if (!vertexOffsets(method, l, lo, hi)) continue;
        const openvdb::CoordBBox a =
            anchorsReading(l == Lattice::Primary ? primaryActive : secondaryActive, lo, hi);
        if (!a.empty()) out.expand(a);
    }
    return grownByOne(out);
}

template <typename TreeT> openvdb::CoordBBox regionDomain(const BccGrid<TreeT>& grid, Method method)
{
    return regionDomain(grid.grid(Lattice::Primary).evalActiveVoxelBoundingBox(),
        grid.grid(Lattice::Secondary).evalActiveVoxelBoundingBox(), method);
}

template <typename GridT> openvdb::CoordBBox regionDomain(const GridT& grid)
{
    Coord lo, hi;
    vertexOffsets(Method::MC, Lattice::Primary, lo, hi);
    return grownByOne(anchorsReading(grid.evalActiveVoxelBoundingBox(), lo, hi));
}

template openvdb::CoordBBox regionDomain(const BccGrid<openvdb::FloatTree>&, Method);
template openvdb::CoordBBox regionDomain(const BccGrid<openvdb::DoubleTree>&, Method);
template openvdb::CoordBBox regionDomain(const openvdb::FloatGrid&);
template openvdb::CoordBBox regionDomain(const openvdb::DoubleGrid&);

namespace {

/// The two ends of the edge a point key names (samplePointKey), as the extractor's generate
/// pass names them: the canonical sample first.
std::array<std::uint64_t, 2> edgeEnds(std::uint64_t key)
{
    Coord c;
    int slot = 0;
    decodeRegionEdgeKey(key, c, slot);
    if (slot < 6) {
        const int lattice = slot < 3 ? 0 : 1;
        Coord b = c;
        b[slot % 3] += 1;
        return {samplePointKey(lattice, c.x(), c.y(), c.z()),
            samplePointKey(lattice, b.x(), b.y(), b.z())};
    }
    const int d = slot - 6;
    const Coord b = c - Coord(d & 1, (d >> 1) & 1, (d >> 2) & 1);
    return {samplePointKey(0, c.x(), c.y(), c.z()), samplePointKey(1, b.x(), b.y(), b.z())};
}

/// An element of one part, by its sort key.
struct PartEntry {
    std::uint64_t key;
    std::uint32_t part;
    std::uint32_t index;
    bool operator<(const PartEntry& o) const
    {
        if (key != o.key) return key < o.key;
        return part != o.part ? part < o.part : index < o.index;
    }
};

} // namespace

void detail::checkRegionMesh(const RegionMesh& b, const RegionMesh& a, size_t i)
{
    std::ostringstream os;
    os << "cannot merge region meshes: part " << i << " (region " << b.region << ") ";
    const bool sameTransform = (a.transform && b.transform) ? *a.transform == *b.transform
                                                            : (!a.transform && !b.transform);
    if (b.method != a.method || !(b.isovalue == a.isovalue) || b.boundary != a.boundary ||
        b.weldSamplePoints != a.weldSamplePoints || !(b.snap == a.snap) || !sameTransform) {
        os << "was extracted with " << methodName(b.method) << " at isovalue " << b.isovalue
           << ", boundary " << boundaryName(b.boundary) << ", weld "
           << (b.weldSamplePoints ? "on" : "off") << ", snap " << b.snap
           << (sameTransform ? "" : ", another transform") << "; part 0 with "
           << methodName(a.method) << " at isovalue " << a.isovalue << ", boundary "
           << boundaryName(a.boundary) << ", weld " << (a.weldSamplePoints ? "on" : "off")
           << ", snap " << a.snap;
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    if (b.pointKeys.size() != b.mesh.points.size() ||
        b.triangleAnchors.size() != b.mesh.triangles.size() || !b.mesh.quads.empty()) {
        os << "has " << b.mesh.points.size() << " points and " << b.mesh.triangles.size()
           << " triangles" << (b.mesh.quads.empty() ? "" : " and quads") << " but "
           << b.pointKeys.size() << " point keys and " << b.triangleAnchors.size()
           << " triangle anchors";
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    const size_t np = b.mesh.points.size();
    for (const openvdb::Vec3I& t : b.mesh.triangles) {
        if (t[0] >= np || t[1] >= np || t[2] >= np) {
            os << "has a triangle " << t << " indexing beyond its " << np << " points";
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
    }
    for (const RegionSamplePoint& r : b.samplePoints) {
        if (r.point >= np) {
            os << "has a sample record of point " << r.point << " beyond its " << np
               << " points";
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
    }
}

ExtractionResult detail::mergeRegionMeshesKeyed(std::vector<RegionMesh>& parts, MergedRegionKeys* keysOut)
{
    ExtractionResult result;
    if (parts.empty()) return result;
    if (parts.size() > std::numeric_limits<std::uint32_t>::max()) {
        OPENVDB_THROW(openvdb::ValueError, "cannot merge more than 2^32 - 1 region meshes");
    }
    for (size_t i = 0; i < parts.size(); ++i) checkRegionMesh(parts[i], parts.front(), i);
    const RegionMesh& first = parts.front();
    ExtractionStats& st = result.stats;
    std::uint64_t allPoints = 0, allTriangles = 0;
    for (const RegionMesh& p : parts) {
        allPoints += p.mesh.points.size();
        allTriangles += p.mesh.triangles.size();
        addCellWork(st, p.stats);
    }
    // The sort entries and the merge's buffer (a quarter of them), then (at most) the merged
    // mesh and its keys beside the parts.
    checkAllocation(
        saturatingAdd(saturatingMul(saturatingAdd(allPoints, allTriangles), sizeof(PartEntry) + sizeof(PartEntry) / 4),
            saturatingAdd(
                saturatingMul(allPoints, sizeof(openvdb::Vec3s) + 2 * sizeof(std::uint64_t)),
                saturatingMul(allTriangles, sizeof(openvdb::Vec3I)))),
        "merging " + std::to_string(parts.size()) + " region meshes (" + std::to_string(allPoints) +
            " points, " + std::to_string(allTriangles) + " triangles)");

    // Every part's elements by their keys (its point keys or its triangles' anchors), sorted.
    // Each part's entries are a sorted run (extractRegion() makes them so; a run that is not,
    // from a caller's own parts, sends everything to the one sort). Parts that follow each other
    // in key order (slabs along x, as the stream and the MPI tool merge them) overlap only near
    // their seams, so each run is merged into the sorted prefix from where it starts to overlap:
    // linear, where one sort of all was most of the 9 s merge in vdb_bcc_mpi's radius-1200 run
    // on 2 ranks (bench/large_volumes.sh, 2026-12-17). Parts that interleave (boxes across y or z)
    // make the overlaps long; past a quarter of the entries moved, one sort of all. The merge's
    // buffer is at most those moved, counted in the check above.
    auto sortedEntries = [&](std::vector<std::uint64_t> RegionMesh::*keysOf, std::uint64_t total) {
        std::vector<PartEntry> out;
        reserveHuge(out, size_t(total));
        bool merging = true;
        size_t moved = 0;
        for (size_t i = 0; i < parts.size(); ++i) {
            const std::vector<std::uint64_t>& keys = parts[i].*keysOf;
            const size_t runStart = out.size();
            for (size_t k = 0; k < keys.size(); ++k) out.push_back({keys[k], std::uint32_t(i), std::uint32_t(k)});
            if (merging && !std::is_sorted(keys.begin(), keys.end())) merging = false;
            if (!merging || runStart == 0 || runStart == out.size() || !(out[runStart] < out[runStart - 1])) continue;
            const auto from = std::upper_bound(out.begin(), out.begin() + std::ptrdiff_t(runStart), out[runStart]);
            moved += size_t(out.begin() + std::ptrdiff_t(runStart) - from);
            if (moved > size_t(total) / 4) {
                merging = false;
            } else {
                std::inplace_merge(from, out.begin() + std::ptrdiff_t(runStart), out.end());
            }
        }
        if (!merging) tbb::parallel_sort(out.begin(), out.end());
        return out;
    };

    // Points: one per key, in key order, which is the whole extraction's order (RegionKeys.h).
    std::vector<PartEntry> entries = sortedEntries(&RegionMesh::pointKeys, allPoints);
    std::vector<std::vector<std::uint32_t>> remap(parts.size());
    for (size_t i = 0; i < parts.size(); ++i) resizeForWriting(remap[i], parts[i].mesh.points.size()); // every entry writes its own
    PolygonMesh& mesh = result.mesh;
    size_t distinct = 0;
    for (size_t e = 0; e < entries.size(); ++e)
        distinct += (e == 0 || entries[e].key != entries[e - 1].key) ? 1 : 0;
    if (distinct > std::numeric_limits<openvdb::Index32>::max()) {
        OPENVDB_THROW(
            openvdb::ValueError, "the merged mesh has more points than 32-bit indices can address");
    }
    // Fresh arrays written in full below: huge pages, no zero-fill (HugePages.h).
    resizeForWriting(mesh.points, distinct);
    std::vector<std::uint64_t> keys;
    resizeForWriting(keys, distinct);
    for (size_t e = 0, next = 0; e < entries.size(); ++e) {
        const PartEntry& en = entries[e];
        const openvdb::Vec3s& p = parts[en.part].mesh.points[en.index];
        if (e == 0 || en.key != entries[e - 1].key) {
            mesh.points[next] = p;
            keys[next++] = en.key;
        } else if (!(mesh.points[next - 1] == p)) {
            std::ostringstream os;
            os << "cannot merge region meshes: parts " << entries[e - 1].part << " and " << en.part
               << " put the point of the edge at " << regionKeySample(en.key) << " (slot "
               << regionKeySlot(en.key) << ") at " << mesh.points[next - 1] << " and " << p
               << " (not from the same volume?)";
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
        remap[en.part][en.index] = std::uint32_t(next - 1);
    }
    std::vector<PartEntry>().swap(entries);
    for (RegionMesh& p : parts) {
        std::vector<openvdb::Vec3s>().swap(p.mesh.points);
        std::vector<std::uint64_t>().swap(p.pointKeys);
    }

    // Triangles: stably by anchor, the whole extraction's order (a cell's triangles come from
    // the one region that holds its anchor, in the order it made them).
    entries = sortedEntries(&RegionMesh::triangleAnchors, allTriangles);
    resizeForWriting(mesh.triangles, entries.size());
    std::vector<std::uint64_t> anchors;
    if (keysOut) {
        resizeForWriting(anchors, entries.size());
        for (size_t t = 0; t < entries.size(); ++t) anchors[t] = entries[t].key;
    }
    tbb::parallel_for(tbb::blocked_range<size_t>(0, entries.size(), 4096),
        [&](const tbb::blocked_range<size_t>& r) {
            for (size_t t = r.begin(); t < r.end(); ++t) {
                const PartEntry& en = entries[t];
                const openvdb::Vec3I& tri = parts[en.part].mesh.triangles[en.index];
                const std::vector<std::uint32_t>& to = remap[en.part];
                mesh.triangles[t] = openvdb::Vec3I(to[tri[0]], to[tri[1]], to[tri[2]]);
            }
        });
    std::vector<PartEntry>().swap(entries);

    // The records of points on (or near) samples, once per point.
    struct Record {
        std::uint64_t sample;
        std::uint32_t point;
        double fraction;
        bool operator<(const Record& o) const
        {
            if (sample != o.sample) return sample < o.sample;
            return point != o.point ? point < o.point : fraction < o.fraction;
        }
        bool operator==(const Record& o) const { return sample == o.sample && point == o.point; }
    };
    std::vector<Record> records;
    for (size_t i = 0; i < parts.size(); ++i) {
        for (const RegionSamplePoint& r : parts[i].samplePoints)
            records.push_back({r.sample, remap[i][r.point], r.fraction});
    }
    std::vector<std::vector<std::uint32_t>>().swap(remap);
    const bool weld = first.weldSamplePoints, snapping = first.snap > 0.0;
    const double snapFraction = first.snap;
    const openvdb::math::Transform::ConstPtr xform = first.transform;
    parts.clear();
    std::sort(records.begin(), records.end());
    records.erase(std::unique(records.begin(), records.end()), records.end());

    // The weld and snapping, to the mesh extractIsosurface() makes (its generate pass decides the
    // warps from its values; here they come from the regions' records, SampleSnap.h).
    if ((weld || snapping) && !records.empty()) {
        if (!xform)
            OPENVDB_THROW(
                openvdb::ValueError, "cannot merge region meshes: they carry no transform");
        SampleWeldTrace trace;
        SampleWeldTrace* const traced = keysOut ? &trace : nullptr;
        if (snapping) {
            checkAllocation(saturatingMul(mesh.points.size(),
                                kSnapBytesPerPoint),
                "merging region meshes (snapping " + std::to_string(mesh.points.size()) +
                    " points)");
            SnapRecords snap(mesh.points.size());
            tbb::parallel_for(
                size_t(0), keys.size(), [&](size_t p) { snap.crossings[p].ends = edgeEnds(keys[p]); });
            // Each violating crossing's place from its edge's first end, as the generate pass
            // computed it: the region stored its distance from the end it violates, t or
            // u = 1 - t; for t > 1 - snap > 0.5, u is exact (Sterbenz) and so is 1 - u, whose
            // true value t is representable, so this gives back the same t. Crossings without
            // a record violate nothing (t = 0.5).
            for (const Record& r : records) {
                SnapRecords::Crossing& c = snap.crossings[r.point];
                if ((r.sample != c.ends[0] && r.sample != c.ends[1]) || !(r.fraction >= 0.0 && r.fraction < snapFraction)) {
                    OPENVDB_THROW(openvdb::ValueError,
                        "cannot merge region meshes: a snapping record does not lie on its point's edge "
                        "within snap of the sample it names (parts of different extractions?)");
                }
                c.t = c.ends[0] == r.sample ? r.fraction : 1.0 - r.fraction;
            }
            recordWeld(snapPointsToSamples(mesh, std::move(snap), *xform, snapFraction, traced), st);
        } else {
            std::vector<SamplePoint> atSamples;
            for (const Record& r : records) {
                const std::array<std::uint64_t, 2> ends = edgeEnds(keys[r.point]);
                const std::uint64_t other = ends[0] == r.sample ? ends[1] : ends[0];
                atSamples.push_back({r.sample, r.point,
                    apartFromSample(xform->indexToWorld(samplePointIndexPosition(r.sample)),
                        xform->indexToWorld(samplePointIndexPosition(other)))});
            }
            recordWeld(weldPointsAtSamples(mesh, atSamples, traced), st);
        }
        if (keysOut && trace.compacted) {
            for (const auto& u : trace.undone) keysOut->keptApart.emplace_back(keys[u.first], u.second);
            std::vector<std::uint64_t> k(trace.keptPoints.size()), a(trace.keptTriangles.size());
            for (size_t i = 0; i < k.size(); ++i) k[i] = keys[trace.keptPoints[i]];
            for (size_t i = 0; i < a.size(); ++i) a[i] = anchors[trace.keptTriangles[i]];
            keys.swap(k);
            anchors.swap(a);
        }
    }
    if (keysOut) {
        keysOut->pointKeys = std::move(keys);
        keysOut->triangleAnchors = std::move(anchors);
    }
    st.points = mesh.points.size();
    st.triangles = mesh.triangles.size();
    return result;
}

namespace {

ExtractionResult mergeImpl(std::vector<RegionMesh>& parts) { return mergeRegionMeshesKeyed(parts, nullptr); }

} // namespace

ExtractionResult mergeRegionMeshes(std::vector<RegionMesh> parts, int threads)
{
    if (threads > 0) {
        ExtractionResult r;
        tbb::task_arena arena(threads);
        arena.execute([&] { r = mergeImpl(parts); });
        return r;
    }
    return mergeImpl(parts);
}

namespace detail {

std::uint64_t pointKeyFloor(std::int64_t bx)
{
    if (bx < -kRegionBlockBias) return 0;
    if (bx >= kRegionBlockBias) return std::numeric_limits<std::uint64_t>::max();
    return std::uint64_t(bx + kRegionBlockBias) << 47;
}
std::uint64_t anchorKeyFloor(std::int64_t bx)
{
    if (bx < -kRegionBlockBias) return 0;
    if (bx >= kRegionBlockBias) return std::numeric_limits<std::uint64_t>::max();
    return std::uint64_t(bx + kRegionBlockBias) << 43;
}

RegionMesh trimRegionMesh(const RegionMesh& part, std::int64_t lo, std::int64_t hi)
{
    RegionMesh out;
    out.region = part.region;
    out.method = part.method;
    out.isovalue = part.isovalue;
    out.boundary = part.boundary;
    out.weldSamplePoints = part.weldSamplePoints;
    out.snap = part.snap;
    out.transform = part.transform;
    const std::uint64_t a0 = anchorKeyFloor(lo), a1 = anchorKeyFloor(hi);
    const auto& anchors = part.triangleAnchors;
    const size_t t0 = size_t(std::lower_bound(anchors.begin(), anchors.end(), a0) - anchors.begin());
    const size_t t1 = size_t(std::lower_bound(anchors.begin(), anchors.end(), a1) - anchors.begin());
    constexpr std::uint32_t kUnused = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> index(part.mesh.points.size(), kUnused);
    for (size_t t = t0; t < t1; ++t) {
        for (int k = 0; k < 3; ++k) index[part.mesh.triangles[t][k]] = 0;
    }
    for (size_t p = 0; p < index.size(); ++p) {
        if (index[p] == kUnused) continue;
        index[p] = std::uint32_t(out.mesh.points.size());
        out.mesh.points.push_back(part.mesh.points[p]);
        out.pointKeys.push_back(part.pointKeys[p]);
    }
    for (size_t t = t0; t < t1; ++t) {
        const openvdb::Vec3I& tri = part.mesh.triangles[t];
        out.mesh.triangles.emplace_back(index[tri[0]], index[tri[1]], index[tri[2]]);
        out.triangleAnchors.push_back(anchors[t]);
    }
    for (const RegionSamplePoint& r : part.samplePoints) {
        if (index[r.point] == kUnused) continue;
        RegionSamplePoint q = r;
        q.point = index[r.point];
        out.samplePoints.push_back(q);
    }
    return out;
}

std::vector<int> regionRecordX(const RegionMesh& part)
{
    std::vector<int> x;
    x.reserve(part.samplePoints.size());
    for (const RegionSamplePoint& rec : part.samplePoints) {
        x.push_back(int(std::floor(samplePointIndexPosition(rec.sample).x())));
    }
    std::sort(x.begin(), x.end());
    return x;
}

} // namespace detail

detail::MergedColumns detail::mergeColumns(std::vector<RegionMesh>& parts, std::int64_t from, std::int64_t to, int threads)
{
    const std::uint64_t p0 = pointKeyFloor(from), p1 = pointKeyFloor(to);
    const std::uint64_t a0 = anchorKeyFloor(from), a1 = anchorKeyFloor(to);
    // The columns' points and triangles before the weld (a point two parts share, once).
    std::vector<std::uint64_t> unweldedKeys;
    std::uint64_t unweldedTriangles = 0;
    for (const RegionMesh& p : parts) {
        for (std::uint64_t k : p.pointKeys) {
            if (k >= p0 && k < p1) unweldedKeys.push_back(k);
        }
        for (std::uint64_t a : p.triangleAnchors) unweldedTriangles += (a >= a0 && a < a1) ? 1 : 0;
    }
    std::sort(unweldedKeys.begin(), unweldedKeys.end());
    const std::uint64_t unweldedPoints =
        std::uint64_t(std::unique(unweldedKeys.begin(), unweldedKeys.end()) - unweldedKeys.begin());
    std::vector<std::uint64_t>().swap(unweldedKeys);

    MergedColumns out;
    if (threads > 0) {
        tbb::task_arena arena(threads);
        arena.execute([&] { out.merged = mergeRegionMeshesKeyed(parts, &out.keys); });
    } else {
        out.merged = mergeRegionMeshesKeyed(parts, &out.keys);
    }
    parts.clear();
    const std::vector<std::uint64_t>& pk = out.keys.pointKeys;
    const std::vector<std::uint64_t>& ak = out.keys.triangleAnchors;
    out.pointsBegin = size_t(std::lower_bound(pk.begin(), pk.end(), p0) - pk.begin());
    out.pointsEnd = size_t(std::lower_bound(pk.begin(), pk.end(), p1) - pk.begin());
    out.trianglesBegin = size_t(std::lower_bound(ak.begin(), ak.end(), a0) - ak.begin());
    out.trianglesEnd = size_t(std::lower_bound(ak.begin(), ak.end(), a1) - ak.begin());
    out.weld.weldedPoints = unweldedPoints - (out.pointsEnd - out.pointsBegin);
    out.weld.weldedTriangles = unweldedTriangles - (out.trianglesEnd - out.trianglesBegin);
    for (const auto& k : out.keys.keptApart) {
        if (k.first >= p0 && k.first < p1) out.weld.pointsKeptApart += k.second;
    }
    return out;
}

} // namespace bccvdb

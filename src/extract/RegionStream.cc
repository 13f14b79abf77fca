// RegionStream.cc: the streamed merge of slab meshes (RegionStream.h, docs/regions.md).
#include "RegionKeys.h"
#include "RegionMerge.h"
#include "SampleWeld.h"

#include <bccvdb/extract/RegionStream.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace bccvdb {

using namespace detail;

namespace {

/// A plane ends a piece only where no point within this many indices of it lies on, or within
/// snap of, a sample. The weld decides a sample's merge from the fans of its points and of their
/// neighbours (SampleWeld.h): its points lie within half an edge of it, and a cell's triangles
/// span at most 2 indices per axis (MMH's hexahedra, p + [-1, 1]³), so two samples interact only
/// within 0.5 + 2 + 2 + 0.5 indices, and a removed triangle pair changes fans 2 further. 16 is
/// twice that.
constexpr int kFreeBand = 16;

/// The smallest point key, and anchor key, of block column @a bx (RegionKeys.h: block x is the
/// top field), saturated beyond the keys' range.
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

constexpr std::int64_t kMinusInfinity = std::numeric_limits<std::int64_t>::min() / 4;
constexpr std::int64_t kPlusInfinity = std::numeric_limits<std::int64_t>::max() / 4;

/// The triangles of @a part anchored in block columns [lo, hi) and the points they use, with
/// their keys and records; the rest as in @a part.
RegionMesh trimmed(const RegionMesh& part, std::int64_t lo, std::int64_t hi)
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

std::uint64_t meshBytes(const RegionMesh& m)
{
    return m.mesh.points.size() * (sizeof(openvdb::Vec3s) + sizeof(std::uint64_t)) +
           m.mesh.triangles.size() * (sizeof(openvdb::Vec3I) + sizeof(std::uint64_t)) +
           m.samplePoints.size() * sizeof(RegionSamplePoint);
}

} // namespace

RegionMeshStream::RegionMeshStream(Sink sink, int threads) : mSink(std::move(sink)), mThreads(threads) {}

std::int64_t RegionMeshStream::committedTo() const
{
    if (mFinished) return std::numeric_limits<std::int64_t>::max();
    return mAnyCommitted ? mCommitted * 8 : std::numeric_limits<std::int64_t>::min();
}

std::uint64_t RegionMeshStream::heldBytes() const
{
    std::uint64_t b = mPending.size() * sizeof(Pending) + mSeam.size() * 16;
    for (const Slab& s : mWindow) b += meshBytes(s.mesh) + s.recordX.size() * sizeof(int);
    return b;
}

void RegionMeshStream::push(RegionMesh slab)
{
    if (mFinished) OPENVDB_THROW(openvdb::ValueError, "a finished mesh stream takes no more slabs");
    const openvdb::CoordBBox& r = slab.region;
    if (mStarted) {
        std::ostringstream os;
        if (std::int64_t(r.min().x()) != std::int64_t(mLast.max().x()) + 1) {
            os << "streamed slabs must follow each other along x: " << r << " after " << mLast;
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
        if (r.min().y() != mLast.min().y() || r.max().y() != mLast.max().y() ||
            r.min().z() != mLast.min().z() || r.max().z() != mLast.max().z()) {
            os << "streamed slabs must span the same y and z: " << r << " after " << mLast;
            OPENVDB_THROW(openvdb::ValueError, os.str());
        }
    }
    // The merge checks the same when it runs; here it is checked before the slab is trimmed,
    // and names the slab as it comes.
    checkRegionMesh(slab, mStarted ? mSettings : slab, mSlabs);
    if (!mStarted) mSettings = trimmed(slab, 0, 0); // the settings, no mesh
    ++mSlabs;
    mStarted = true;
    mLast = r;
    // The merge sums these from the parts; here each slab counts once, as it comes.
    mStats.cellsVisited += slab.stats.cellsVisited;
    mStats.cellsIntersected += slab.stats.cellsIntersected;
    mStats.blocksVisited += slab.stats.blocksVisited;
    mStats.blocksSkipped += slab.stats.blocksSkipped;
    mStats.cellPasses += slab.stats.cellPasses;
    Slab s;
    for (const RegionSamplePoint& rec : slab.samplePoints) {
        s.recordX.push_back(int(std::floor(samplePointIndexPosition(rec.sample).x())));
    }
    std::sort(s.recordX.begin(), s.recordX.end());
    s.mesh = std::move(slab);
    mWindow.push_back(std::move(s));

    // The last free plane among those that every slab able to hold a point near them has
    // reached (the band and a block past it lie within the slabs pushed so far).
    const std::int64_t lastPlane = (std::int64_t(mLast.max().x()) - (kFreeBand + 8)) >> 3;
    const std::int64_t firstPlane = mAnyCommitted
        ? mCommitted + 1
        : (std::int64_t(mWindow.front().mesh.region.min().x()) >> 3) + 1;
    for (std::int64_t x = lastPlane; x >= firstPlane; --x) {
        if (planeIsFree(x)) {
            commit(x, false);
            break;
        }
    }
}

bool RegionMeshStream::planeIsFree(std::int64_t blockX) const
{
    const std::int64_t lo = blockX * 8 - kFreeBand, hi = blockX * 8 + kFreeBand;
    for (const Slab& s : mWindow) {
        auto it = std::lower_bound(s.recordX.begin(), s.recordX.end(), lo);
        if (it != s.recordX.end() && *it <= hi) return false;
    }
    return true;
}

void RegionMeshStream::commit(std::int64_t blockX, bool last)
{
    const std::int64_t from = mAnyCommitted ? mCommitted : kMinusInfinity;
    const std::int64_t to = last ? kPlusInfinity : blockX;
    // The piece's blocks with one block of context on each side: every triangle at a point of
    // the piece is there (a cell uses edges whose canonical sample lies within one index of its
    // anchor), and no weld decision near the context's outer ends reaches the piece (the planes
    // are free).
    std::vector<RegionMesh> parts;
    const std::uint64_t p0 = pointKeyFloor(from), p1 = pointKeyFloor(to);
    const std::uint64_t a0 = anchorKeyFloor(from), a1 = anchorKeyFloor(to);
    std::vector<std::uint64_t> unweldedKeys;
    std::uint64_t unweldedTriangles = 0;
    for (const Slab& s : mWindow) {
        parts.push_back(trimmed(s.mesh, from - 1, to + 1));
        const RegionMesh& p = parts.back();
        for (std::uint64_t k : p.pointKeys) {
            if (k >= p0 && k < p1) unweldedKeys.push_back(k);
        }
        for (std::uint64_t a : p.triangleAnchors) unweldedTriangles += (a >= a0 && a < a1) ? 1 : 0;
    }
    std::sort(unweldedKeys.begin(), unweldedKeys.end());
    const std::uint64_t unweldedPoints =
        std::uint64_t(std::unique(unweldedKeys.begin(), unweldedKeys.end()) - unweldedKeys.begin());
    std::vector<std::uint64_t>().swap(unweldedKeys);

    MergedRegionKeys keys;
    ExtractionResult merged;
    if (mThreads > 0) {
        tbb::task_arena arena(mThreads);
        arena.execute([&] { merged = mergeRegionMeshesKeyed(parts, &keys); });
    } else {
        merged = mergeRegionMeshesKeyed(parts, &keys);
    }
    parts.clear();
    const std::vector<std::uint64_t>& pk = keys.pointKeys;
    const std::vector<std::uint64_t>& ak = keys.triangleAnchors;
    const size_t i0 = size_t(std::lower_bound(pk.begin(), pk.end(), p0) - pk.begin());
    const size_t i1 = size_t(std::lower_bound(pk.begin(), pk.end(), p1) - pk.begin());
    const size_t t0 = size_t(std::lower_bound(ak.begin(), ak.end(), a0) - ak.begin());
    const size_t t1 = size_t(std::lower_bound(ak.begin(), ak.end(), a1) - ak.begin());

    StreamedMeshPiece piece;
    piece.firstPoint = mPoints;
    piece.committedTo = last ? std::numeric_limits<std::int64_t>::max() : to * 8;
    piece.points.assign(merged.mesh.points.begin() + std::ptrdiff_t(i0), merged.mesh.points.begin() + std::ptrdiff_t(i1));
    piece.pointKeys.assign(pk.begin() + std::ptrdiff_t(i0), pk.begin() + std::ptrdiff_t(i1));
    auto internalError = [](const char* what) {
        throw std::logic_error(std::string("RegionMeshStream: ") + what);
    };
    // The whole mesh's index of a point of this piece, by key.
    auto indexOfKey = [&](std::uint64_t key, std::uint64_t& index) {
        auto it = std::lower_bound(piece.pointKeys.begin(), piece.pointKeys.end(), key);
        if (it == piece.pointKeys.end() || *it != key) return false;
        index = mPoints + std::uint64_t(it - piece.pointKeys.begin());
        return true;
    };
    auto seamIndex = [&](std::uint64_t key) {
        auto it = std::lower_bound(mSeam.begin(), mSeam.end(), std::make_pair(key, std::uint64_t(0)));
        if (it == mSeam.end() || it->first != key) internalError("a corner behind the piece was not handed on");
        return it->second;
    };
    auto narrow = [&](std::uint64_t i) {
        if (i > std::numeric_limits<openvdb::Index32>::max())
            OPENVDB_THROW(openvdb::ValueError, "the streamed mesh has more points than 32-bit indices can address");
        return openvdb::Index32(i);
    };
    // The last piece's held triangles first: their open corners are this piece's points.
    for (Pending& t : mPending) {
        openvdb::Vec3I tri;
        for (int k = 0; k < 3; ++k) {
            std::uint64_t idx = t.corner[k];
            if (!(t.resolved & (1u << k)) && !indexOfKey(t.corner[k], idx)) internalError("a held corner is not in the next piece");
            tri[k] = narrow(idx);
        }
        piece.triangles.push_back(tri);
    }
    mPending.clear();
    // Then this piece's, but for those of its last block column, whose corners may be in the next.
    const std::uint64_t holdFrom = last ? std::numeric_limits<std::uint64_t>::max() : anchorKeyFloor(to - 1);
    for (size_t t = t0; t < t1; ++t) {
        const openvdb::Vec3I& tri = merged.mesh.triangles[t];
        Pending held{{0, 0, 0}, 0};
        for (int k = 0; k < 3; ++k) {
            const std::uint64_t key = pk[tri[k]];
            if (key < p0) {
                held.corner[k] = seamIndex(key);
                held.resolved |= std::uint8_t(1u << k);
            } else if (key < p1) {
                held.corner[k] = mPoints + (tri[k] - i0);
                held.resolved |= std::uint8_t(1u << k);
            } else {
                held.corner[k] = key;
            }
        }
        if (ak[t] >= holdFrom) {
            mPending.push_back(held);
        } else {
            if (held.resolved != 7) internalError("a corner beyond the piece outside its last column");
            piece.triangles.emplace_back(narrow(held.corner[0]), narrow(held.corner[1]), narrow(held.corner[2]));
        }
    }
    // The points of the piece's last block column, for the corners of the next piece's triangles.
    mSeam.clear();
    if (!last) {
        const std::uint64_t s0 = pointKeyFloor(to - 1);
        for (size_t i = i0; i < i1; ++i) {
            if (pk[i] >= s0) mSeam.emplace_back(pk[i], mPoints + (i - i0));
        }
    }
    // The weld's figures for the piece's own points and triangles.
    mStats.weldedPoints += unweldedPoints - (i1 - i0);
    mStats.weldedTriangles += unweldedTriangles - (t1 - t0);
    for (const auto& k : keys.keptApart) {
        if (k.first >= p0 && k.first < p1) mStats.pointsKeptApart += k.second;
    }
    mPoints += i1 - i0;
    mTriangles += piece.triangles.size();
    mAnyCommitted = true;
    if (last) {
        mFinished = true;
        mWindow.clear();
    } else {
        mCommitted = to;
        // Slabs are kept while they hold triangles within three blocks of the next piece.
        while (!mWindow.empty() && std::int64_t(mWindow.front().mesh.region.max().x()) < to * 8 - 24) mWindow.pop_front();
    }
    mSink(piece);
}

ExtractionStats RegionMeshStream::finish()
{
    if (mFinished) OPENVDB_THROW(openvdb::ValueError, "the mesh stream is finished already");
    if (mStarted) commit(0, true);
    mFinished = true;
    mStats.points = mPoints;
    mStats.triangles = mTriangles;
    return mStats;
}

} // namespace bccvdb

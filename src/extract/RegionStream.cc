// RegionStream.cc: the streamed merge of slab meshes (RegionStream.h, docs/regions.md).
#include "RegionKeys.h"
#include "RegionMerge.h"
#include "SampleWeld.h"

#include <bccvdb/extract/RegionStream.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace bccvdb {

using namespace detail;

namespace {

constexpr int kFreeBand = kRegionFreeBand;
constexpr std::int64_t kMinusInfinity = std::numeric_limits<std::int64_t>::min() / 4;
constexpr std::int64_t kPlusInfinity = std::numeric_limits<std::int64_t>::max() / 4;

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
    if (!mStarted) mSettings = trimRegionMesh(slab, 0, 0); // the settings, no mesh
    ++mSlabs;
    mStarted = true;
    mLast = r;
    // The merge sums these from the parts; here each slab counts once, as it comes.
    addCellWork(mStats, slab.stats);
    Slab s;
    s.recordX = regionRecordX(slab);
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
    for (const Slab& s : mWindow) parts.push_back(trimRegionMesh(s.mesh, from - 1, to + 1));
    MergedColumns mc = mergeColumns(parts, from, to, mThreads);
    const ExtractionResult& merged = mc.merged;
    const std::vector<std::uint64_t>& pk = mc.keys.pointKeys;
    const std::vector<std::uint64_t>& ak = mc.keys.triangleAnchors;
    const std::uint64_t p0 = pointKeyFloor(from), p1 = pointKeyFloor(to);
    const size_t i0 = mc.pointsBegin, i1 = mc.pointsEnd, t0 = mc.trianglesBegin, t1 = mc.trianglesEnd;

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
    mStats += mc.weld; // the weld's figures only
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

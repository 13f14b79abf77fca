// RegionStream.h: the mesh of a volume too large for memory, made slab by slab and handed on
// piece by piece in the whole extraction's order, while only a few slabs are held at once
// (docs/regions.md, "Streaming"). The pieces, concatenated, are exactly the mesh
// mergeRegionMeshes() makes of all the slabs, and so the mesh extractIsosurface() makes of the
// whole volume, weld and snapping included.
//
// Example: mesh a volume in slabs of 256 anchors along x and write each piece as it comes.
//
// @code
//     const openvdb::CoordBBox domain = bccvdb::regionDomain(volume, bccvdb::Method::MMH);
//     bccvdb::RegionMeshStream stream([&](bccvdb::StreamedMeshPiece& piece) { writer.add(piece); });
//     for (const openvdb::CoordBBox& slab : bccvdb::partitionRegion(domain, {256, INT_MAX, INT_MAX}))
//         stream.push(bccvdb::extractRegion(volume, slab, 0.0, bccvdb::Method::MMH, {}));
//     const bccvdb::ExtractionStats stats = stream.finish();
// @endcode
#pragma once

#include <bccvdb/extract/Region.h>

#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

namespace bccvdb {

/// @brief The next piece of a streamed mesh (RegionMeshStream): points and triangles that follow
/// those of the earlier pieces in the whole mesh's order.
struct StreamedMeshPiece {
    std::uint64_t firstPoint = 0;          ///< the index in the whole mesh of points[0]
    std::vector<openvdb::Vec3s> points;    ///< world space, as extractIsosurface() puts them
    std::vector<std::uint64_t> pointKeys;  ///< per point: its lattice edge (regionKeySample())
    /// Triangles whose corners index the whole mesh's points: this piece's and earlier ones'
    /// (never a later piece's). The winding of Extract.h.
    std::vector<openvdb::Vec3I> triangles;
    /// Every point whose edge's canonical sample, and every triangle whose anchor, has an x below
    /// this (primary index space) has now been handed on, but for the triangles of anchors in
    /// [committedTo - 8, committedTo), which come with the next piece.
    std::int64_t committedTo = 0;
};

/// @brief Merges region meshes of consecutive slabs of a volume (boxes that tile its domain
/// along x and span all of it along y and z) into one mesh, handing it on in pieces as soon as
/// each is final.
///
/// @details The merge is exact (the pieces make the mesh mergeRegionMeshes() makes of all the
/// slabs) because a piece ends only at an x-plane of the 8³ block grid near which no point lies
/// on, or within snap of, a sample: the sample weld and snapping decide each merge from the
/// triangles within a few indices of the sample (SampleWeld.h), so on either side of such a plane
/// they do the same as on the whole mesh. A piece's points and triangles are welded with one
/// block of context on each side. Where every plane has such points near it (snapping, or data
/// whose samples often equal the isovalue), slabs are held until a plane is free of them, at
/// worst until finish(): the result is still exact, but the memory is the whole mesh's
/// (heldBytes() says how much is held, so a caller can refuse in time).
/// @note Not thread-safe; the merges run on TBB's threads (or @a threads of them).
class RegionMeshStream
{
public:
    /// Receives each piece; it may move the vectors out.
    using Sink = std::function<void(StreamedMeshPiece&)>;

    explicit RegionMeshStream(Sink sink, int threads = 0);

    /// @brief Add the region mesh of the next slab.
    /// @throw openvdb::ValueError when @a slab does not follow the previous one along x
    ///        (its minimum x must be the previous maximum x + 1), spans other y and z, or was
    ///        extracted with other settings (as mergeRegionMeshes()); and as mergeRegionMeshes()
    void push(RegionMesh slab);

    /// @brief Hand on the rest of the mesh.
    /// @return the statistics of the whole mesh, as mergeRegionMeshes() would give them
    ExtractionStats finish();

    /// Bytes of the region meshes held (not yet handed on in full).
    std::uint64_t heldBytes() const;
    /// Slabs held.
    size_t heldSlabs() const { return mWindow.size(); }
    /// The x below which the mesh has been handed on (StreamedMeshPiece::committedTo): the
    /// smallest int64 before the first piece, the largest after finish().
    std::int64_t committedTo() const;

private:
    struct Pending {
        std::uint64_t corner[3]; ///< the whole mesh's index, or an unresolved point key
        std::uint8_t resolved;   ///< bit k: corner[k] is an index
    };
    struct Slab {
        RegionMesh mesh;
        std::vector<int> recordX; ///< x of the samples its records name, ascending
    };

    bool planeIsFree(std::int64_t blockX) const;
    void commit(std::int64_t blockX, bool last);

    Sink mSink;
    int mThreads;
    std::deque<Slab> mWindow;
    bool mStarted = false, mFinished = false;
    std::int64_t mCommitted = 0; ///< block index: blocks below it are committed (once mStarted)
    bool mAnyCommitted = false;
    openvdb::CoordBBox mLast;    ///< the last slab's region
    RegionMesh mSettings;        ///< the first slab's settings (and no mesh)
    size_t mSlabs = 0;           ///< pushed so far
    std::vector<std::pair<std::uint64_t, std::uint64_t>> mSeam; ///< key → index, block mCommitted - 1
    std::vector<Pending> mPending;
    std::uint64_t mPoints = 0, mTriangles = 0;
    ExtractionStats mStats;
};

} // namespace bccvdb

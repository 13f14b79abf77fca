// PlyStreamWriter.h: a PLY file written piece by piece, for meshes larger than memory (the
// out-of-core extraction, issue 14). Its bytes are exactly those writeMesh() writes for the
// whole mesh (the same code writes the records), though the counts its header starts with are
// known only at the end: the vertex and face records go to two hidden spool files beside the
// target, and commit() writes the header and copies them into the target, atomically (so the
// disk holds about twice the file until then).
// (Implemented in src/io/MeshIO.cc, beside writeMesh().)
//
// @code
//     bccvdb::PlyStreamWriter ply("big.ply", /*withNormals=*/false);
//     ply.add(piece.points, {}, piece.triangles); // corners index all points added so far
//     ply.commit();                               // nothing is under big.ply before this
// @endcode
#pragma once

#include <bccvdb/core/Interrupt.h>

#include <openvdb/openvdb.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace bccvdb {

class PlyStreamWriter
{
public:
    /// @brief Start writing @a path: binary little-endian PLY, or ASCII with @a binary false.
    /// @param inputs  files being read, which must not be overwritten (AtomicFile)
    /// @param interrupter  asked while commit() copies the records (Interrupt.h), or null
    /// @throw openvdb::IoError if @a path is one of @a inputs or its folder cannot take the
    ///        spool files
    PlyStreamWriter(const std::string& path, bool withNormals, bool binary = true,
        const std::vector<std::string>& inputs = {}, Interrupter* interrupter = nullptr);
    /// Removes the spool files; without commit() the target is left as it was.
    ~PlyStreamWriter();
    PlyStreamWriter(const PlyStreamWriter&) = delete;
    PlyStreamWriter& operator=(const PlyStreamWriter&) = delete;

    /// @brief Append points (with one normal each when the file has normals, none otherwise)
    /// and triangles, whose corners index every point added so far, these included. Triangles
    /// are in bccvdb's winding (PolygonMesh.h); the file gets them reversed, as writeMesh().
    /// @throw openvdb::ValueError for a corner beyond the points, the wrong number of normals
    ///        or more points than PLY's int indices hold; openvdb::IoError when a write fails
    void add(const std::vector<openvdb::Vec3s>& points, const std::vector<openvdb::Vec3s>& normals,
        const std::vector<openvdb::Vec3I>& triangles);

    /// @brief Write the header and the records to the target, atomically (AtomicFile).
    /// @throw openvdb::IoError when writing fails (the target is then left as it was);
    ///        InterruptedError when the interrupter asks to stop
    void commit();

    std::uint64_t points() const { return mPoints; }
    std::uint64_t triangles() const { return mTriangles; }

private:
    struct Spool;
    std::string mPath;
    std::vector<std::string> mInputs;
    bool mNormals, mBinary;
    Interrupter* mInterrupter;
    std::unique_ptr<Spool> mVertices, mFaces;
    std::uint64_t mPoints = 0, mTriangles = 0;
    bool mCommitted = false;
};

/// @name A PLY file's bytes, for writers that place them themselves
/// The header, vertex records and face records exactly as writeMesh() and PlyStreamWriter write
/// them (the same code), for a writer that puts each part of the file at its own offset: the MPI
/// tool's ranks each write their points' and triangles' records where an exclusive scan of the
/// record bytes says (docs/regions.md, "Many machines"). A file made of plyHeaderBytes(P, F, ...)
/// and then the vertex records of P points and the face records of F triangles, in order, is
/// the one writeMesh() writes for that mesh.
/// @{
/// The header of the PLY file @a path.
/// @throw openvdb::ValueError for more than 2^31 − 1 points (PLY's int indices), naming @a path
std::string plyHeaderBytes(
    const std::string& path, std::uint64_t points, std::uint64_t faces, bool withNormals, bool binary);
/// Append the vertex records of @a points (with @a normals, one per point, or none).
/// @throw openvdb::ValueError for a number of normals other than 0 or the points'
void appendPlyVertexBytes(std::string& out, const std::vector<openvdb::Vec3s>& points,
    const std::vector<openvdb::Vec3s>& normals, bool binary);
/// Append the face records of @a triangles (bccvdb's winding, PolygonMesh.h; the file gets them
/// reversed, as writeMesh()), whose corners are indices into the whole file's points.
void appendPlyTriangleBytes(std::string& out, const std::vector<openvdb::Vec3I>& triangles, bool binary);
/// @}

} // namespace bccvdb

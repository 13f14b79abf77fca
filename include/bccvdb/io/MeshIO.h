// MeshIO.h: polygon meshes to and from files: PLY (binary little-endian and ASCII), OBJ and
// binary STL out; PLY (any encoding) and OBJ back in, for round trips and reference meshes.
// Files are wound counter-clockwise seen from the above (larger-value) side, as PLY, OBJ and STL
// viewers expect; in memory meshes follow volumeToMesh's clockwise winding (PolygonMesh.h), so
// writing reverses every face and reading reverses it back.
#pragma once

#include <bccvdb/core/Interrupt.h>
#include <bccvdb/core/PolygonMesh.h>

#include <openvdb/openvdb.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bccvdb {

enum class MeshFormat : std::uint8_t {
    PlyBinary, ///< PLY, binary_little_endian 1.0
    PlyAscii,  ///< PLY, ascii 1.0
    Obj,       ///< Wavefront OBJ (v, vn, f; 1-based indices)
    Stl,       ///< binary STL: triangles only (quads split), facet normals from the geometry
};

/// @brief The format a file name's extension says: .ply (binary), .obj or .stl (any case).
/// @throw openvdb::ValueError for any other extension, naming it
MeshFormat meshFormatFromPath(const std::string& path);

/// @brief Parse a format name: "ply" (binary), "ply-binary", "ply-ascii", "obj" or "stl".
/// @throw openvdb::ValueError naming the unknown name
MeshFormat parseMeshFormat(const std::string& name);

/// "ply-binary", "ply-ascii", "obj" or "stl".
const char* meshFormatName(MeshFormat format);

/// @brief Write a mesh, atomically (see AtomicFile).
/// @param path     output file
/// @param mesh     points in world units, triangles and quads indexing them
/// @param format   file format
/// @param normals  optional per-vertex normals, one per point (or none); written by PLY (nx,ny,nz)
///                 and OBJ (vn); STL always stores facet normals computed from the triangles
/// @param inputs   files being read, which must not be overwritten
/// @param interrupter  progress and cancellation (Interrupt.h), or null; interrupted, the
///                 target is left as it was and no temporary remains (InterruptedError)
/// @note Values are written so that reading them back gives the same floats (PLY ASCII and OBJ
///       use the shortest decimal form that round-trips).
/// @throw openvdb::ValueError if a face refers to a missing point, if @a normals has the wrong
///        size, or if the mesh is too large for the format; openvdb::IoError if writing fails
void writeMesh(const std::string& path, const PolygonMesh& mesh, MeshFormat format,
    const std::vector<openvdb::Vec3s>& normals = {}, const std::vector<std::string>& inputs = {},
    Interrupter* interrupter = nullptr);

/// @brief Write a mesh in the format its file name's extension says (see meshFormatFromPath).
void writeMesh(const std::string& path, const PolygonMesh& mesh,
    const std::vector<openvdb::Vec3s>& normals = {}, const std::vector<std::string>& inputs = {},
    Interrupter* interrupter = nullptr);

/// @brief Read a PLY (ascii, binary_little_endian or binary_big_endian) or OBJ mesh, chosen by
///        the file's content (PLY starts with "ply") rather than its name.
/// @details Faces of three corners become triangles, of four quads, of more a triangle fan.
///          PLY: element `vertex` with x, y, z (any numeric type) and optional nx, ny, nz;
///          element `face` with list `vertex_indices` (or `vertex_index`); other elements and
///          properties are skipped. OBJ: `v`, `vn` and `f` (with `v/t/n` forms and negative
///          indices); other statements are ignored.
/// @param normals  if given, filled with per-vertex normals when the file has them (one per
///                 point), else cleared
/// @throw openvdb::IoError if the file is missing, unreadable, malformed or ends early (the
///        message names the file and what was wrong, with the line for text files)
PolygonMesh readMesh(const std::string& path, std::vector<openvdb::Vec3s>* normals = nullptr);

} // namespace bccvdb

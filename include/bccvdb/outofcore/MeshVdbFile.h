// MeshVdbFile.h: the isosurface of a BCC volume too large for memory, from its .vdb file to a
// PLY file, slab by slab (issue 14; docs/regions.md, "Out of core"). The file is checked once;
// each slab of anchors along x is read with OpenVDB's clipped read (VdbSlabReader.h), meshed
// (extractRegion(), Region.h), merged into the mesh as soon as its part is final
// (RegionMeshStream, RegionStream.h) and written (PlyStreamWriter.h). The PLY file is byte for
// byte the one writeMesh() writes for extractIsosurface() of the whole volume, with the same
// options; the memory is the topology of the trees, a few slabs' leaves and a few slabs' meshes.
//
// @code
//     const bccvdb::VdbSlabReader file("big.vdb");
//     bccvdb::OutOfCoreOptions opt;
//     const bccvdb::OutOfCoreResult r =
//         bccvdb::meshVdbFileToPly(file, file.volume(), 0.0, bccvdb::Method::MMH, "big.ply", opt);
// @endcode
#pragma once

#include <bccvdb/extract/Extract.h>
#include <bccvdb/io/VdbSlabReader.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bccvdb {

/// @brief How meshVdbFileToPly() works.
struct OutOfCoreOptions {
    /// As for extractIsosurface(): the boundary rule, weld, snap, threads, interrupter (asked
    /// once per slab and while the file is written); gradientNormals puts the volume's gradient
    /// normals in the file (from each point's slab: the same normals, bit for bit).
    ExtractionOptions extraction;
    /// Anchors per slab along x; 0 picks the widest of 1024, 512, ..., 8 whose reads and meshes
    /// are expected to fit in half of the memory that may be used (MemoryBudget.h). Reads of the
    /// file then span as many slabs as are expected to fit.
    int slabWidth = 0;
    bool binary = true;              ///< binary little-endian PLY, or ASCII
    std::vector<std::string> inputs; ///< files being read, never overwritten (the .vdb always)
};

/// @brief What meshVdbFileToPly() did.
struct OutOfCoreResult {
    ExtractionStats stats;  ///< of the whole mesh, as extractIsosurface() reports them
    size_t slabs = 0;
    size_t reads = 0;              ///< of the file (slabs share reads as wide as the memory allows)
    int readSpan = 0;              ///< indices along x that a read spans at least
    int slabWidth = 0;
    size_t mostSlabsHeld = 0;      ///< by the merge at once (RegionMeshStream::heldSlabs())
    std::uint64_t mostHeldBytes = 0; ///< their region meshes' bytes at most
    std::uint64_t mostSlabBytes = 0; ///< the largest read (VdbSlabReader::slabBytes())
    float valueMin = 0, valueMax = 0; ///< of the active samples and tiles
    /// Seconds spent reading the file, extracting the slabs, merging the pieces, and computing
    /// the normals and writing the records.
    double readSeconds = 0, extractSeconds = 0, mergeSeconds = 0, writeSeconds = 0;
};

/// @brief Mesh volume @a v of @a file at @a isovalue with @a method and write it to @a plyPath.
/// @details The slabs tile regionDomain() of the volume's bounds along x and span it along y
///          and z. Nothing is under @a plyPath until the whole mesh is written (PlyStreamWriter).
///          Root-level tiles (4096³) that a slab's read cuts are read as smaller tiles, which can
///          change ExtractionStats::cellsVisited and blocksVisited, never the mesh.
/// @throw openvdb::ValueError for Method::MC (the volume is BCC), for an empty volume, for an
///        isovalue outside the volume's values where the mesh is empty (as vdb_bcc -mesh does),
///        and for what extractIsosurface() refuses; NotEnoughMemoryError when
///        a slab, its mesh or the meshes the merge must hold do not fit (the message says which);
///        openvdb::IoError as VdbSlabReader::readSlab() and PlyStreamWriter; InterruptedError
OutOfCoreResult meshVdbFileToPly(const VdbSlabReader& file, const VdbSlabReader::Volume& v, double isovalue,
    Method method, const std::string& plyPath, const OutOfCoreOptions& options);

} // namespace bccvdb

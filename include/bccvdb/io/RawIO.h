// RawIO.h: raw volume files (no header, x fastest, then y, then z) of uint8, little-endian uint16
// or float32 samples, read into a Cartesian openvdb::FloatGrid or, through the paper's Eq. 7
// interleaved layout, into a BCC volume; and written back from either.
//
// Reading is serial and takes no interrupter; building the grids from the samples runs in
// parallel (TBB). Nothing is shared between calls, so calls on different files may run on
// different threads at once (each checks the memory bound on its own, so concurrent imports
// may together exceed it).
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/InterleavedLayout.h>

#include <openvdb/openvdb.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace bccvdb {

/// Sample types of raw files. Multi-byte types are little-endian.
enum class RawType : std::uint8_t { UInt8, UInt16, Float32 };

/// @brief Parse a sample type name: "uint8", "uint16" or "float32" (also "u8", "u16", "f32",
///        "float"; case-insensitive).
/// @throw openvdb::ValueError naming the unknown name and the accepted ones
RawType parseRawType(const std::string& name);
/// "uint8", "uint16" or "float32" ("unknown" for a value outside the enum).
const char* rawTypeName(RawType type);
/// Bytes per sample: 1, 2 or 4 (0 for a value outside the enum).
size_t rawTypeBytes(RawType type);

/// @brief Parse dimensions "X,Y,Z" (also "XxYxZ"), in samples: three decimal integers and
/// nothing else (no spaces, no signs).
/// @throw openvdb::ValueError for malformed text, a number too large for int, or a dimension
///        that is not positive
openvdb::Coord parseRawDims(const std::string& text);

/// Dimensions (samples along x, y, z) and sample type of a raw file.
struct RawFormat {
    openvdb::Coord dims{0, 0, 0};
    RawType type = RawType::UInt8;
};

/// @brief The format a raw file's name announces, as in `neghip_64x64x64_uint8.raw`: the
///        dimensions `XxYxZ` and a type name (see parseRawType) among the name's `_`, `-` or
///        `.` separated parts.
/// Only the last path component is looked at; the first part that reads as dimensions and the
/// first that names a type are taken.
/// @return nothing unless the name gives both dimensions and type (never throws)
std::optional<RawFormat> rawFormatFromFileName(const std::string& path);

/// What a raw import makes of the file's samples.
enum class RawImport : std::uint8_t {
    Array,     ///< readRawArray: the floats only
    Cartesian, ///< readRawCartesian: one grid
    Bcc,       ///< readRawBcc: the Eq. 7 layout's two lattices, (nz+1)/2 and nz/2 planes
};

/// @brief Peak heap of a raw import of @a dims samples of @a type: the file's bytes and the
/// floats while reading, then the floats and the grid(s) they become (TreeMemory.h); what the
/// readers below check against the memory bound (MemoryBudget.h) before they allocate.
/// @return bytes, saturating at UINT64_MAX; 0 for non-positive dimensions
std::uint64_t estimateRawImportBytes(const openvdb::Coord& dims, RawType type, RawImport into);

/// @brief Read a raw file's samples as floats (integers converted exactly).
/// @param dims  samples along x, y and z
/// @return dims.x·dims.y·dims.z values, x fastest
/// @throw openvdb::ValueError for non-positive dimensions or dimensions too large to address,
///        float32 samples that are NaN or infinite (the message gives their count and the first
///        one's index and x, y, z), or a step that would not fit in memory
///        (estimateRawImportBytes and checkAllocation in MemoryBudget.h: the file's bytes and
///        the floats, and for the readers below the grids; checked once the file's size is
///        right, before anything is allocated)
/// @throw openvdb::IoError if the file is missing, unreadable or a folder, if its size is not
///        the size the dimensions and type need (the message gives both byte counts), or if it
///        ends early while being read
std::vector<float> readRawArray(const std::string& path, const openvdb::Coord& dims, RawType type);

/// @brief Read a Cartesian raw volume: sample (x,y,z) becomes active voxel (x,y,z).
/// @param voxelSize  voxel size h in world units (> 0)
/// @param origin     world position of voxel (0,0,0)
/// @return a grid named after the file's stem (e.g. "neghip_64x64x64_uint8"), background 0
/// @throw as readRawArray, and openvdb::ValueError for a voxel size that is not positive and
///        finite (found only after the file has been read)
openvdb::FloatGrid::Ptr readRawCartesian(const std::string& path, const openvdb::Coord& dims,
    RawType type, double voxelSize = 1.0, const openvdb::Vec3d& origin = openvdb::Vec3d(0.0));

/// @brief Read a raw volume in the Eq. 7 interleaved BCC layout (see InterleavedExtent):
///        @a dims are the array's, e.g. 28×28×56 for the paper's Marschner–Lobb.
/// @param spacing  lattice spacing T in world units (> 0)
/// @param origin   world position of primary sample (0,0,0) (the file's first sample)
/// @return a volume named after the file's stem, background 0
/// @throw as readRawArray, and openvdb::ValueError for a spacing that is not positive and finite
///        (found only after the file has been read)
BccFloatGrid readRawBcc(const std::string& path, const openvdb::Coord& dims, RawType type,
    double spacing = 1.0, const openvdb::Vec3d& origin = openvdb::Vec3d(0.0));

/// @brief Write values as a raw file of @a type, atomically (see AtomicFile).
/// @details uint8 and uint16 values are rounded to the nearest integer and clamped to the
///          type's range; float32 values are written as they are.
/// @param data    @a count values (may be null only when @a count is 0)
/// @param inputs  files being read, which must not be overwritten
/// @note Serial; checks every value before the file is created.
/// @throw openvdb::ValueError for a null @a data with values to write, or for NaN (any type) or
///        infinite (float32) values, which could not be read back; openvdb::IoError if writing
///        fails, or if @a path is empty, a folder or one of @a inputs (the old file is then left
///        as it was)
void writeRawArray(const std::string& path, const float* data, size_t count, RawType type,
    const std::vector<std::string>& inputs = {});

/// @brief Write the active bounding box of a Cartesian grid as a raw file, x fastest.
/// @details Inactive voxels inside the box are written with the value the tree reports there.
///          The box is first copied into a dense float array (gridToDense: 4 bytes per voxel,
///          in parallel, without a memory check), then written.
/// @return the index-space box written (its dim() is the file's dimensions)
/// @throw openvdb::ValueError if the grid has no active voxels; otherwise as writeRawArray
openvdb::CoordBBox writeRawCartesian(const std::string& path, const openvdb::FloatGrid& grid,
    RawType type, const std::vector<std::string>& inputs = {});

/// @brief Write a BCC volume as a raw file in the Eq. 7 interleaved layout.
/// @param extent  which samples to write; empty (the default) means interleavedExtent(grid)
/// @return the extent written (its nx, ny, nz are the file's dimensions)
/// @note Copies the samples into a dense float array first (bccToInterleaved: 4 bytes per
///       element, in parallel, without a memory check).
/// @throw openvdb::ValueError if there is nothing to write; otherwise as writeRawArray
InterleavedExtent writeRawBcc(const std::string& path, const BccFloatGrid& grid, RawType type,
    const InterleavedExtent& extent = InterleavedExtent(),
    const std::vector<std::string>& inputs = {});

} // namespace bccvdb

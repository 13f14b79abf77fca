// VdbIO.h: .vdb files holding BCC volumes (pairs of grids NAME.primary / NAME.secondary) beside
// ordinary Cartesian grids. Files are plain OpenVDB files: any OpenVDB program can read them,
// and pairs written by other programs (Houdini, pyopenvdb, vdb_tool, ...) are recognised.
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/Interrupt.h>

#include <openvdb/openvdb.h>

#include <optional>
#include <string>
#include <vector>

namespace bccvdb {

/// @brief Everything read from one .vdb file.
///
/// A grid belongs to a BCC volume if it carries string metadata `bcc_lattice` ("primary" or
/// "secondary"), or failing that if its name ends in ".primary" or ".secondary". Its volume's name
/// is its `bcc_volume` metadata, failing that its name without the suffix. Every other grid is
/// Cartesian and is kept as stored (any value type; level sets and fog volumes keep their class).
struct VdbContents {
    std::string path;                              ///< the file read (for messages)
    std::vector<BccFloatGrid> bcc;                 ///< BCC volumes, in file order, as float
    /// Per entry of @c bcc: the volume as stored when its grids hold doubles (else empty), so
    /// that writing the contents back keeps the value type.
    std::vector<std::optional<BccDoubleGrid>> bccDouble;
    std::vector<openvdb::GridBase::Ptr> cartesian; ///< the other grids, in file order
    openvdb::MetaMap metadata;                     ///< file-level metadata

    /// Names of the BCC volumes, in file order.
    std::vector<std::string> bccNames() const;
    /// The BCC volume called @a name, or null.
    const BccFloatGrid* findBcc(const std::string& name) const;
    /// The first Cartesian grid called @a name, or null.
    openvdb::GridBase::Ptr findCartesian(const std::string& name) const;

    /// @brief Pick a BCC volume: the one called @a name, or, with an empty name, the only one.
    /// @throw openvdb::ValueError if there is no such volume, or several and no name; the message
    ///        lists the volumes the file has
    const BccFloatGrid& bccVolume(const std::string& name = {}) const;
};

/// @brief Read every grid of a .vdb file and pair up the BCC volumes.
/// @details Double-precision BCC pairs are converted to float in @c bcc and kept as they are in
///          @c bccDouble. Everything is read now (no
///          delayed loading), so later accesses cannot fail on a damaged file.
/// @throw openvdb::IoError if the file is missing, unreadable, not a VDB file, truncated or
///        corrupt (OpenVDB's own exceptions are caught and reported on one line with the path)
/// @throw openvdb::ValueError for a BCC volume with one grid missing or twice, grids of
///        different value types or of a non-floating-point type, transforms that are not half a
///        voxel apart (with the offset found), or bad `bcc_lattice` metadata
VdbContents readVdb(const std::string& path);

/// @brief Read one BCC volume: readVdb(path).bccVolume(name).
BccFloatGrid readBccVolume(const std::string& path, const std::string& name = {});

/// @brief Write BCC volumes and Cartesian grids to a .vdb file, atomically (see AtomicFile).
/// @details Each BCC volume is written as NAME.primary and NAME.secondary, tagged with
///          `bcc_lattice` and `bcc_volume` metadata; the volumes themselves are not modified
///          (shallow copies are written). Cartesian grids are written as they are.
/// @param inputs  files being read, which must not be overwritten
/// @throw openvdb::ValueError if two BCC volumes share a name, or if a Cartesian grid would be
///        read back as half of a BCC volume (a `bcc_lattice` tag, or a name ending in ".primary"
///        or ".secondary"); openvdb::IoError if writing fails (the old file is then left as it was)
void writeVdb(const std::string& path, const std::vector<BccFloatGrid>& bcc,
    const openvdb::GridCPtrVec& cartesian = {},
    const openvdb::MetaMap& metadata = openvdb::MetaMap(),
    const std::vector<std::string>& inputs = {});

/// @brief What writeVdb() writes: BCC volumes of either precision, Cartesian grids of any type
/// (written as they are) and file metadata. The volumes are the caller's (not copied: they must
/// live until writeVdb returns).
struct VdbOutput {
    std::vector<const BccFloatGrid*> bcc;
    std::vector<const BccDoubleGrid*> bccDouble;
    openvdb::GridCPtrVec cartesian;
    openvdb::MetaMap metadata;
};

/// @brief Write @a out to a .vdb file, atomically, with the checks and tags described above.
/// @param interrupter  asked before and after OpenVDB writes the archive (Interrupt.h), or null;
///                     interrupted, the target is left as it was (InterruptedError)
void writeVdb(const std::string& path, const VdbOutput& out, const std::vector<std::string>& inputs = {},
    Interrupter* interrupter = nullptr);

/// @brief A double-precision BCC volume as float: values, transforms, names and metadata.
BccFloatGrid toFloatBcc(const BccDoubleGrid& volume);

/// @brief Write what readVdb() returned (after changes, perhaps) back out; double pairs are
/// written as double.
void writeVdb(const std::string& path, const VdbContents& contents,
    const std::vector<std::string>& inputs = {});

/// @brief A scalar Cartesian grid as a FloatGrid: FloatGrid shared, double, int32 and int64
///        grids converted (values, topology, transform and metadata).
/// @throw openvdb::ValueError for any other value type (vectors, bool, masks, points) or null
openvdb::FloatGrid::Ptr toFloatGrid(const openvdb::GridBase::Ptr& grid);

} // namespace bccvdb

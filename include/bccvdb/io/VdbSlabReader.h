// VdbSlabReader.h: a .vdb file's BCC volumes and Cartesian grids read a slab at a time, for
// volumes larger than memory (issue 14, docs/regions.md "Out of core"). The file is checked
// once, as readVdb() checks it; each slab is then read with OpenVDB's clipped read, which skips
// the leaves outside it in the file instead of reading them, so a slab costs the trees' topology
// (every node but the leaves' values) while it is read, and its own leaves and nodes once it is.
// (Implemented in src/io/VdbIO.cc, beside readVdb(), whose reader and pairing it shares.)
//
// @code
//     const bccvdb::VdbSlabReader file("big.vdb");
//     const bccvdb::VdbSlabReader::Volume& v = file.volume(); // the file's only BCC volume
//     const bccvdb::BccFloatGrid slab = file.readSlab(v, 0, 255); // samples with x in [0, 255]
//     const openvdb::GridBase::Ptr part = file.readSlab(file.cartesian("density"), 0, 255);
// @endcode
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/TreeMemory.h>

#include <openvdb/openvdb.h>

#include <cstdint>
#include <ctime>
#include <string>
#include <utility>
#include <vector>

namespace bccvdb {

class VdbSlabReader
{
public:
    /// What the check of the file found out about one BCC volume, without reading its values.
    struct Volume {
        std::string name;
        openvdb::GridClass gridClass = openvdb::GRID_UNKNOWN;
        bool isDouble = false; ///< stored as double (slabs are read as float, as readVdb() does)
        openvdb::math::Transform::ConstPtr transform; ///< the primary lattice's
        /// Per lattice (Lattice order), in its index space: a box holding every leaf and active
        /// tile, so every active sample; empty when the lattice has neither.
        openvdb::CoordBBox bounds[2];
        /// Per lattice: leaves per column of leaves along x, (origin x >> 3, leaves), ascending.
        std::vector<std::pair<int, std::uint64_t>> leafColumns[2];
        TreeNodeCounts nodes[2]; ///< per lattice: the tree's nodes
        std::uint64_t wholeBytes = 0; ///< the heap a readVdb() of this volume's two grids takes
        size_t gridIndex[2] = {0, 0}; ///< the grids' places in the file
    };

    /// What the check found out about one Cartesian grid (one not part of a BCC volume).
    struct CartesianGrid {
        std::string name;
        openvdb::GridClass gridClass = openvdb::GRID_UNKNOWN;
        std::string valueType;  ///< as OpenVDB names it: "float", "double", "int32", ...
        openvdb::math::Transform::ConstPtr transform;
        openvdb::CoordBBox bounds; ///< holds every leaf and active tile; empty when there are none
        /// The active voxels' and tiles' box, exact (Grid::evalActiveVoxelBoundingBox()); empty when none is
        openvdb::CoordBBox activeBox;
        std::vector<std::pair<int, std::uint64_t>> leafColumns; ///< as Volume::leafColumns
        TreeNodeCounts nodes;
        std::uint64_t wholeBytes = 0; ///< the heap its tree takes when read whole
        size_t gridIndex = 0;
    };

    /// The file as the check saw it (fstat): a read of another is refused.
    struct FileIdentity {
        std::uint64_t device = 0, inode = 0, size = 0;
        std::timespec modified{}, changed{};
        bool operator==(const FileIdentity& o) const;
    };

    /// Leaves of @a lattice (0 primary, 1 secondary) in the columns of leaves that x in
    /// [@a xmin, @a xmax] meets (from Volume::leafColumns).
    static std::uint64_t leavesInColumns(const Volume& v, int lattice, int xmin, int xmax);

    /// @brief Check the whole file as readVdb() does (every count, offset and compressed chunk)
    /// and learn its BCC volumes' names, classes, transforms and where their leaves are.
    /// @details Reads each grid's topology once and drops it (so the check takes the largest
    ///          tree's topology in memory, not its values).
    /// @throw openvdb::IoError as readVdb() for a missing, damaged or unreadable file, and for
    ///        a file written without grid offsets or with instanced grids (which can only be read
    ///        whole); openvdb::ValueError for badly paired BCC grids, as readVdb()
    explicit VdbSlabReader(const std::string& path);

    /// @brief What the check found, as bytes, for other processes that read slabs of the same
    /// file without checking it again (the MPI tool: one rank checks, every rank reads).
    std::string serialize() const;
    /// @brief The reader that @a bytes (serialize()) describe, trusting the check they record.
    /// @details Its reads still refuse a file that has changed since the check (another inode,
    ///          size, modification or change time). The device number is not compared: another
    ///          machine may give the same shared file another one.
    /// @throw openvdb::ValueError for bytes serialize() did not write
    static VdbSlabReader deserialize(const std::string& bytes);

    const std::string& path() const { return mPath; }
    const std::vector<Volume>& volumes() const { return mVolumes; }
    /// Grids of the file that are not part of a BCC volume.
    size_t cartesianGrids() const { return mCartesian.size(); }
    const std::vector<CartesianGrid>& cartesian() const { return mCartesian; }
    /// The Cartesian grid called @a name, or with an empty name the file's only one.
    /// @throw openvdb::ValueError naming the grids the file has
    const CartesianGrid& cartesian(const std::string& name) const;
    /// The volume called @a name, or with an empty name the file's only one.
    /// @throw openvdb::ValueError as VdbContents::bccVolume()
    const Volume& volume(const std::string& name = {}) const;

    /// @brief The voxels a slab read holds: on each lattice, x in [xmin, xmax] widened to
    /// multiples of 128 (the lower internal nodes' size), so that a read never splits a node or
    /// a tile below the root's: every leaf and tile there is as stored. (OpenVDB's clip fills a
    /// tile it cuts, inactive background ones included, with a node of smaller tiles: cut at
    /// multiples of 8, the empty space around a level set alone took hundreds of MiB.)
    static openvdb::CoordBBox slabBox(int xmin, int xmax);

    /// @brief The heap readSlab(@a v, @a xmin, @a xmax) takes: both trees' nodes, their leaves'
    /// values in slabBox() only, and the float copy of a double volume's (the peak while it reads:
    /// OpenVDB builds the whole topology, then drops what lies outside the box).
    std::uint64_t slabBytes(const Volume& v, int xmin, int xmax) const;

    /// @brief Read the samples of @a v in slabBox(@a xmin, @a xmax) of each lattice; the rest
    /// of the volume is not read (background, inactive).
    /// @details The slab's memory (slabBytes()) is checked against the bound (MemoryBudget.h)
    ///          before anything is read. The volume comes as float, as readVdb() gives it, with
    ///          the volume's name, transforms and metadata.
    /// @throw openvdb::IoError when the file has changed since it was checked (another inode,
    ///        size, modification or change time) or cannot be read; NotEnoughMemoryError when the slab does not fit
    BccFloatGrid readSlab(const Volume& v, int xmin, int xmax) const;

    /// @brief The heap readSlab(@a g, @a xmin, @a xmax) takes (as slabBytes() of a volume; for a
    /// grid of integers, with the float copy resampling makes of it).
    std::uint64_t slabBytes(const CartesianGrid& g, int xmin, int xmax) const;

    /// @brief Read the voxels of Cartesian grid @a g in slabBox(@a xmin, @a xmax), in the grid's
    /// own value type, with its name, transform and metadata; the rest is not read.
    /// @throw as readSlab() of a volume
    openvdb::GridBase::Ptr readSlab(const CartesianGrid& g, int xmin, int xmax) const;

private:
    VdbSlabReader() = default;
    /// @brief The grids at @a gridIndices read clipped to slabBox(@a xmin, @a xmax), after
    /// @a bytes are checked against the memory bound (the others are not read: null).
    openvdb::GridPtrVec readClipped(const std::vector<size_t>& gridIndices, int xmin, int xmax, std::uint64_t bytes,
        const std::string& what, openvdb::MetaMap& meta, std::vector<std::streamoff>& gridsAt) const;
    /// The file read now is the one checked (FileIdentity; without the device when deserialized).
    bool isTheCheckedFile(const FileIdentity& now) const;

    std::string mPath;
    FileIdentity mIdentity;
    bool mCompareDevice = true;
    std::vector<Volume> mVolumes;
    std::vector<CartesianGrid> mCartesian;
};

} // namespace bccvdb

// BccVdbLeafWriter.h: a BCC volume's .vdb file written a leaf at a time, for volumes larger
// than memory (a Cartesian file resampled out of core, ResampleVdbFile.h; docs/regions.md
// "Out of core"). OpenVDB writes a grid from a whole tree, its topology first and then every
// leaf's values, so a tree must be in memory whole. Here each leaf's values are written as it
// comes (to a spool file beside the target, in the bytes OpenVDB would write for it) and the
// trees keep only their topology (leaves without values: about 100 bytes a leaf instead of 2 KiB);
// finish() writes the file from the topology and the spool.
//
// The file reads back (readVdb(), OpenVDB, any tool) as writeVdb() of the volume with the same
// leaves would: the same grids, tags, topology, values and statistics metadata. (Implemented in
// src/io/VdbIO.cc, beside writeVdb(), whose tags and archive it shares.)
//
// @code
//     bccvdb::BccGrid<openvdb::FloatTree> description(T, origin, background); // no leaves
//     description.setName("fuel");
//     bccvdb::BccVdbLeafWriter<openvdb::FloatTree> writer("fuel_bcc.vdb", description, false);
//     writer.add(bccvdb::Lattice::Primary, std::move(leaf)); // any order, each origin once
//     writer.finish(nullptr);
// @endcode
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/Interrupt.h>

#include <openvdb/openvdb.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace bccvdb {

template <typename TreeT> class BccVdbLeafWriter
{
public:
    using ValueT = typename TreeT::ValueType;
    using LeafT = typename TreeT::LeafNodeType;

    /// @brief Start writing @a path (nothing is under it before finish()).
    /// @param description  the volume's name, transforms, classes, metadata and background; its
    ///                     trees must hold no leaf (the leaves come through add())
    /// @param signedFloodFill  after the last leaf, fill the inactive values and tiles of each
    ///                     tree as openvdb::tools::signedFloodFill() would (for a level set)
    /// @param inputs       files being read, never overwritten (AtomicFile.h)
    /// @throw openvdb::IoError as AtomicFile; openvdb::ValueError for a description with leaves
    BccVdbLeafWriter(const std::string& path, const BccGrid<TreeT>& description, bool signedFloodFill,
        const std::vector<std::string>& inputs = {});
    ~BccVdbLeafWriter();
    BccVdbLeafWriter(const BccVdbLeafWriter&) = delete;
    BccVdbLeafWriter& operator=(const BccVdbLeafWriter&) = delete;

    /// @brief Write @a leaf's values to the spool and keep its topology in lattice @a l's tree.
    /// @details Not thread-safe. With signedFloodFill, the leaf's inactive values are filled
    ///          first, as OpenVDB's fill does it leaf by leaf.
    /// @throw openvdb::ValueError for a null leaf or one whose origin was added before;
    ///        openvdb::IoError when the spool cannot be written
    void add(Lattice l, std::unique_ptr<LeafT> leaf);

    /// @brief Fill the tiles (signedFloodFill), write the file and put it under its name.
    /// @throw openvdb::IoError when writing fails (the target is left as it was);
    ///        InterruptedError when @a interrupter asks to stop (likewise)
    void finish(Interrupter* interrupter);

    std::uint64_t leaves() const; ///< added so far, both lattices
    /// The heap the topology and the records of the leaves added so far take.
    std::uint64_t heldBytes() const;
    /// Bytes of leaf values in the spool.
    std::uint64_t spoolBytes() const;

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

extern template class BccVdbLeafWriter<openvdb::FloatTree>;
extern template class BccVdbLeafWriter<openvdb::DoubleTree>;

} // namespace bccvdb

// ResampleVdbFile.h: a Cartesian grid too large for memory, from its .vdb file to a BCC .vdb
// file, slab by slab (issue 14; docs/regions.md, "Out of core"). The file is checked once
// (VdbSlabReader.h). A first pass reads it slab by slab for what the resampling needs of the
// whole (ResampleInputSummary: the active box that fixes the clip, the range and integrality of
// the values that fix the rounding). The second reads the input again in windows of whole lower
// nodes (128 indices along x) that overlap by one lower node, and makes from each window the
// output leaves whose kernel reach (under 128 indices) it is the first to hold
// (BccLeafResampler.h); they go to a BccVdbLeafWriter, which keeps only their topology. The file reads back as the one
// writeVdb() writes for resampleToBcc() of the whole grid: the same leaves, values, tiles and
// metadata. The memory is the trees' topology, one slab's read and a batch of leaves.
//
// @code
//     const bccvdb::VdbSlabReader file("big.vdb");
//     bccvdb::OutOfCoreResampleOptions opt;                 // Kaiser, T = √2·h
//     bccvdb::resampleVdbFileToBcc(file, file.cartesian("density"), "big_bcc.vdb", opt);
// @endcode
#pragma once

#include <bccvdb/io/VdbSlabReader.h>
#include <bccvdb/resample/Resample.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bccvdb {

/// @brief How resampleVdbFileToBcc() works.
struct OutOfCoreResampleOptions {
    /// As for resampleToBcc(): filter, spacing, rounding, clipping, threads; the interrupter is
    /// asked as each slab is read and made, and while the file is written.
    ResampleOptions resample;
    /// Input indices per read along x: a multiple of 128, at least 256; 0 picks the widest of
    /// 4096, 2048, ..., 256 whose reads are expected to fit in half of the memory that may be
    /// used (MemoryBudget.h).
    int readWidth = 0;
    std::vector<std::string> inputs; ///< files being read, never overwritten (the .vdb always)
    /// The BCC volume's name; empty: the grid's (as resampleToBcc() names it, "bcc" for an
    /// unnamed grid).
    std::string volumeName;
};

/// @brief What resampleVdbFileToBcc() did.
struct OutOfCoreResampleResult {
    double spacing = 0.0;                 ///< T of the BCC volume written
    openvdb::CoordBBox inputActiveBox;    ///< of the Cartesian grid's active voxels and tiles
    std::uint64_t leaves[2] = {0, 0};     ///< per lattice (Lattice order)
    std::uint64_t samples[2] = {0, 0};    ///< active samples per lattice
    openvdb::CoordBBox activeBox[2];      ///< of the active samples, per lattice
    size_t slabs = 0, reads = 0;          ///< windows that made leaves; reads of the file (both passes)
    int readWidth = 0;                    ///< input indices per read
    std::uint64_t mostReadBytes = 0;      ///< the largest read (VdbSlabReader::slabBytes())
    std::uint64_t mostLeafBytes = 0;      ///< the largest batch of leaves (BccLeafResampler::leavesBytes())
    std::uint64_t topologyBytes = 0;      ///< the writer's trees and records at the end
    std::uint64_t spoolBytes = 0;         ///< the leaves' values, spooled beside the target
    /// Seconds of the summary pass, of reading and resampling the slabs, and of writing the file.
    double summarySeconds = 0, resampleSeconds = 0, writeSeconds = 0;
};

/// True for the value types resampleVdbFileToBcc() takes ("float", "double", "int32", "int64").
bool resamplesOutOfCore(const std::string& valueType);

/// @brief Refuse a read width OutOfCoreResampleOptions::readWidth does not take (0, or a
/// multiple of 128 from 256 on). @throw openvdb::ValueError saying what it takes
void checkOutOfCoreReadWidth(int width);

/// @brief Resample Cartesian grid @a g of @a file to BCC and write the volume to @a vdbPath.
/// @details Float and double grids resample in their own precision (a double grid gives a
///          double pair, as resampleToBcc<DoubleTree>); int32 and int64 grids as float, as the
///          tool converts them. Nothing is under @a vdbPath until the whole file is written.
/// @throw openvdb::ValueError for a grid of another value type, a grid without active voxels,
///        and what resampleToBcc() refuses (options, transforms); NotEnoughMemoryError when a
///        read or a batch of leaves does not fit (the message says which); openvdb::IoError as
///        VdbSlabReader::readSlab() and BccVdbLeafWriter; InterruptedError
OutOfCoreResampleResult resampleVdbFileToBcc(const VdbSlabReader& file, const VdbSlabReader::CartesianGrid& g,
    const std::string& vdbPath, const OutOfCoreResampleOptions& options);

} // namespace bccvdb

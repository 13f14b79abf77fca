// Sweep.h: cell and triangle counts of a method at many isovalues in one pass over the cells.
//
// A cell's case changes only where the isovalue passes one of its vertex values, so sorting each
// cell's few values and adding its triangle and cell counts to a difference array over the
// isovalues gives every isovalue's counts at once (paper Section 9 meshes 255 isovalues).
//
// Example: the triangle counts of MMH on a BCC volume and of MC on its Cartesian source, at
// the paper's 255 isovalues, under the open boundary convention.
//
// @code
//     #include <bccvdb/extract/Sweep.h>
//
//     const std::vector<double> isovalues = bccvdb::byteIsovalues();      // 0.5, 1.5, ..., 254.5
//     bccvdb::ExtractionOptions options;
//     options.boundary = bccvdb::Boundary::AllActive;
//     const bccvdb::SweepCounts mmh =
//         bccvdb::sweepIsovalues(bccVolume, bccvdb::Method::MMH, isovalues, options);
//     const bccvdb::SweepCounts mc = bccvdb::sweepIsovaluesCartesian(*cartesianGrid, isovalues, options);
//     for (size_t k = 0; k < isovalues.size(); ++k)
//         std::cout << isovalues[k] << " " << mmh.triangles[k] << " " << mc.triangles[k] << "\n";
// @endcode
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/core/Method.h>

#include <cstdint>
#include <vector>

namespace bccvdb {

/// @brief Per-isovalue counts from a sweep; entry k belongs to isovalues[k].
struct SweepCounts {
    Method method = Method::MT;                  ///< the method counted
    std::vector<double> isovalues;               ///< as passed, in the grid's value units
    std::vector<std::uint64_t> cellsIntersected; ///< per isovalue: cells straddling it
    std::vector<std::uint64_t> triangles;        ///< per isovalue: triangles the mesh would have
    /// Cells examined: meshed under the boundary rule, in blocks whose range meets an isovalue.
    std::uint64_t cellsVisited = 0;
    /// Candidate blocks (8³ anchors) of the scan: the active leaves and their neighbours.
    std::uint64_t blocks = 0;
    /// Candidate blocks whose value range meets an isovalue; with one isovalue, the blocks an
    /// extraction visits (what its memory grows with, besides the mesh).
    std::uint64_t blocksVisited = 0;
};

/// @brief Counts of a BCC method at each isovalue, equal to what extractIsosurface() reports.
/// @param grid       the BCC volume (float or double samples)
/// @param method     any BCC method (not Method::MC)
/// @param isovalues  strictly increasing, finite, in the grid's value units (may be empty)
/// @param options    boundary rule, threads and interrupter as for extractIsosurface;
///                   countVisitedCells is ignored (cellsVisited is always counted)
/// @throw openvdb::ValueError for Method::MC, isovalues that are not finite and strictly
///        increasing, non-finite samples, an index out of the supported range, or a scan table
///        that would not fit in memory (as extractIsosurface)
/// @throw InterruptedError when options.interrupter asks to stop. Progress: the scan to 10%,
///        the one pass over the blocks to 100%.
/// @note Thread-safe: concurrent calls may share the same const grid. Runs in parallel
///       internally (TBB; options.threads workers). Memory: the scan's tables (as an
///       extraction's; no mesh) and two 64-bit counters per isovalue in each partial result of
///       the parallel reduction.
template<typename TreeT>
SweepCounts sweepIsovalues(const BccGrid<TreeT>& grid, Method method,
    const std::vector<double>& isovalues, const ExtractionOptions& options = {});

/// @brief Marching Cubes counts of a Cartesian grid at each isovalue, equal to what
/// marchingCubes() reports; GridT is openvdb::FloatGrid or openvdb::DoubleGrid.
/// Parameters, refusals (but for the method), progress and thread-safety as sweepIsovalues.
template<typename GridT>
SweepCounts sweepIsovaluesCartesian(const GridT& grid, const std::vector<double>& isovalues,
    const ExtractionOptions& options = {});

/// The paper's isovalues for 8-bit data: 0.5, 1.5, ..., 254.5 (255 values).
std::vector<double> byteIsovalues();

extern template SweepCounts sweepIsovalues(const BccGrid<openvdb::FloatTree>&, Method,
    const std::vector<double>&, const ExtractionOptions&);
extern template SweepCounts sweepIsovaluesCartesian(const openvdb::FloatGrid&,
    const std::vector<double>&, const ExtractionOptions&);
extern template SweepCounts sweepIsovalues(const BccGrid<openvdb::DoubleTree>&, Method,
    const std::vector<double>&, const ExtractionOptions&);
extern template SweepCounts sweepIsovaluesCartesian(const openvdb::DoubleGrid&,
    const std::vector<double>&, const ExtractionOptions&);

} // namespace bccvdb

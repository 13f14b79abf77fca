// Sweep.h: cell and triangle counts of a method at many isovalues in one pass over the cells.
//
// A cell's case changes only where the isovalue passes one of its vertex values, so sorting each
// cell's few values and adding its triangle and cell counts to a difference array over the
// isovalues gives every isovalue's counts at once (paper Section 9 meshes 255 isovalues).
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/core/Method.h>

#include <cstdint>
#include <vector>

namespace bccvdb {

/// @brief Per-isovalue counts from a sweep; entry k belongs to isovalues[k].
struct SweepCounts {
    Method method = Method::MT;
    std::vector<double> isovalues;
    std::vector<std::uint64_t> cellsIntersected;
    std::vector<std::uint64_t> triangles;
    /// Cells examined: meshed under the boundary rule, in blocks whose range meets an isovalue.
    std::uint64_t cellsVisited = 0;
    /// Candidate blocks (8³ anchors) of the scan: the active leaves and their neighbours.
    std::uint64_t blocks = 0;
    /// Candidate blocks whose value range meets an isovalue; with one isovalue, the blocks an
    /// extraction visits (what its memory grows with, besides the mesh).
    std::uint64_t blocksVisited = 0;
};

/// @brief Counts of a BCC method at each isovalue, equal to what extractIsosurface() reports.
/// @param isovalues  strictly increasing, finite
/// @throw openvdb::ValueError for Method::MC, unsorted isovalues or non-finite samples
template<typename TreeT>
SweepCounts sweepIsovalues(const BccGrid<TreeT>& grid, Method method,
    const std::vector<double>& isovalues, const ExtractionOptions& options = {});

/// @brief Marching Cubes counts of a Cartesian grid at each isovalue.
template<typename GridT>
SweepCounts sweepIsovaluesCartesian(const GridT& grid, const std::vector<double>& isovalues,
    const ExtractionOptions& options = {});

/// The paper's isovalues for 8-bit data: 0.5, 1.5, ..., 254.5.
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

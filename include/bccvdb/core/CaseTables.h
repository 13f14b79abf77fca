// CaseTables.h: the cells of every method and their isosurface case tables, generated from the
// cells' tetrahedral decomposition (never hand-typed), and the Section 8 triangles-per-cell model.
#pragma once

#include <bccvdb/core/Lattice.h>
#include <bccvdb/core/Method.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace bccvdb {

/// @brief One cell of a method, anchored at a primary sample p.
///
/// Every cell of every method is enumerated once per anchor primary sample p (for MC: once per
/// Cartesian voxel p). A vertex is a sample given by its lattice and its index *offset from p*:
/// the absolute sample is {lattice, p + offset}. For MC every vertex is on the primary lattice
/// (which is then simply the Cartesian grid).
struct CellDefinition {
    std::string name;                           ///< e.g. "tet x0", "oct y", "hex primary"
    std::vector<Sample> vertices;               ///< vertex offsets from the anchor
    /// Decomposition into tetrahedra (none for MC). For a cell with a centre vertex the index
    /// vertices.size() stands for the centre.
    std::vector<std::array<int, 4>> tetrahedra;
    /// MOAVG only: the case index has one more bit, for a virtual vertex at the cell's centre
    /// whose value is the mean of the real vertices. It never carries a mesh point.
    bool centreVertex = false;
};

/// @brief The isosurface case table of one cell.
///
/// Case index: bit i is set when vertex i's value is *below* the isovalue (value < iso, the
/// convention of OpenVDB's volumeToMesh; a value equal to the isovalue counts as above). For a
/// cell with a centre vertex, bit vertices.size() is the centre's.
/// Triangles list edge indices; the mesh point of edge e lies on the segment between its two
/// vertices where the linear interpolant equals the isovalue. Triangles are wound so that
/// (b - a) × (c - a), with the cell's real vertex positions, points towards the above side (the
/// extractor swaps two corners of each, into PolygonMesh's volumeToMesh winding).
struct CaseTable {
    std::vector<std::array<std::uint8_t, 2>> edges; ///< vertex index pairs that may carry points
    std::vector<std::uint32_t> caseOffsets;         ///< 2^bits + 1 offsets into triangles
    std::vector<std::array<std::uint8_t, 3>> triangles; ///< indices into edges, case after case

    /// Number of cases, 2^bits (bits: the cell's vertices, plus one for a centre vertex).
    int caseCount() const { return int(caseOffsets.size()) - 1; }
    /// Triangles of case @a caseIndex, which must lie in [0, caseCount()) (not checked).
    int triangleCount(int caseIndex) const
    {
        return int(caseOffsets[caseIndex + 1] - caseOffsets[caseIndex]);
    }
};

/// @brief All cells a method enumerates per anchor sample, each with its case table.
struct MethodCells {
    Method method; ///< the method these cells belong to
    std::vector<CellDefinition> cells;
    std::vector<CaseTable> tables; ///< tables[i] belongs to cells[i]
    /// Cells per sample of the lattice (MT 6, octahedra 1.5, MMH 1, MC 1), for Section 8.
    double cellsPerSample = 1.0;
};

/// @brief The cells and tables of a method, generated on first use (thread-safe) and cached.
///
/// Cells and their vertex order (offsets from the anchor p; a, b, c = x, y, z cyclically; ring
/// q0..q3 = secondary p, p-e_b, p-e_b-e_c, p-e_c):
/// - MT: 12 tetrahedra "tet a m" = {p, p+e_a, q_m, q_m+1} (primary, primary, secondary ×2).
/// - MO, MO3B, MMO: 3 octahedra "oct a" = {p, p+e_a, q0, q1, q2, q3}: spine 0-1, ring 2..5,
///   tetrahedra {0, 1, 2+m, 2+(m+1)%4}. MO and MO3B mesh the octahedron as Marching Octahedra
///   (case 3 always 3A / always 3B), MMO with the topology of its four tetrahedra (3B exactly
///   when the spine ends are the lone pair).
/// - MOAVG: the same octahedra with centreVertex: 8 tetrahedra {6, spine end, ring edge} around
///   the centre, whose bit (6) is set when the mean of the six values is below. Its two cases
///   with the centre on the other side of all six real vertices cannot occur and are empty.
/// - MMH: "hex primary" {p, secondary p, p+e_x, s(p-e_y), p+e_z, s(p-e_x), p+e_y, s(p-e_z)} and
///   "hex secondary" {s(p-(1,1,1)), p, s(p-(0,1,1)), p-e_y, s(p-(1,1,0)), p-e_x, s(p-(1,0,1)),
///   p-e_z}: spine 0-1, ring 2..7, tetrahedra {0, 1, 2+k, 2+(k+1)%6}. The last table edge is
///   the spine (0-1); only the cases that must keep an interior point use it.
/// - MC: the cube p+{0,1}³, vertex i at (i&1, i>>1&1, i>>2&1), 12 edges, no tetrahedra.
/// Table edges are the cell's edges in lexicographic vertex-pair order (plus MMH's spine).
/// Every straddling cell edge carries a point in every case, so neighbouring cells meet.
///
/// The first call for a method generates its tables (milliseconds: TableGenerationInfo::seconds);
/// every later call returns the same object, which lives until the program ends.
/// Thread-safe: generation runs once per method (std::call_once), and concurrent callers wait
/// for it.
/// @throw std::invalid_argument for a value outside Method; std::logic_error only if the
///        generator's own consistency checks fail (a bug, which the tests would show)
const MethodCells& methodCells(Method m);

/// @brief Section 8's model for one method, computed from our own table.
struct TheoreticalCounts {
    /// Mean over all cases but the two empty ones (MOAVG: the 124 cases whose six real
    /// vertices straddle, each with either centre bit).
    double trianglesPerCell = 0.0;
    int nonEmptyCases = 0;             ///< cases counted in the mean
    std::vector<int> histogram;        ///< histogram[k] = cases with exactly k triangles
    double paperTrianglesPerCell = 0.0; ///< the paper's figure (0 where it gives none)
};
/// @brief Section 8's model of method @a m, from the case table of the first cell of
/// methodCells(m). Computed on each call; thread-safe; throws as methodCells().
TheoreticalCounts theoreticalCounts(Method m);

/// @brief What the generator did for one method (reports and tests).
struct TableGenerationInfo {
    double seconds = 0.0; ///< wall time spent generating this method's cells and tables
    /// Per cell: the cases whose surface keeps a point on an interior edge (only MMH can, on its
    /// spine, which is then the last entry of the cell's edge list).
    std::vector<std::vector<int>> interiorVertexCases;
    /// Per cell: the cases that contain a tube (annulus) between two boundary loops.
    std::vector<std::vector<int>> annulusCases;
};
/// @brief The generation record of a method (generates the tables first if needed). The same
/// object on every call; thread-safe and throwing as methodCells().
const TableGenerationInfo& tableGenerationInfo(Method m);


/// @brief Section 8 extended: the prediction computed from our tables.
struct PredictedRatio {
    double cellsPerSample = 1.0; ///< as MethodCells::cellsPerSample
    /// Expected triangles per N^(2/3) (N = Cartesian samples): t·(cellsPerSample·√½)^(2/3) for
    /// BCC methods (a BCC volume of equal quality holds √½·N samples), t for MC.
    double trianglesPerN23 = 0.0;
    double ratioToMC = 0.0;      ///< trianglesPerN23 over MC's, both from our tables
    double paperRatioToMC = 0.0; ///< the paper's printed prediction (0 where it gives none)
};
/// @brief The prediction for method @a m (generates its tables and MC's if needed).
/// Thread-safe; throws as methodCells().
PredictedRatio predictedRatio(Method m);

/// @brief A plain-text report of Section 8's model from our tables (what `vdb_bcc -theory`
/// prints): triangles per cell, case histograms, predicted ratios against Marching Cubes, the
/// cases that keep an interior vertex, and generation times (milliseconds). Generates every
/// method's tables first if needed; thread-safe; throws as methodCells().
std::string formatTheoryReport();

} // namespace bccvdb

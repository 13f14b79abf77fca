// Extract.h: isosurface extraction from a BCC volume (MT, MO, MMO, MMH, ...) or from a Cartesian
// grid (MC), sparse and output-sensitive, into OpenVDB-style polygon lists. (Region.h meshes the
// cells of one index box, and merges such parts into exactly this mesh: docs/regions.md.)
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/Interrupt.h>
#include <bccvdb/core/Method.h>
#include <bccvdb/core/PolygonMesh.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bccvdb {

/// @brief What one extraction did, reported with every mesh.
struct ExtractionStats {
    std::uint64_t cellsVisited = 0;     ///< cells with at least one active vertex, in visited blocks
    std::uint64_t cellsIntersected = 0; ///< cells whose vertices lie on both sides of the isovalue
    std::uint64_t triangles = 0;        ///< mesh.triangles.size()
    std::uint64_t points = 0;           ///< mesh.points.size()
    std::uint64_t blocksVisited = 0;    ///< 8³ blocks of anchors whose value range straddled
    std::uint64_t blocksSkipped = 0;    ///< candidate blocks skipped by their value range
    /// Passes over the visited blocks that classify cells, made by this call: the count pass and
    /// the generate pass (2), plus one recount where an active tile makes a block own points of
    /// its neighbours. Nothing else in an extraction walks the cells (tests hold it to this).
    std::uint64_t cellPasses = 0;
    /// With ExtractionOptions::weldSamplePoints: points merged into another point on the same
    /// sample (or left unused by the merge), and triangles removed as degenerate.
    std::uint64_t weldedPoints = 0;
    std::uint64_t weldedTriangles = 0;
    /// Points left apart from their sample's others because merging them would have made the
    /// surface there other than a closed 2-manifold (a saddle exactly at the isovalue): each
    /// lies a 1/1024 of its edge off the sample (or, snapped, at its own crossing), so that no
    /// two points coincide and no triangle has zero area.
    std::uint64_t pointsKeptApart = 0;
    /// Add @a part's figures to these: the figures of disjoint parts of one extraction (regions,
    /// stretches, pieces) sum to the whole's.
    ExtractionStats& operator+=(const ExtractionStats& part)
    {
        cellsVisited += part.cellsVisited;
        cellsIntersected += part.cellsIntersected;
        triangles += part.triangles;
        points += part.points;
        blocksVisited += part.blocksVisited;
        blocksSkipped += part.blocksSkipped;
        cellPasses += part.cellPasses;
        weldedPoints += part.weldedPoints;
        weldedTriangles += part.weldedTriangles;
        pointsKeptApart += part.pointsKeptApart;
        return *this;
    }
    /// Triangles per intersected cell (0 when no cell is intersected).
    double trianglesPerCell() const
    {
        return cellsIntersected ? double(triangles) / double(cellsIntersected) : 0.0;
    }
};

/// @brief Which cells are meshed near the edge of the data.
enum class Boundary : std::uint8_t {
    /// A cell is meshed when at least one vertex is an active sample; its other vertices take
    /// the tree's value there (inactive value, tile value or background). With background 0
    /// this is the paper's extra layer of zero-valued secondary samples. The default.
    Active,
    /// Only cells whose vertices are all active samples (an open boundary).
    AllActive,
    /// Only cells whose primary vertices are all active; their secondary vertices may lie
    /// outside and read the tree's value there. For tetrahedra this is the paper's convention
    /// (Section 4): tetrahedra whose primary edge lies inside, closed by an extra layer of
    /// zero-valued secondary samples. On a Cartesian grid it equals AllActive.
    AllPrimaryActive,
};

/// Every boundary rule, in the order above. (The three name functions are thread-safe and never
/// throw.)
const std::vector<Boundary>& allBoundaries();
/// Command-line name: "active", "allactive", "primary" ("?" for a value outside the enum).
const char* boundaryName(Boundary b);
/// Parse a command-line name; false for an unknown one.
bool parseBoundary(const std::string& name, Boundary& out);

/// @brief How to extract. Every field has a default; `{}` is the usual choice.
/// How far along its edge, as a fraction of the edge's length, the sample weld puts a crossing
/// that lies exactly at a sample where it keeps that sample's points apart
/// (ExtractionStats::pointsKeptApart): the sample counts as above the isovalue (value <
/// isovalue is below), so the crossing lies just off it on the edge, far below any sampling
/// error and far above float resolution.
inline constexpr double kKeptApartFraction = 1.0 / 1024.0;

struct ExtractionOptions {
    Boundary boundary = Boundary::Active; ///< which cells near the edge of the data are meshed
    /// Worker threads (> 0: the call runs in a tbb::task_arena of that many); 0 uses TBB's
    /// default. The output is identical for every count.
    int threads = 0;
    /// Also count ExtractionStats::cellsVisited (a little extra work in the count pass); without
    /// it cellsVisited is 0.
    bool countVisitedCells = false;
    /// Progress and cancellation (Interrupt.h); null for none. Called from the worker threads.
    Interrupter* interrupter = nullptr;
    /// Also return a unit gradient normal per point (ExtractionResult::normals, towards larger
    /// values), estimated from the volume's samples as gradientNormals() does (core/Gradient.h):
    /// for a BCC volume from the BCC neighbourhood, fourth-order accurate. A parallel pass over
    /// the points after the mesh is made; off by default.
    bool gradientNormals = false;
    /// One point per sample where samples lie exactly at the isovalue. Every crossing edge that
    /// ends at such a sample puts its point there; with this on (the default) they become one
    /// point, and the triangles that the merge makes degenerate are removed: those with a
    /// repeated corner, and opposite pairs on the same three points (a lattice face at the
    /// isovalue with samples below on both sides). A sample's points stay apart where merging
    /// them would leave the surface around them other than a closed 2-manifold (two sheets
    /// touching at a saddle exactly at the isovalue; ExtractionStats::pointsKeptApart counts
    /// them), each moved a 1/1024 of its edge off the sample, so that none coincides. Off, the
    /// mesh is exactly what the case tables give (coincident points, zero-area triangles), e.g.
    /// to compare counts with the isovalue sweep. No effect, and no cost, when no sample equals
    /// the isovalue.
    bool weldSamplePoints = true;
    /// Snap crossings onto samples, as isosurface stuffing does (Labelle & Shewchuk 2007;
    /// docs/snapping.md): a crossing closer than snap × (its edge's length) to an end of its
    /// edge warps that sample onto the surface, to the nearest such crossing; the sample then
    /// counts as lying on the isovalue, so every crossing on its edges moves to it and the weld
    /// above merges them into one point and removes the triangles that collapse. Thin triangles
    /// beside samples go; every point stays a crossing of the interpolated surface, and the
    /// surface moves by at most about snap × edge length. In [0, 0.5); 0 (the default) snaps
    /// nothing. Snapping welds whatever weldSamplePoints says. Memory: up to 72 bytes a point
    /// more (the sample each point moves to, the groups) and then the weld's tables, checked.
    double snap = 0.0;
};

/// @brief What an extraction returns: the mesh and what it took to make it.
struct ExtractionResult {
    PolygonMesh mesh;
    ExtractionStats stats;
    /// With ExtractionOptions::gradientNormals, one unit normal per mesh point (zero where the
    /// gradient vanishes), as writeMesh() takes them; empty otherwise.
    std::vector<openvdb::Vec3s> normals;
};

/// @brief Extract the isosurface of a BCC volume.
/// @param grid      the BCC volume (float or double samples)
/// @param isovalue  in the grid's value units; a sample is below when value < isovalue
/// @param method    any BCC method (not Method::MC, which meshes Cartesian grids)
/// @param options   boundary rule, threads, statistics, interrupter
/// @return the welded mesh in world space (one point per intersected lattice edge used by a
///         face, plus MMH's case-13 spine points, and with options.weldSamplePoints one point per
///         sample lying exactly at the isovalue; triangles only), its statistics, and with
///         options.gradientNormals a normal per point. Points are numbered block by block (8³
///         blocks of primary anchors in (x, y, z) order). The mesh is the same for any thread
///         count.
/// @throw openvdb::ValueError for Method::MC, a non-finite isovalue, a NaN or infinite value
///        that the cells could read (any leaf voxel, active or not, any tile, or the background:
///        the message names one such sample), a leaf or active tile at an index of
///        magnitude 2^19 − 24 or more on some axis, a mesh of more than 2^32 − 1 points, a weld
///        (weldSamplePoints, snap) whose fans hold 2^32 − 1 or more triangle corners, or a
///        table or mesh that would not fit in memory: the count pass gives the exact triangle
///        and point counts, and the mesh is checked against the bound (checkAllocation in
///        MemoryBudget.h) before it is allocated, with those counts in the message.
/// @throw InterruptedError when options.interrupter asks to stop (nothing is returned, nothing
///        is leaked). Progress: the scan to 10%, the count pass to 50% (55% with the rare recount),
///        the generate pass to 100%.
/// @note Thread-safe: concurrent calls may share the same const grid. Runs in parallel
///       internally (TBB; options.threads workers).
///
/// @code
///     bccvdb::ExtractionOptions options;
///     options.threads = 4;
///     const bccvdb::ExtractionResult r = bccvdb::extractIsosurface(volume, 0.5, bccvdb::Method::MMH, options);
///     std::cout << r.stats.triangles << " triangles\n";
/// @endcode
template<typename TreeT>
ExtractionResult extractIsosurface(const BccGrid<TreeT>& grid, double isovalue, Method method,
    const ExtractionOptions& options);

/// @brief The common call: the mesh alone, with the default options. Throws as the full call.
template<typename TreeT>
PolygonMesh extractIsosurface(const BccGrid<TreeT>& grid, double isovalue, Method method)
{
    return extractIsosurface(grid, isovalue, method, ExtractionOptions()).mesh;
}

/// @brief Marching Cubes on a Cartesian scalar grid (float or double), with the same conventions,
/// refusals, progress and thread-safety as extractIsosurface.
/// @param grid      openvdb::FloatGrid or openvdb::DoubleGrid; points come out in world units,
///                  through its transform
/// @param isovalue  in the grid's value units
/// @param options   boundary rule (AllPrimaryActive equals AllActive here), threads, statistics,
///                  interrupter
template<typename GridT>
ExtractionResult marchingCubes(const GridT& grid, double isovalue, const ExtractionOptions& options);

/// @brief The common call: the mesh alone, with the default options. Throws as the full call.
template<typename GridT>
PolygonMesh marchingCubes(const GridT& grid, double isovalue)
{
    return marchingCubes(grid, isovalue, ExtractionOptions()).mesh;
}

// Instantiated for float and double trees. Double samples are classified after conversion to
// float (against the smallest float not below the isovalue), so a double sample within float
// rounding of the isovalue may count as not below it; points are interpolated in double from the
// samples converted to float.
extern template ExtractionResult extractIsosurface(const BccGrid<openvdb::FloatTree>&, double, Method,
    const ExtractionOptions&);
extern template ExtractionResult extractIsosurface(const BccGrid<openvdb::DoubleTree>&, double, Method,
    const ExtractionOptions&);
extern template ExtractionResult marchingCubes(const openvdb::FloatGrid&, double, const ExtractionOptions&);
extern template ExtractionResult marchingCubes(const openvdb::DoubleGrid&, double, const ExtractionOptions&);

} // namespace bccvdb

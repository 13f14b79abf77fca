// Extract.h: isosurface extraction from a BCC volume (MT, MO, MMO, MMH, ...) or from a Cartesian
// grid (MC), sparse and output-sensitive, into OpenVDB-style polygon lists.
#pragma once

#include <bccvdb/BccGrid.h>
#include <bccvdb/Method.h>
#include <bccvdb/PolygonMesh.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bccvdb {

/// @brief What one extraction did, reported with every mesh.
struct ExtractionStats {
    std::uint64_t cellsVisited = 0;     ///< cells with at least one active vertex, in visited blocks
    std::uint64_t cellsIntersected = 0; ///< cells whose vertices lie on both sides of the isovalue
    std::uint64_t triangles = 0;
    std::uint64_t points = 0;
    std::uint64_t blocksVisited = 0;    ///< 8³ blocks of anchors whose value range straddled
    std::uint64_t blocksSkipped = 0;    ///< candidate blocks skipped by their value range
    /// Passes over the visited blocks that classify cells, made by this call: the count pass and
    /// the generate pass (2), plus one recount where an active tile makes a block own points of
    /// its neighbours. Nothing else in an extraction walks the cells (tests hold it to this).
    std::uint64_t cellPasses = 0;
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

/// Every boundary rule, in the order above.
const std::vector<Boundary>& allBoundaries();
/// Command-line name: "active", "allactive", "primary".
const char* boundaryName(Boundary b);
/// Parse a command-line name; false for an unknown one.
bool parseBoundary(const std::string& name, Boundary& out);

struct ExtractionOptions {
    Boundary boundary = Boundary::Active;
    /// Worker threads; 0 uses TBB's default. The output is identical for every count.
    int threads = 0;
};

/// @brief Extract the isosurface of a BCC volume.
/// @param grid      the BCC volume
/// @param isovalue  in the grid's value units; a sample is below when value < isovalue
/// @param method    any BCC method (not Method::MC)
/// @param stats     optional: filled with what the extraction did
/// @return the welded mesh in world space: one point per intersected lattice edge used by a
///         face (plus MMH's case-13 spine points), triangles only.
/// @throw openvdb::ValueError for Method::MC, if an active sample is NaN or infinite, or if a
///        table or the mesh would not fit in memory: the counting pass gives the exact triangle
///        and point counts, and the mesh is checked against the bound (checkAllocation in
///        MemoryBudget.h) before it is allocated, with those counts in the message.
template<typename TreeT>
PolygonMesh extractIsosurface(const BccGrid<TreeT>& grid, double isovalue, Method method,
    ExtractionStats* stats = nullptr, const ExtractionOptions& options = {});

/// @brief Marching Cubes on a Cartesian scalar grid, with the same conventions and refusals as
/// above.
template<typename GridT>
PolygonMesh marchingCubes(const GridT& grid, double isovalue, ExtractionStats* stats = nullptr,
    const ExtractionOptions& options = {});

// Instantiated for float and double trees (double samples are classified exactly; points are
// interpolated in double from the samples converted to float).
extern template PolygonMesh extractIsosurface(const BccGrid<openvdb::FloatTree>&, double, Method,
    ExtractionStats*, const ExtractionOptions&);
extern template PolygonMesh extractIsosurface(const BccGrid<openvdb::DoubleTree>&, double, Method,
    ExtractionStats*, const ExtractionOptions&);
extern template PolygonMesh marchingCubes(const openvdb::FloatGrid&, double, ExtractionStats*,
    const ExtractionOptions&);
extern template PolygonMesh marchingCubes(const openvdb::DoubleGrid&, double, ExtractionStats*,
    const ExtractionOptions&);

} // namespace bccvdb

// Region.h: exact chunked extraction. The cells anchored in one index box of the primary lattice
// (of the grid, for Marching Cubes) are meshed on their own, with every point keyed by the
// lattice edge it lies on, so that the meshes of any partition into boxes merge into exactly the
// mesh extractIsosurface() (or marchingCubes()) makes of the whole volume (docs/regions.md).
#pragma once

#include <bccvdb/extract/Extract.h>

#include <openvdb/math/Transform.h>

#include <cstdint>
#include <vector>

namespace bccvdb {

/// @brief A point of a region mesh that lies on a sample, or, with ExtractionOptions::snap,
/// within snap of an end of its edge: what the sample weld and snapping of the merge need
/// (mergeRegionMeshes()).
struct RegionSamplePoint {
    std::uint64_t sample = 0; ///< the sample: its lattice and index, packed (an opaque key)
    std::uint32_t point = 0;  ///< index into RegionMesh::mesh.points
    /// How far the point lies from the sample along its edge, as a fraction of the edge's
    /// length: 0 on the sample, below ExtractionOptions::snap otherwise.
    double fraction = 0.0;
    bool operator==(const RegionSamplePoint& o) const
    {
        return sample == o.sample && point == o.point && fraction == o.fraction;
    }
};

/// @brief The part of an extraction made by the cells anchored in one region, before the weld,
/// with what mergeRegionMeshes() needs to put the parts of a partition together exactly.
struct RegionMesh {
    openvdb::CoordBBox region; ///< the anchors (primary lattice, or the grid's, index space)
    /// Un-welded and un-snapped, whatever the options say (the merge welds and snaps): the
    /// triangles of the region's cells (the winding of Extract.h), and their points, plus the
    /// points the region owns (regionOwnsKey()) that cells of other regions use, which no
    /// triangle of this one uses. World space, as extractIsosurface() puts them.
    PolygonMesh mesh;
    /// Per point: the lattice edge it lies on (regionKeySample(), regionKeySlot()), ascending.
    /// The same edge gives the same key, and the same point bit for bit, in every region.
    std::vector<std::uint64_t> pointKeys;
    /// Per triangle: its cell's anchor, packed so that key order is the whole extraction's
    /// order of triangles (non-decreasing; the merge restores that order with it).
    std::vector<std::uint64_t> triangleAnchors;
    /// The points on samples (with options.weldSamplePoints) or within snap of one (with
    /// options.snap > 0), ordered by point.
    std::vector<RegionSamplePoint> samplePoints;
    /// The region's own: cells and triangles of its anchors, points of its mesh, blocks it
    /// visited (blocks cut by several regions count in each); no weld statistics.
    ExtractionStats stats;
    // What the merge needs and checks: every part must agree on these.
    Method method = Method::MT;
    double isovalue = 0.0;
    Boundary boundary = Boundary::Active;
    bool weldSamplePoints = true;
    double snap = 0.0;
    openvdb::math::Transform::ConstPtr transform; ///< the volume's (primary) transform
};

/// How far beyond a region's box, along each axis, extractRegion() may read the volume: its
/// cells one sample, its blocks' scan the leaves within two blocks (16 indices) of its blocks,
/// and 8 for the block alignment (docs/regions.md, "How far the cells reach"). The samples of
/// the box grown by this much are all a region's mesh needs.
constexpr int kRegionReadHalo = 24;

/// @brief Extract the cells of a BCC volume anchored in an index box of the primary lattice.
/// @details A cell is anchored at a primary sample (docs/cell-geometry.md); the region's cells
///          read samples up to one index beyond the box (docs/regions.md gives each method's
///          reach), so the region's mesh is the one the whole volume's cells there make: the
///          meshes of disjoint boxes that cover the anchors (regionDomain()), merged with
///          mergeRegionMeshes(), are the mesh extractIsosurface(grid, isovalue, method, options)
///          returns, point for point and triangle for triangle, in the same order.
///          Only the leaves within two blocks (16 indices) of the box are read.
/// @param grid      the BCC volume (float or double samples)
/// @param region    the anchors, inclusive, in primary index space; it may reach beyond the
///                  data (the part outside meshes nothing)
/// @param isovalue  in the grid's value units; a sample is below when value < isovalue
/// @param method    any BCC method (not Method::MC)
/// @param options   as for extractIsosurface(); weldSamplePoints and snap are applied by the
///                  merge, which takes them from the parts; gradientNormals is refused
/// @return the region's un-welded mesh, its keys and the records of its points on samples;
///         an empty mesh where the region's cells meet no surface
/// @throw openvdb::ValueError for an empty region (min above max on some axis), for
///        options.gradientNormals (normals are per point of the merged mesh: call
///        gradientNormals() on it), and everything extractIsosurface() refuses
/// @throw InterruptedError as extractIsosurface()
/// @note Thread-safe as extractIsosurface(); the result is the same for any thread count.
template <typename TreeT>
RegionMesh extractRegion(const BccGrid<TreeT>& grid, const openvdb::CoordBBox& region,
    double isovalue, Method method, const ExtractionOptions& options);

/// @brief Marching Cubes on the cells of a Cartesian grid anchored in an index box (the cube at
/// anchor p has the voxels p + {0, 1}³), with the conventions, refusals and guarantees of
/// extractRegion(); the merged parts equal marchingCubes(grid, isovalue, options).
template <typename GridT>
RegionMesh marchingCubesRegion(const GridT& grid, const openvdb::CoordBBox& region, double isovalue,
    const ExtractionOptions& options);

/// @brief Merge the region meshes of a partition into one mesh: points with the same key become
/// one, points and triangles are put in the whole extraction's order, and then the sample weld
/// and snapping run as extractIsosurface() runs them (with the parts' weldSamplePoints and snap),
/// so that the meshes of disjoint regions covering every anchor give exactly the mesh of the
/// whole volume: the same points bit for bit, the same triangles in the same order.
/// @param parts  the region meshes (consumed: each is freed once copied)
/// @param threads  worker threads for the sorts (0: TBB's default)
/// @return the merged mesh; its stats: points, triangles and the weld's, cellsIntersected,
///         cellsVisited and cellPasses summed over the parts (exact for disjoint regions),
///         blocksVisited and blocksSkipped summed (a block cut by several regions counts in each)
/// @throw openvdb::ValueError when the parts disagree on the method, isovalue, boundary rule,
///        weld, snap or transform, when two parts give one key different positions (they were
///        not extracted from the same volume), or when a part's arrays do not match its mesh;
///        a mesh over the memory bound (MemoryBudget.h) is refused before it is allocated.
///        No parts give an empty mesh.
/// @note Overlapping regions give the cells they share twice: the merge does not check that
///       the regions are disjoint (regionOwnerOfKey() helps to check a partition).
ExtractionResult mergeRegionMeshes(std::vector<RegionMesh> parts, int threads = 0);

/// @brief The box of anchors that a partition into regions must cover: every anchor whose cells
/// can read an active sample (or active tile) of either lattice under the method's reach, grown
/// by one index so that it also holds the canonical sample of every edge those cells use (so
/// regionOwnerOfKey() finds an owner for every point). Empty for an empty volume.
template <typename TreeT>
openvdb::CoordBBox regionDomain(const BccGrid<TreeT>& grid, Method method);
/// @brief The same from boxes that hold each lattice's active samples and tiles (in its own
/// index space), for a volume not in memory (VdbSlabReader::Volume::bounds); larger boxes give
/// a larger domain, whose partitions still give the whole mesh.
openvdb::CoordBBox regionDomain(
    const openvdb::CoordBBox& primaryActive, const openvdb::CoordBBox& secondaryActive, Method method);
/// @brief The same for Marching Cubes on a Cartesian grid.
template <typename GridT> openvdb::CoordBBox regionDomain(const GridT& grid);

/// @brief Boxes of @a size anchors (the last ones along each axis clipped), starting at
/// @a domain's minimum, that tile @a domain exactly, in (x, y, z) order of their corners.
/// @throw openvdb::ValueError for a size below 1 on some axis or more than 2^31 boxes
std::vector<openvdb::CoordBBox> partitionRegion(
    const openvdb::CoordBBox& domain, const openvdb::Coord& size);

/// The canonical sample of the edge a point key names: the lower end of a lattice edge (primary
/// for slots 0–2, secondary for 3–5), the primary end of a diagonal edge (slots 6–13); index
/// space of its lattice (docs/cell-geometry.md numbers the slots).
openvdb::Coord regionKeySample(std::uint64_t key);
/// The slot (0–13) of the edge a point key names.
int regionKeySlot(std::uint64_t key);

/// @brief The ownership rule: a region owns the points whose edge's canonical sample
/// (regionKeySample()) lies in its box. In a partition each key then has exactly one owner, and
/// the owner's mesh holds that point (a region's mesh carries the points it owns that other
/// regions' cells use), so a writer that emits each region's owned points emits every point once.
inline bool regionOwnsKey(const openvdb::CoordBBox& region, std::uint64_t key)
{
    return region.isInside(regionKeySample(key));
}

/// @brief Which box of @a partition owns @a key (regionOwnsKey()): its index, or -1 where none
/// does (the partition does not cover regionDomain()). The first, if boxes overlap.
int regionOwnerOfKey(const std::vector<openvdb::CoordBBox>& partition, std::uint64_t key);

extern template RegionMesh extractRegion(const BccGrid<openvdb::FloatTree>&,
    const openvdb::CoordBBox&, double, Method, const ExtractionOptions&);
extern template RegionMesh extractRegion(const BccGrid<openvdb::DoubleTree>&,
    const openvdb::CoordBBox&, double, Method, const ExtractionOptions&);
extern template RegionMesh marchingCubesRegion(
    const openvdb::FloatGrid&, const openvdb::CoordBBox&, double, const ExtractionOptions&);
extern template RegionMesh marchingCubesRegion(
    const openvdb::DoubleGrid&, const openvdb::CoordBBox&, double, const ExtractionOptions&);
extern template openvdb::CoordBBox regionDomain(const BccGrid<openvdb::FloatTree>&, Method);
extern template openvdb::CoordBBox regionDomain(const BccGrid<openvdb::DoubleTree>&, Method);
extern template openvdb::CoordBBox regionDomain(const openvdb::FloatGrid&);
extern template openvdb::CoordBBox regionDomain(const openvdb::DoubleGrid&);

} // namespace bccvdb

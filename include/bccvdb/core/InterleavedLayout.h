// InterleavedLayout.h: dense arrays <-> grids. The paper's Eq. 7 layout stores a BCC volume as one
// nx×ny×nz array whose even z planes are primary samples and odd z planes secondary samples
// (half a spacing along x, y and z further on); the Cartesian layout is the plain x-fastest array.
// Raw files, other tools and the paper's datasets use these layouts; bccvdb works on sparse grids.
#pragma once

#include <bccvdb/core/BccGrid.h>

#include <openvdb/openvdb.h>

#include <cstddef>
#include <vector>

namespace bccvdb {

/// @brief Where an nx×ny×nz array in the Eq. 7 layout lies on the BCC lattice.
///
/// Element (x, y, z), stored at `x + nx·(y + ny·z)`, holds
/// - for even z: primary sample `start + (x, y, z/2)`,
/// - for odd z: secondary sample `start + (x, y, (z−1)/2)`,
/// so with spacing T and primary sample `start` at world position O, element (x,y,z) lies at
/// `O + T·(x + ½(z mod 2), y + ½(z mod 2), z/2)` (Eq. 7 of the paper). An odd nz is legal: the
/// last plane is then primary (the paper's Tooth is 181×181×227).
struct InterleavedExtent {
    /// Primary index of element (0,0,0), which is also the secondary index of element (0,0,1).
    openvdb::Coord start{0, 0, 0};
    int nx = 0;
    int ny = 0;
    int nz = 0; ///< planes: (nz+1)/2 primary, nz/2 secondary

    /// Planes (z layers of the array) holding primary samples: the even ones.
    int primaryPlanes() const { return (nz + 1) / 2; }
    /// Planes holding secondary samples: the odd ones.
    int secondaryPlanes() const { return nz / 2; }
    /// True when any dimension is not positive.
    bool empty() const { return nx <= 0 || ny <= 0 || nz <= 0; }
    /// Number of array elements (0 if empty).
    size_t size() const { return empty() ? 0 : size_t(nx) * size_t(ny) * size_t(nz); }
    /// Array offset of element (x, y, z), in elements (not checked against the dimensions).
    size_t offset(int x, int y, int z) const
    {
        return size_t(x) + size_t(nx) * (size_t(y) + size_t(ny) * size_t(z));
    }
    /// The sample stored in element (x, y, z).
    Sample sampleAt(int x, int y, int z) const
    {
        return Sample{
            (z & 1) ? Lattice::Secondary : Lattice::Primary, start + openvdb::Coord(x, y, z >> 1)};
    }
    /// Index-space box of the samples of one lattice held in the array (empty box if none).
    openvdb::CoordBBox indexBox(Lattice l) const;
};

/// @brief The smallest extent whose array holds every active sample of @a grid.
/// @details Plane 0 is always a primary plane, so `start.z` is the lowest k of any active
///          sample on either lattice; the array of a volume made by interleavedToBcc() gets its
///          original dimensions back. An empty extent (nz == 0) if nothing is active.
///          Only reads the volume: concurrent calls on the same const volume are fine.
InterleavedExtent interleavedExtent(const BccFloatGrid& grid);

/// @brief Make a BCC volume from an array in the Eq. 7 layout; every sample becomes active.
/// @param data        nx·ny·nz values, x fastest, then y, then z (see InterleavedExtent)
/// @param nx,ny,nz    array dimensions (> 0); primary planes (nz+1)/2, secondary planes nz/2
/// @param spacing     lattice spacing T in world units (> 0): the distance between neighbouring
///                    elements along x or y; planes are T/2 apart along z
/// @param origin      world position of element (0,0,0), i.e. of primary sample (0,0,0)
/// @param background  value of the samples not stored (outside the array)
/// @return a volume called "bcc" (see BccGrid's constructor)
/// @throw openvdb::ValueError for non-positive dimensions, dimensions whose element count
///        cannot be addressed, a null @a data or a spacing that is not positive and finite
/// @note Builds the leaves in parallel (TBB), reading @a data only. It does not check the memory
///       bound itself (readRawBcc does, with estimateRawImportBytes, before reading).
BccFloatGrid interleavedToBcc(const float* data, int nx, int ny, int nz, double spacing = 1.0,
    const openvdb::Vec3d& origin = openvdb::Vec3d(0.0), float background = 0.0f);

/// @brief Copy a BCC volume into an array in the Eq. 7 layout.
/// @param grid    the volume
/// @param extent  which samples go where; use interleavedExtent(grid) for all active samples.
///                Elements whose sample is not active get the value the tree reports there.
/// @return extent.size() values, x fastest
/// @throw openvdb::ValueError if @a extent is empty or its size does not fit in memory indices
/// @note Runs in parallel over planes (TBB), each task with its own accessors: concurrent calls
///       on the same const volume are fine.
std::vector<float> bccToInterleaved(const BccFloatGrid& grid, const InterleavedExtent& extent);

/// @brief Make a Cartesian grid from an x-fastest array; every voxel becomes active.
/// @param data        nx·ny·nz values, x fastest, then y, then z; element (x,y,z) becomes voxel
///                    (x,y,z)
/// @param voxelSize   voxel size in world units (> 0)
/// @param origin      world position of voxel (0,0,0)
/// @param background  the grid's background value
/// @throw openvdb::ValueError for non-positive dimensions, dimensions whose element count cannot
///        be addressed, a null @a data or a voxel size that is not positive and finite
/// @note Builds the leaves in parallel (TBB); no memory check of its own (as interleavedToBcc).
openvdb::FloatGrid::Ptr denseToGrid(const float* data, int nx, int ny, int nz,
    double voxelSize = 1.0, const openvdb::Vec3d& origin = openvdb::Vec3d(0.0),
    float background = 0.0f);

/// @brief Copy the voxels of @a box (index space, inclusive) into an x-fastest array.
/// @details Voxels that are not active get the value the tree reports there. The array holds
///          box.volume() floats (4 bytes each), allocated without a memory check. Runs in
///          parallel over z slices (TBB); concurrent calls on the same const grid are fine.
/// @throw openvdb::ValueError if @a box is empty or its element count cannot be addressed
std::vector<float> gridToDense(const openvdb::FloatGrid& grid, const openvdb::CoordBBox& box);

} // namespace bccvdb

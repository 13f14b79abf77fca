// Synthetic.h: analytic test volumes sampled on both lattices: the Marschner–Lobb function (the
// paper's synthetic data set, Section 9) and narrow-band level sets of a sphere, plus the helpers
// that sample any function on a Cartesian or a BCC lattice. Every generator refuses a volume that
// would not fit in memory before allocating it (checkAllocation in MemoryBudget.h: an
// openvdb::ValueError with the estimate and the bound).
#pragma once

#include <bccvdb/core/BccGrid.h>

#include <openvdb/openvdb.h>

#include <functional>

namespace bccvdb {

/// A scalar function of a world-space position. The samplers call it from several TBB worker
/// threads at once, so it must be thread-safe (a pure function is).
using ScalarFunction = std::function<double(const openvdb::Vec3d&)>;

// ---------------------------------------------------------------------------------------------
// Sampling arbitrary functions

/// @brief Sample @a f at the voxels of @a box on a Cartesian lattice, all of them active.
/// @param f          evaluated at world positions `origin + voxelSize·(i,j,k)`
/// @param box        index box to fill (inclusive); nothing outside is stored
/// @param voxelSize  voxel size h in world units (> 0)
/// @param origin     world position of voxel (0,0,0)
/// @param background value of the unstored voxels
/// @return an unnamed grid; an empty one for an empty box
/// @note Runs in parallel over leaves; @a f must be safe to call from several threads.
/// @throw openvdb::ValueError for a voxel size that is not positive and finite, or a box whose
///        grid would not fit in memory (estimateDenseFloatGridBytes, checked by checkAllocation
///        before anything is allocated)
openvdb::FloatGrid::Ptr sampleCartesian(const ScalarFunction& f, const openvdb::CoordBBox& box,
    double voxelSize, const openvdb::Vec3d& origin = openvdb::Vec3d(0.0), float background = 0.0f);

/// @brief Sample @a f at the samples of @a box on a BCC lattice, all of them active.
/// @param f        evaluated at `origin + T·(i,j,k)` (primary) and `origin + T·(i+½,j+½,k+½)`
///                 (secondary)
/// @param box      index box of each lattice to fill (inclusive); nothing outside is stored
/// @param spacing  lattice spacing T in world units (> 0)
/// @param origin   world position of primary sample (0,0,0)
/// @param background value of the unstored samples (both lattices)
/// @return a volume called "bcc"
/// @note Runs in parallel over leaves, as sampleCartesian; @a f must be thread-safe.
/// @throw openvdb::ValueError for a spacing that is not positive and finite, or boxes whose
///        grids would not fit in memory (checked before anything is allocated)
BccFloatGrid sampleBcc(const ScalarFunction& f, const BccBox& box, double spacing,
    const openvdb::Vec3d& origin = openvdb::Vec3d(0.0), float background = 0.0f);

// ---------------------------------------------------------------------------------------------
// Marschner–Lobb

/// @brief The Marschner–Lobb test function on [−1,1]³, in [0,1]:
/// `ρ = (1 − sin(πz/2) + α(1 + cos(2π f_M cos(π r/2)))) / (2(1+α))`, `r = √(x²+y²)`.
/// @param p   position in world units (the function is defined for any p; its domain is [−1,1]³)
/// @param fM  modulation frequency f_M (6 in the paper and in Marschner & Lobb 1994)
/// @param alpha  α (0.25)
/// @return ρ (dimensionless). Pure: thread-safe, never throws.
double marschnerLobb(const openvdb::Vec3d& p, double fM = 6.0, double alpha = 0.25);

/// @brief Marschner–Lobb on an n³ Cartesian lattice over [−1,1]³.
/// Voxel (i,j,k) lies at world `−1 + 2·(i,j,k)/(n−1)`: voxel size 2/(n−1), voxel (0,0,0) at
/// (−1,−1,−1), voxel (n−1,n−1,n−1) at (1,1,1); all n³ voxels active, background 0.
/// @param n          samples per axis (≥ 2)
/// @param eightBit   store `round(255·ρ)` (integers 0…255, as the paper's 8-bit data) instead of ρ
/// @return a grid named "marschner_lobb"; sampled in parallel (TBB)
/// @throw openvdb::ValueError if n < 2, or if the grid would not fit in memory (checked before
///        it is allocated)
openvdb::FloatGrid::Ptr createCartesianMarschnerLobb(int n, bool eightBit = false);

/// @brief Marschner–Lobb on a BCC lattice over [−1,1]³, as the paper's 28×28×56 for m = 28.
/// Spacing T = 2/(m−1), primary (0,0,0) at (−1,−1,−1): primary (i,j,k) ∈ [0,m)³ at
/// `−1 + T·(i,j,k)` and secondary (i,j,k) ∈ [0,m)³ at `−1 + T·(i+½,j+½,k+½)`, so the last
/// secondary layer lies half a cell outside the domain, as in the paper (Section 4). In the
/// paper's interleaved layout (Eq. 7) that is m × m samples per plane and 2m planes.
/// @param m          primary samples per axis (≥ 2)
/// @param eightBit   as for createCartesianMarschnerLobb
/// @return a volume named "marschner_lobb"; sampled in parallel (TBB)
/// @throw openvdb::ValueError if m < 2, or if the volume would not fit in memory (checked before
///        it is allocated)
BccFloatGrid createBccMarschnerLobb(int m, bool eightBit = false);

// ---------------------------------------------------------------------------------------------
// Level-set spheres

/// @brief Peak of createCartesianLevelSetSphere (openvdb::tools::createLevelSetSphere), for the
/// same arguments: the leaves that the band crosses (counted per column of leaves, exactly up
/// to a radius of about 8000 voxels), and the partial trees that OpenVDB fills on each worker
/// thread and then merges.
/// @param radius, center  world units
/// @param voxelSize       world units (> 0)
/// @param halfWidth       band half-width in voxels
/// @return bytes, saturating at UINT64_MAX; 0 for arguments that are not positive and finite
///         (the generator refuses those itself). The figure grows with the current TBB arena's
///         thread count. Thread-safe, never throws.
std::uint64_t estimateCartesianLevelSetSphereBytes(
    double radius, const openvdb::Vec3d& center, double voxelSize, double halfWidth);

/// @brief Peak of createBccLevelSetSphere, for the same arguments: the band's leaves on both
/// lattices (counted as for the Cartesian sphere) and the column lists they are built in.
/// @param radius, center  world units
/// @param spacing         lattice spacing T in world units (> 0)
/// @param halfWidth       band half-width in units of T
/// @param origin          world position of primary sample (0,0,0)
/// @return bytes, saturating at UINT64_MAX; 0 for arguments that are not positive and finite.
///         Thread-safe, never throws.
std::uint64_t estimateBccLevelSetSphereBytes(double radius, const openvdb::Vec3d& center,
    double spacing, double halfWidth, const openvdb::Vec3d& origin = openvdb::Vec3d(0.0));

/// @brief Narrow-band level set of a sphere on a Cartesian lattice: openvdb::tools::
/// createLevelSetSphere, here so that callers need not include OpenVDB's tools headers.
/// @param radius     sphere radius in world units
/// @param center     sphere centre in world units
/// @param voxelSize  voxel size h in world units; voxel (0,0,0) lies at the world origin
/// @param halfWidth  band half-width in voxels (> 1)
/// @throw openvdb::ValueError if the grid would not fit in memory (the estimate above, checked
///        before OpenVDB allocates), and from OpenVDB if radius ≤ 0, voxelSize ≤ 0 or
///        halfWidth ≤ 1
/// @note Runs in parallel internally (OpenVDB's threaded rasteriser, TBB).
openvdb::FloatGrid::Ptr createCartesianLevelSetSphere(float radius, const openvdb::Vec3f& center,
    float voxelSize, float halfWidth = float(openvdb::LEVEL_SET_HALF_WIDTH));

/// @brief Narrow-band signed-distance level set of a sphere on a BCC lattice, the BCC twin of
/// openvdb::tools::createLevelSetSphere.
///
/// Every sample (of either lattice) whose signed distance `d = |p − center| − radius` satisfies
/// `|d| < halfWidth·T` is active and holds d (world units, negative inside). Both grids have
/// background `halfWidth·T`, grid class GRID_LEVEL_SET, and are signed-flood-filled, so that
/// inactive samples and tiles inside the sphere read `−halfWidth·T` and those outside
/// `+halfWidth·T`. Only the band is visited: the work and memory grow with the band's volume,
/// not with the bounding cube's (a radius of 800·T takes seconds).
///
/// @param radius     sphere radius in world units (> 0)
/// @param center     sphere centre in world units
/// @param spacing    lattice spacing T in world units. The BCC lattice with the sample density
///                   closest to a Cartesian one of voxel size h is not T = h but T = √2·h, which
///                   is what resampleToBcc uses; pass that for a like-for-like comparison.
/// @param halfWidth  band half-width in units of T (> 1), like createLevelSetSphere's in voxels.
///                   For the same band in world units as a Cartesian sphere of voxel size h and
///                   half-width w, pass `w·h/T` (or use createBccLevelSetSphereWorldBand).
/// @param origin     world position of primary sample (0,0,0)
/// @return a volume named "sphere", TreeT being openvdb::FloatTree or openvdb::DoubleTree
/// @throw openvdb::ValueError if radius ≤ 0, spacing ≤ 0 or halfWidth ≤ 1 (or any is not finite),
///        or if the volume would not fit in memory (estimateBccLevelSetSphereBytes, checked
///        before anything is allocated)
/// @note Runs in parallel internally: the band in tasks over columns of leaves (TBB), then
///       OpenVDB's threaded signedFloodFill.
template <typename TreeT = openvdb::FloatTree>
BccGrid<TreeT> createBccLevelSetSphere(double radius, const openvdb::Vec3d& center, double spacing,
    double halfWidth = double(openvdb::LEVEL_SET_HALF_WIDTH),
    const openvdb::Vec3d& origin = openvdb::Vec3d(0.0));

/// @brief createBccLevelSetSphere with the band's half-width given in world units.
/// @param worldHalfWidth  band half-width in world units (> spacing)
/// @throw as createBccLevelSetSphere (worldHalfWidth ≤ spacing is a half-width ≤ 1)
template <typename TreeT = openvdb::FloatTree>
BccGrid<TreeT> createBccLevelSetSphereWorldBand(double radius, const openvdb::Vec3d& center,
    double spacing, double worldHalfWidth, const openvdb::Vec3d& origin = openvdb::Vec3d(0.0))
{
    return createBccLevelSetSphere<TreeT>(
        radius, center, spacing, worldHalfWidth / spacing, origin);
}

/// @brief openvdb::tools::signedFloodFill on each lattice of a BCC level set: inactive values
/// and tiles take ±background by the sign of the nearest active values, so that the inside
/// reads negative. Each lattice must hold a closed band on its own.
/// @note Runs in parallel internally (OpenVDB's threaded default); not thread-safe on the same
///       volume (it rewrites the trees' inactive values and tiles).
template <typename TreeT> void signedFloodFill(BccGrid<TreeT>& grid);

/// @brief openvdb::tools::signedFloodFill on one Cartesian grid (float or double), here so that
/// callers need not include OpenVDB's tools headers. Threaded, as the BCC overload.
void signedFloodFill(openvdb::FloatGrid& grid);
void signedFloodFill(openvdb::DoubleGrid& grid);

extern template BccGrid<openvdb::FloatTree> createBccLevelSetSphere<openvdb::FloatTree>(
    double, const openvdb::Vec3d&, double, double, const openvdb::Vec3d&);
extern template BccGrid<openvdb::DoubleTree> createBccLevelSetSphere<openvdb::DoubleTree>(
    double, const openvdb::Vec3d&, double, double, const openvdb::Vec3d&);
extern template void signedFloodFill<openvdb::FloatTree>(BccGrid<openvdb::FloatTree>&);
extern template void signedFloodFill<openvdb::DoubleTree>(BccGrid<openvdb::DoubleTree>&);

} // namespace bccvdb

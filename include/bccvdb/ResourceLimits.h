// ResourceLimits.h: how much memory a step would need, how much the process may use, and refusal
// *before* allocating: a raw import, a generator, a resampling or an extraction whose estimate
// exceeds the bound fails at once with both numbers in the message, instead of driving the
// machine into swap or the out-of-memory killer half an hour later.
//
// Estimates are upper bounds of the step's peak heap (what it allocates on top of what the
// process holds when it starts, its result included), checked against measurements in
// tests/TestResourceLimits.cc; they are meant to be within 2-3x of the real peak, plus about a
// megabyte for tiny inputs (OpenVDB's top internal node alone takes 264 KiB).
#pragma once

#include <bccvdb/BccGrid.h>
#include <bccvdb/Extract.h>
#include <bccvdb/Method.h>
#include <bccvdb/RawIO.h>
#include <bccvdb/Resample.h>

#include <openvdb/openvdb.h>

#include <cstdint>
#include <string>

namespace bccvdb {

struct SweepCounts;

// ---------------------------------------------------------------------------------------------
// What the machine has, and the bound

/// @brief Bytes this process could still allocate now, as far as the system says: the least of
/// /proc/meminfo's MemAvailable, the headroom (limit − usage) of every memory cgroup the process
/// is in (v2 `memory.max` / `memory.current` up the hierarchy, or v1 `memory.limit_in_bytes` /
/// `memory.usage_in_bytes`), and RLIMIT_AS less the current address space when that is finite.
/// @return UINT64_MAX when nothing can be read (no /proc)
std::uint64_t availableMemoryBytes();

/// Resident memory of this process now (/proc/self/statm), in bytes; 0 when unknown.
std::uint64_t currentMemoryUsageBytes();

/// @brief Set the process-wide memory bound (what `max_memory=` gives), in bytes: the most this
/// process may hold, what it holds already included.
/// @param bytes  0 restores the default: the bound is then availableMemoryBytes() at each check
/// @note Thread-safe (an atomic); meant to be set before the work starts.
void setMaxMemory(std::uint64_t bytes);
/// The bound set by setMaxMemory(), or 0 for the default.
std::uint64_t maxMemory();

/// @brief Bytes a new allocation may take now: with a bound set, the bound less what the process
/// already uses (never below 0); without one, availableMemoryBytes() (which counts every other
/// process, and so already leaves out what this one holds).
std::uint64_t memoryHeadroomBytes();

/// @brief Parse a size for `max_memory=`: a number, optionally fractional, with an optional unit
/// K, M, G or T (powers of 1024; "KB", "KiB", "k" and the like are accepted too, any case), or
/// plain bytes without a unit. "0", "auto" and "" mean the default (return 0).
/// @throw openvdb::ValueError naming the text for anything else, a negative or non-finite
///        number, or a size beyond 2^64 bytes
std::uint64_t parseMemorySize(const std::string& text);

/// "1.50 GiB", "512.00 MiB", "17 bytes": two decimals from 1 KiB on.
std::string formatBytes(std::uint64_t bytes);

/// @brief Refuse a step that would need @a bytes more than memoryHeadroomBytes().
/// @param bytes  the step's estimate (one of the estimators below)
/// @param what   what the memory is for, e.g. "reading raw file 'x.raw' (512x512x512 uint8)"
/// @throw openvdb::ValueError, one line: "not enough memory for WHAT: it needs about X, but
///        only Y may be used (...)", saying whether Y comes from max_memory= or from the machine
void checkAllocation(std::uint64_t bytes, const std::string& what);

// ---------------------------------------------------------------------------------------------
// Estimates (bytes of peak heap; they saturate at UINT64_MAX rather than wrap)

/// @brief Building a FloatGrid with every voxel of @a box (index space, inclusive) stored in
/// leaves: its leaves, the internal nodes above them, which depend on where the box lies (a box
/// across a multiple of 4096 has several top nodes of 264 KiB each), and the list of leaf
/// pointers it is built from. BCC volumes: once per lattice.
std::uint64_t estimateDenseFloatGridBytes(const openvdb::CoordBBox& box);

/// What a raw import makes of the file's samples.
enum class RawImport : std::uint8_t {
    Array,     ///< readRawArray: the floats only
    Cartesian, ///< readRawCartesian: one grid
    Bcc,       ///< readRawBcc: the Eq. 7 layout's two lattices, (nz+1)/2 and nz/2 planes
};

/// @brief Peak of a raw import of @a dims samples of @a type: the file's bytes and the floats
/// while reading, then the floats and the grid(s) they become.
std::uint64_t estimateRawImportBytes(const openvdb::Coord& dims, RawType type, RawImport into);

/// @brief Peak of createCartesianLevelSetSphere (openvdb::tools::createLevelSetSphere), for the
/// same arguments: the leaves that the band crosses (counted per column of leaves, exactly up
/// to a radius of about 8000 voxels), and the partial trees that OpenVDB fills on each worker
/// thread and then merges.
/// @param radius, center  world units
/// @param voxelSize       world units (> 0)
/// @param halfWidth       band half-width in voxels
std::uint64_t estimateCartesianLevelSetSphereBytes(
    double radius, const openvdb::Vec3d& center, double voxelSize, double halfWidth);

/// @brief Peak of createBccLevelSetSphere, for the same arguments: the band's leaves on both
/// lattices (counted as for the Cartesian sphere) and the column lists they are built in.
/// @param radius, center  world units
/// @param spacing         lattice spacing T in world units (> 0)
/// @param halfWidth       band half-width in units of T
/// @param origin          world position of primary sample (0,0,0)
std::uint64_t estimateBccLevelSetSphereBytes(double radius, const openvdb::Vec3d& center,
    double spacing, double halfWidth, const openvdb::Vec3d& origin = openvdb::Vec3d(0.0));

/// @brief Peak of resampleToBcc(@a input, @a options): the output leaves (at most those whose
/// kernel support meets an active input leaf, counted exactly, and clipped as the resampler
/// clips), their internal nodes, and the resampler's candidate lists. One pass over the input's
/// leaves (their active boxes), no values read.
template <typename TreeT>
std::uint64_t estimateResampleToBccBytes(
    const openvdb::Grid<TreeT>& input, const ResampleOptions& options = {});

/// @brief Peak of resampleToCartesian(@a input, @a options), as estimateResampleToBccBytes.
template <typename TreeT>
std::uint64_t estimateResampleToCartesianBytes(
    const BccGrid<TreeT>& input, const ResampleOptions& options = {});

/// @brief What an extraction's memory depends on; the counting pass gives all but the points.
struct ExtractionSize {
    std::uint64_t triangles = 0;
    /// The mesh's points if known, else 0: then taken as one per triangle, twice what a closed
    /// surface has (V ≈ F/2), to cover open pieces.
    std::uint64_t points = 0;
    std::uint64_t leaves = 0;        ///< leaves of the input (both lattices)
    std::uint64_t blocks = 0;        ///< candidate blocks: the leaves and their 26 neighbours
    std::uint64_t blocksVisited = 0; ///< candidate blocks whose value range meets the isovalue
};

/// @brief Peak of extractIsosurface / marchingCubes: the mesh (12 bytes per triangle and per
/// point), the owned-edge ids, the block scan's tables per leaf and per candidate block, the
/// row tables of every visited block, and per-thread scratch.
std::uint64_t estimateExtractionBytes(const ExtractionSize& size);

/// @brief The extraction size the counting pass reports: @a counts from sweepIsovalues (or
/// sweepIsovaluesCartesian) at the one isovalue, with the input's leaves.
ExtractionSize extractionSizeOf(const SweepCounts& counts, std::uint64_t inputLeaves);

/// @brief An upper bound on the triangles of any extraction of @a grid with @a method, without
/// looking at values: the cells that may have an active vertex (every sample of every leaf
/// counted, and the active tiles) times the method's largest case.
template <typename TreeT>
std::uint64_t maxExtractionTriangles(const BccGrid<TreeT>& grid, Method method);
std::uint64_t maxMarchingCubesTriangles(const openvdb::FloatGrid& grid);

/// @brief Refuse an extraction whose peak would not fit, before meshing: when even the
/// value-blind bound (maxExtractionTriangles, every candidate block visited) fits in
/// memoryHeadroomBytes() this returns at once; otherwise the fast counting pass (sweepIsovalues
/// at @a isovalue) gives the exact triangle and block counts, and checkAllocation() their
/// estimateExtractionBytes().
/// @return the estimate checked (bytes), for reports; 0 for a non-finite isovalue, which the
///         extraction refuses in its own words
/// @throw openvdb::ValueError as checkAllocation, with the triangle count in the message; and
///        whatever the counting pass throws (non-finite samples, Method::MC)
template <typename TreeT>
std::uint64_t checkExtractionMemory(const BccGrid<TreeT>& grid, double isovalue, Method method,
    const ExtractionOptions& options = {});
/// @brief checkExtractionMemory for marchingCubes on a Cartesian grid.
std::uint64_t checkMarchingCubesMemory(
    const openvdb::FloatGrid& grid, double isovalue, const ExtractionOptions& options = {});

extern template std::uint64_t estimateResampleToBccBytes<openvdb::FloatTree>(
    const openvdb::FloatGrid&, const ResampleOptions&);
extern template std::uint64_t estimateResampleToBccBytes<openvdb::DoubleTree>(
    const openvdb::DoubleGrid&, const ResampleOptions&);
extern template std::uint64_t estimateResampleToCartesianBytes<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, const ResampleOptions&);
extern template std::uint64_t estimateResampleToCartesianBytes<openvdb::DoubleTree>(
    const BccGrid<openvdb::DoubleTree>&, const ResampleOptions&);
extern template std::uint64_t maxExtractionTriangles<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, Method);
extern template std::uint64_t checkExtractionMemory<openvdb::FloatTree>(
    const BccGrid<openvdb::FloatTree>&, double, Method, const ExtractionOptions&);

} // namespace bccvdb

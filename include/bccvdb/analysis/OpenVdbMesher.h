// OpenVdbMesher.h: OpenVDB's own mesher, tools::volumeToMesh, as the reference that bccvdb's
// methods are compared against (the -compare action, bccvdb_bench, the agreement tests).
#pragma once

#include <bccvdb/core/PolygonMesh.h>

#include <openvdb/openvdb.h>

namespace bccvdb {

/// @brief openvdb::tools::volumeToMesh on a Cartesian grid, into a PolygonMesh (its quads kept
/// as quads), so that callers need not include OpenVDB's tools headers.
/// @param isovalue    in the grid's value units
/// @param adaptivity  0 (no simplification) … 1, as volumeToMesh's
/// @param threads     worker threads (> 0: a tbb::task_arena of that many; 0: TBB's default);
///                    the mesh does not depend on it. volumeToMesh runs in parallel (TBB).
/// @return points in world units (the grid's transform), faces in volumeToMesh's winding
///         (PolygonMesh.h)
/// @throw whatever volumeToMesh throws (std::bad_alloc for a mesh larger than memory)
/// @note Thread-safe for concurrent calls on different grids or on the same const grid.
PolygonMesh openvdbVolumeToMesh(const openvdb::FloatGrid& grid, double isovalue,
    double adaptivity = 0.0, int threads = 0);

} // namespace bccvdb

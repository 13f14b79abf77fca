// CellReach.h: how far a method's cells reach from their anchor, for the library's own use
// (a region's halo) and its tests; not part of the public API.
#pragma once

#include <bccvdb/core/Lattice.h>
#include <bccvdb/core/Method.h>

#include <openvdb/openvdb.h>

namespace bccvdb {

/// @brief The range of vertex offsets (from the anchor, in lattice indices) over all cells of a
/// method on one lattice, i.e. the halo an anchor reads. Returns false when no cell of the
/// method has a vertex on that lattice (lo and hi are then left alone).
/// @note MMH's secondary hexahedron reads primary samples at p − e_a, so for MMH the primary
///       range is [-1, 1] on every axis (not [0, 1] as for MT and the octahedra).
bool cellOffsetBounds(Method m, Lattice lattice, openvdb::Coord& lo, openvdb::Coord& hi);

} // namespace bccvdb

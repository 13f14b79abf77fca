// DelaunayTetrahedron.h: the tetrahedron of the BCC lattice's Delaunay mesh that contains a
// point, and the point's barycentric weights in it: the BCC lattice's linear interpolation, used
// by the linear BCC → Cartesian filter and by the gradient normals (docs/cell-geometry.md).
#pragma once

#include <bccvdb/core/Lattice.h>

#include <openvdb/math/Vec3.h>

#include <array>

namespace bccvdb {

/// @brief A Delaunay tetrahedron (two secondary samples on an axis edge, two primary samples on
/// the perpendicular primary edge) and the barycentric weights of a point in it.
struct DelaunayTetrahedron {
    std::array<Sample, 4> vertices; ///< secondary c, secondary c ± e_a, primary P0, primary P0 + e_c
    std::array<double, 4> weights;  ///< ≥ 0 inside, summing to 1
};

/// @brief The tetrahedron containing @a x, a position in primary index units (x = (world −
/// origin)/T, e.g. `volume.primary().transform().worldToIndex(world)`), and the weights that
/// interpolate linearly inside it. A point on a face or an edge gets one of the tetrahedra
/// sharing it, with zero weights for the vertices off that face or edge, so the interpolation
/// is continuous. The vertices are sample indices (lattice index units); whether those samples
/// are stored is not looked at. Thread-safe, no allocation, never throws.
DelaunayTetrahedron containingTetrahedron(const openvdb::Vec3d& x);

} // namespace bccvdb

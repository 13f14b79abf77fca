// PolygonMesh.h: the polygon lists every extractor returns, in the same types as
// openvdb::tools::volumeToMesh, so a mesh goes straight into meshToVolume and other OpenVDB tools.
#pragma once

#include <openvdb/openvdb.h>

#include <vector>

namespace bccvdb {

/// @brief A welded polygon mesh in world space.
/// Triangles and quads index into @c points. Faces follow openvdb::tools::volumeToMesh's winding
/// (Houdini's clockwise convention): the right-handed normal (b - a) × (c - a) points towards
/// *smaller* values, i.e. into a level set's interior, so the signed volume of a closed level-set
/// mesh comes out negative, exactly as for volumeToMesh's own output (checked in the tests).
/// The mesh writers convert to the counter-clockwise convention of PLY, OBJ and STL files.
struct PolygonMesh {
    std::vector<openvdb::Vec3s> points;    ///< world units
    std::vector<openvdb::Vec3I> triangles; ///< indices into points
    std::vector<openvdb::Vec4I> quads;     ///< indices into points (bccvdb's extractors make none)

    /// Triangles, counting each quad as two.
    size_t triangleCount() const { return triangles.size() + 2 * quads.size(); }
    /// True when there are no faces (points alone do not count).
    bool empty() const { return triangles.empty() && quads.empty(); }
};

} // namespace bccvdb

// MeshTopology.h: topology and geometry checks of a PolygonMesh (manifoldness, orientation,
// Euler characteristic, components, welding, enclosed volume) and triangle-quality measures,
// in linear time, so that tests and reports can prove an extracted mesh right.
#pragma once

#include <bccvdb/core/PolygonMesh.h>

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace bccvdb {

/// @brief Topology of one connected component (faces joined through shared edges).
struct ComponentTopology {
    std::uint64_t faces = 0; ///< triangles + quads (a quad is one face)
    std::uint64_t edges = 0;
    std::uint64_t vertices = 0; ///< distinct points referenced by the component's faces
    std::uint64_t boundaryEdges = 0;
    /// Closed loops formed by the boundary edges; -1 when the component is not manifold.
    std::int64_t boundaryLoops = 0;
    std::int64_t eulerCharacteristic = 0; ///< vertices - edges + faces
    /// Genus g from χ = 2 - 2g - boundaryLoops; -1 when it is not defined: the component touches
    /// a non-manifold edge or vertex, is not consistently oriented, or 2 - χ - loops is odd.
    std::int64_t genus = -1;
    bool closedManifold = false; ///< no boundary edge, manifold, consistently oriented
};

/// @brief What analyseMeshTopology() found.
///
/// Conventions:
/// - A quad is **one face** for topology (4 edges 0-1, 1-2, 2-3, 3-0) and **two triangles**
///   (0,1,2) and (0,2,3), split along its 0–2 diagonal, for area and volume.
/// - A face that repeats a point index is degenerate and is **left out of the topology**
///   (edges, Euler characteristic, components, manifoldness, orientation); it still counts in
///   @c faces and in area and volume (where it contributes what its triangles span).
///   A face with distinct indices but zero area is degenerate too, yet takes part in topology.
/// - The Euler characteristic V − E + F counts only points referenced by the faces that take
///   part in topology (unreferenced points would each add 1).
struct MeshTopology {
    std::uint64_t points = 0;             ///< mesh.points.size()
    std::uint64_t referencedPoints = 0;   ///< points used by at least one topological face
    std::uint64_t unreferencedPoints = 0; ///< points used by no face at all
    std::uint64_t triangles = 0;          ///< mesh.triangles.size()
    std::uint64_t quads = 0;              ///< mesh.quads.size()
    std::uint64_t faces = 0;              ///< triangles + quads
    std::uint64_t edges = 0;              ///< distinct undirected edges of topological faces
    std::uint64_t boundaryEdges = 0;      ///< edges used by exactly one face
    std::uint64_t nonManifoldEdges = 0;   ///< edges used by more than two faces
    /// Vertices whose incident faces do not form one fan (a disc, or a half-disc at a boundary):
    /// the faces around the vertex, joined through the two-face edges incident to it, fall into
    /// several fans (a "bowtie"), or one of its edges is non-manifold.
    std::uint64_t nonManifoldVertices = 0;
    /// Edges used by two or more faces that are not traversed equally often in each direction
    /// (for a manifold edge: both faces traverse it the same way).
    std::uint64_t inconsistentEdges = 0;
    std::int64_t eulerCharacteristic = 0; ///< referencedPoints - edges + topological faces
    std::uint64_t components = 0;         ///< connected through shared edges
    /// Faces with a repeated index, or zero area (for a quad: either of its two triangles).
    std::uint64_t degenerateFaces = 0;
    std::uint64_t repeatedIndexFaces = 0; ///< the part of degenerateFaces with a repeated index
    /// Points lying at the position of a point with a smaller index (within the tolerance of
    /// MeshTopologyOptions): a non-zero count means a weld was missed.
    std::uint64_t duplicatedPoints = 0;
    /// Enclosed volume in world units³ by the divergence theorem, positive when the faces'
    /// normals (b - a) × (c - a) point outwards. Meaningful for a closed mesh.
    /// @note bccvdb's extractors wind faces as volumeToMesh does (PolygonMesh.h: normals towards
    ///       smaller values), so a surface around a region below the isovalue (a level set's
    ///       interior) comes out with a negative signed volume.
    double signedVolume = 0.0;
    double area = 0.0; ///< surface area in world units²
    /// One entry per component, largest (by faces) first.
    std::vector<ComponentTopology> componentTopology;

    bool orientationConsistent() const { return inconsistentEdges == 0; }
    /// No boundary edges, no non-manifold edges or vertices, consistent orientation.
    /// (An empty mesh is a closed manifold; degenerate faces and duplicated points are not
    /// part of this test: check them separately.)
    bool closedManifold() const
    {
        return boundaryEdges == 0 && nonManifoldEdges == 0 && nonManifoldVertices == 0 &&
               orientationConsistent();
    }
    /// Several lines, "name: value", for reports (the text operator<< writes).
    std::string report() const;
};

/// Write report()'s lines: the totals, then at most 8 components (the largest).
std::ostream& operator<<(std::ostream& os, const MeshTopology& t);

/// @brief Tolerances and extras of analyseMeshTopology().
struct MeshTopologyOptions {
    /// Two points are duplicates when every coordinate differs by at most this (world units).
    /// 0 means exactly equal coordinates (+0 and -0 are equal).
    double duplicateTolerance = 0.0;
    /// A face is degenerate when its area is at most this (world units²); 0 means exactly zero.
    double degenerateArea = 0.0;
    /// Fill MeshTopology::componentTopology (costs one more pass over the faces).
    bool perComponent = true;
};

/// @brief Analyse the topology and geometry of a mesh in time linear in its size.
/// @details Serial; only reads the mesh, so concurrent calls (on the same const mesh too) are
///          fine. Memory: a few arrays per corner and per edge, linear in the mesh's size.
/// @throw openvdb::ValueError if a face refers to a point index out of range, naming it, or if
///        the mesh has too many points or faces for 32-bit indices.
MeshTopology analyseMeshTopology(const PolygonMesh& mesh, const MeshTopologyOptions& options = {});

/// @brief Smallest interior angle of triangle (a,b,c), in degrees; 0 for a degenerate triangle.
double triangleMinAngle(const openvdb::Vec3d& a, const openvdb::Vec3d& b, const openvdb::Vec3d& c);

/// @brief The smallest angle (degrees) of every triangle: mesh.triangles in order, then each
/// quad as its two triangles (0,1,2) and (0,2,3). Serial.
/// @throw openvdb::ValueError if a face refers to a point index out of range
std::vector<double> triangleMinAngles(const PolygonMesh& mesh);

/// @brief Summary of the smallest angles of a mesh's triangles (quads split along 0–2).
struct TriangleQuality {
    std::uint64_t triangles = 0;
    double minAngle = 0.0;     ///< degrees, over all triangles (0 for an empty mesh)
    double meanMinAngle = 0.0; ///< degrees
    /// Share (0..1) of triangles whose smallest angle is below the threshold.
    double shareBelowThreshold = 0.0;
    double thresholdDegrees = 10.0;
};

/// @brief Minimum-angle statistics; @a thresholdDegrees defaults to 10°.
/// @throw openvdb::ValueError as triangleMinAngles
TriangleQuality triangleQuality(const PolygonMesh& mesh, double thresholdDegrees = 10.0);

} // namespace bccvdb

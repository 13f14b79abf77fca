// MeshTopology.cc: linear-time topology and geometry analysis of polygon meshes.
//
// Passes: (1) validate indices, lay the topological faces out as flat corner arrays;
// (2) hash every undirected edge once (open addressing), counting its uses in each direction;
// (3) join faces across shared edges (components) and corners across two-face edges (the fans
// around each vertex), both with union-find; (4) count, per vertex and per component;
// (5) geometry (area, volume, degenerate faces) and duplicated points.
#include <bccvdb/analysis/MeshTopology.h>

#include <openvdb/Exceptions.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <ostream>
#include <sstream>
#include <unordered_map>
#include <utility>

namespace bccvdb {

namespace {

using openvdb::Vec3d;

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

/// Union-find with path halving and union by size.
class DisjointSets
{
public:
    explicit DisjointSets(size_t n)
        : mParent(n)
        , mSize(n, 1)
    {
        std::iota(mParent.begin(), mParent.end(), 0u);
    }
    std::uint32_t find(std::uint32_t x)
    {
        while (mParent[x] != x) {
            mParent[x] = mParent[mParent[x]];
            x = mParent[x];
        }
        return x;
    }
    void unite(std::uint32_t a, std::uint32_t b)
    {
        a = find(a);
        b = find(b);
        if (a == b) return;
        if (mSize[a] < mSize[b]) std::swap(a, b);
        mParent[b] = a;
        mSize[a] += mSize[b];
    }

private:
    std::vector<std::uint32_t> mParent;
    std::vector<std::uint32_t> mSize;
};

/// Open-addressing map from a 64-bit key to a dense id (0, 1, 2, ... in insertion order).
/// std::unordered_map allocates per node, which dominates the time on million-face meshes.
class KeyIndex
{
public:
    explicit KeyIndex(size_t expected)
    {
        size_t cap = 16;
        while (cap < expected + expected / 2) cap <<= 1;
        mKeys.assign(cap, kEmpty);
        mIds.assign(cap, kNone);
    }
    /// Id of @a key, inserting it with id size() if new; @a inserted says which happened.
    std::uint32_t insert(std::uint64_t key, bool& inserted)
    {
        if ((mCount + 1) * 10 > mKeys.size() * 7) grow();
        const size_t mask = mKeys.size() - 1;
        for (size_t i = slot(key, mask);; i = (i + 1) & mask) {
            if (mKeys[i] == key) {
                inserted = false;
                return mIds[i];
            }
            if (mKeys[i] == kEmpty) {
                mKeys[i] = key;
                mIds[i] = std::uint32_t(mCount++);
                inserted = true;
                return mIds[i];
            }
        }
    }
    size_t size() const { return mCount; }

private:
    // No edge key equals this: it would be the edge (2^32-1, 2^32-1), a repeated index.
    static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
    static size_t slot(std::uint64_t key, size_t mask)
    {
        return size_t((key * 0x9E3779B97F4A7C15ull) >> 29) & mask;
    }
    void grow()
    {
        std::vector<std::uint64_t> keys(mKeys.size() * 2, kEmpty);
        std::vector<std::uint32_t> ids(keys.size(), kNone);
        const size_t mask = keys.size() - 1;
        for (size_t j = 0; j < mKeys.size(); ++j) {
            if (mKeys[j] == kEmpty) continue;
            size_t i = slot(mKeys[j], mask);
            while (keys[i] != kEmpty) i = (i + 1) & mask;
            keys[i] = mKeys[j];
            ids[i] = mIds[j];
        }
        mKeys.swap(keys);
        mIds.swap(ids);
    }
    std::vector<std::uint64_t> mKeys;
    std::vector<std::uint32_t> mIds;
    size_t mCount = 0;
};

Vec3d toVec3d(const openvdb::Vec3s& p)
{
    return Vec3d(p.x(), p.y(), p.z());
}

/// Number of points lying at (within @a tol of, per coordinate) a point with a smaller index.
std::uint64_t countDuplicatedPoints(const std::vector<openvdb::Vec3s>& points, double tol)
{
    std::uint64_t count = 0;
    if (!(tol > 0.0)) {
        // Open addressing over point indices, hashed and compared by their coordinates' bits.
        auto bits = [&](size_t i, int a) {
            const float v = points[i][a] == 0.0f ? 0.0f : points[i][a]; // -0 == +0
            std::uint32_t b;
            std::memcpy(&b, &v, sizeof b);
            return b;
        };
        auto same = [&](size_t i, size_t j) {
            return bits(i, 0) == bits(j, 0) && bits(i, 1) == bits(j, 1) && bits(i, 2) == bits(j, 2);
        };
        size_t cap = 16;
        while (cap < 2 * points.size()) cap <<= 1;
        const size_t mask = cap - 1;
        std::vector<std::uint32_t> table(cap, kNone);
        for (size_t i = 0; i < points.size(); ++i) {
            std::uint64_t h = bits(i, 0);
            h = (h * 0x9E3779B97F4A7C15ull) ^ bits(i, 1);
            h = (h * 0x9E3779B97F4A7C15ull) ^ bits(i, 2);
            h *= 0x9E3779B97F4A7C15ull;
            for (size_t k = size_t(h >> 32) & mask;; k = (k + 1) & mask) {
                if (table[k] == kNone) {
                    table[k] = std::uint32_t(i);
                    break;
                }
                if (same(table[k], i)) {
                    ++count;
                    break;
                }
            }
        }
        return count;
    }
    // Grid hashing with cells of size tol: a point within tol of p lies in p's cell or one of
    // its 26 neighbours. Each cell keeps a linked list of its points (all of smaller index).
    struct CellHash {
        size_t operator()(const openvdb::Coord& c) const
        {
            return size_t((std::uint64_t(std::uint32_t(c.x())) * 73856093ull) ^
                          (std::uint64_t(std::uint32_t(c.y())) * 19349663ull) ^
                          (std::uint64_t(std::uint32_t(c.z())) * 83492791ull));
        }
    };
    std::unordered_map<openvdb::Coord, std::uint32_t, CellHash> head;
    head.reserve(points.size());
    std::vector<std::uint32_t> next(points.size(), kNone);
    for (size_t i = 0; i < points.size(); ++i) {
        const Vec3d p = toVec3d(points[i]);
        const openvdb::Coord c(int(std::floor(p.x() / tol)), int(std::floor(p.y() / tol)),
            int(std::floor(p.z() / tol)));
        bool dup = false;
        for (int dx = -1; dx <= 1 && !dup; ++dx)
            for (int dy = -1; dy <= 1 && !dup; ++dy)
                for (int dz = -1; dz <= 1 && !dup; ++dz) {
                    auto it = head.find(c.offsetBy(dx, dy, dz));
                    if (it == head.end()) continue;
                    for (std::uint32_t j = it->second; j != kNone && !dup; j = next[j]) {
                        const Vec3d d = toVec3d(points[j]) - p;
                        dup = std::abs(d.x()) <= tol && std::abs(d.y()) <= tol &&
                              std::abs(d.z()) <= tol;
                    }
                }
        if (dup) ++count;
        auto ins = head.emplace(c, std::uint32_t(i));
        if (!ins.second) {
            next[i] = ins.first->second;
            ins.first->second = std::uint32_t(i);
        }
    }
    return count;
}

/// @brief The passes of analyseMeshTopology() and the arrays they share, in the manner of
/// vtkFlyingEdges3D: each pass is a member function that reads what earlier passes left and
/// writes its own arrays and its part of the result @c t. Call them in declaration order.
///
/// Corners: the corners of topological face f are [faceStart[f], faceStart[f+1]) in
/// cornerVertex and cornerFace. Edges: dense ids in first-seen order; forward / backward count
/// the uses of edge e from its smaller to its larger point and back, firstCorner[e] is the
/// corner its first half-edge leaves.
struct TopologyPasses {
    TopologyPasses(const PolygonMesh& m, const MeshTopologyOptions& o, MeshTopology& result)
        : mesh(m)
        , options(o)
        , t(result)
        , numPoints(m.points.size())
    {
    }

    /// Counts the points and faces as given; throws if they do not fit 32-bit indices.
    void countInputAndCheckSize()
    {
        t.points = numPoints;
        t.triangles = mesh.triangles.size();
        t.quads = mesh.quads.size();
        t.faces = t.triangles + t.quads;
        if (numPoints >= size_t(kNone) || t.faces >= std::uint64_t(kNone) / 4) {
            OPENVDB_THROW(openvdb::ValueError, "mesh too large for 32-bit indices: "
                                                   << numPoints << " points, " << t.faces
                                                   << " faces");
        }
    }

    /// Pass 1: validate, and lay out the faces without repeated indices as flat corners.
    void layOutTopologicalFaces()
    {
        std::vector<std::uint8_t> used(numPoints, 0);
        faceStart.reserve(t.faces + 1);
        cornerVertex.reserve(3 * t.triangles + 4 * t.quads);
        faceStart.push_back(0);
        for (size_t f = 0; f < mesh.triangles.size(); ++f) {
            const openvdb::Vec3I& tri = mesh.triangles[f];
            const std::uint32_t idx[3] = {tri[0], tri[1], tri[2]};
            addFace(idx, 3, f, "triangle", used);
        }
        for (size_t f = 0; f < mesh.quads.size(); ++f) {
            const openvdb::Vec4I& q = mesh.quads[f];
            const std::uint32_t idx[4] = {q[0], q[1], q[2], q[3]};
            addFace(idx, 4, f, "quad", used);
        }
        for (std::uint8_t u : used) t.unreferencedPoints += u ? 0 : 1;
        numFaces = faceStart.size() - 1;
        numCorners = cornerVertex.size();
    }

    /// Part of pass 1: checks face @a faceIndex (of @a n corners @a idx, a @a kind) against the
    /// point count, marks its points @a used, and appends its corners unless it repeats an index
    /// (then it only counts as a repeated-index face).
    void addFace(const std::uint32_t* idx, int n, size_t faceIndex, const char* kind,
        std::vector<std::uint8_t>& used)
    {
        for (int k = 0; k < n; ++k) {
            if (idx[k] >= numPoints) {
                OPENVDB_THROW(openvdb::ValueError, kind << " " << faceIndex << " refers to point "
                                                        << idx[k] << " but the mesh has only "
                                                        << numPoints << " points");
            }
            used[idx[k]] = 1;
        }
        for (int k = 0; k < n; ++k)
            for (int l = k + 1; l < n; ++l)
                if (idx[k] == idx[l]) {
                    ++t.repeatedIndexFaces;
                    return;
                }
        cornerVertex.insert(cornerVertex.end(), idx, idx + n);
        faceStart.push_back(std::uint32_t(cornerVertex.size()));
    }

    /// End of pass 1: the face of every corner, and the points the topological faces reference.
    void mapCornersToFacesAndCountReferencedPoints()
    {
        cornerFace.resize(numCorners);
        for (size_t f = 0; f < numFaces; ++f) {
            for (std::uint32_t c = faceStart[f]; c < faceStart[f + 1]; ++c)
                cornerFace[c] = std::uint32_t(f);
        }
        std::vector<std::uint8_t> referenced(numPoints, 0);
        for (std::uint32_t v : cornerVertex) referenced[v] = 1;
        for (std::uint8_t r : referenced) t.referencedPoints += r;
    }

    /// The corner after @a c around its face.
    std::uint32_t nextCorner(std::uint32_t c) const
    {
        const std::uint32_t f = cornerFace[c];
        return c + 1 < faceStart[f + 1] ? c + 1 : faceStart[f];
    }

    /// Pass 2: every undirected edge once; the half-edge leaving corner c is edge halfEdge[c].
    void indexUndirectedEdges()
    {
        KeyIndex edgeIndex(numCorners / 2 + 1);
        halfEdge.resize(numCorners);
        forward.reserve(numCorners / 2 + 1);
        backward.reserve(numCorners / 2 + 1);
        firstCorner.reserve(numCorners / 2 + 1);
        for (std::uint32_t c = 0; c < numCorners; ++c) {
            const std::uint32_t u = cornerVertex[c], w = cornerVertex[nextCorner(c)];
            const std::uint64_t key =
                u < w ? (std::uint64_t(u) << 32 | w) : (std::uint64_t(w) << 32 | u);
            bool inserted = false;
            const std::uint32_t e = edgeIndex.insert(key, inserted);
            if (inserted) {
                forward.push_back(0);
                backward.push_back(0);
                firstCorner.push_back(c);
            }
            (u < w ? forward : backward)[e] += 1;
            halfEdge[c] = e;
        }
        numEdges = edgeIndex.size();
        t.edges = numEdges;
    }

    /// Pass 3: faces sharing an edge are one component; the corners at either end of a two-face
    /// edge belong to the same fan around their vertex.
    void joinComponentsAndFans()
    {
        faceSets = DisjointSets(numFaces);
        cornerSets = DisjointSets(numCorners);
        for (std::uint32_t c = 0; c < numCorners; ++c) {
            const std::uint32_t e = halfEdge[c];
            const std::uint32_t c0 = firstCorner[e];
            if (c0 == c) continue;
            faceSets.unite(cornerFace[c], cornerFace[c0]);
            if (forward[e] + backward[e] != 2) continue;
            const std::uint32_t c1 = nextCorner(c), c01 = nextCorner(c0);
            if (cornerVertex[c] == cornerVertex[c0]) { // same direction (inconsistent, still a fan)
                cornerSets.unite(c, c0);
                cornerSets.unite(c1, c01);
            } else {
                cornerSets.unite(c, c01);
                cornerSets.unite(c1, c0);
            }
        }
    }

    /// Pass 4: counts. Edges first (boundary, non-manifold, orientation).
    void countEdgeKinds()
    {
        onNonManifoldEdge.assign(numPoints, 0);
        for (size_t e = 0; e < numEdges; ++e) {
            const std::uint32_t uses = forward[e] + backward[e];
            if (uses == 1) ++t.boundaryEdges;
            if (uses > 2) {
                ++t.nonManifoldEdges;
                onNonManifoldEdge[cornerVertex[firstCorner[e]]] = 1;
                onNonManifoldEdge[cornerVertex[nextCorner(firstCorner[e])]] = 1;
            }
            if (uses >= 2 && forward[e] != backward[e]) ++t.inconsistentEdges;
        }
    }

    /// Pass 4, continued. Fans per vertex: distinct corner-set roots among its corners. A vertex
    /// on several fans or on a non-manifold edge is non-manifold.
    void countFansAndNonManifoldVertices()
    {
        fans.assign(numPoints, 0);
        std::vector<std::uint8_t> rootSeen(numCorners, 0);
        fanCorners.reserve(t.referencedPoints);
        for (std::uint32_t c = 0; c < numCorners; ++c) {
            const std::uint32_t r = cornerSets.find(c);
            if (rootSeen[r]) continue;
            rootSeen[r] = 1;
            ++fans[cornerVertex[c]];
            fanCorners.push_back(c);
        }
        nonManifoldVertex.assign(numPoints, 0);
        for (size_t v = 0; v < numPoints; ++v) {
            if (fans[v] > 1 || onNonManifoldEdge[v]) {
                nonManifoldVertex[v] = 1;
                ++t.nonManifoldVertices;
            }
        }
    }

    /// Pass 4, continued: the Euler characteristic, and components, labelled 0.. in order of
    /// their first face.
    void labelComponents()
    {
        t.eulerCharacteristic =
            std::int64_t(t.referencedPoints) - std::int64_t(numEdges) + std::int64_t(numFaces);
        faceComponent.resize(numFaces);
        std::vector<std::uint32_t> label(numFaces, kNone);
        std::uint32_t next = 0;
        for (std::uint32_t f = 0; f < numFaces; ++f) {
            const std::uint32_t r = faceSets.find(f);
            if (label[r] == kNone) label[r] = next++;
            faceComponent[f] = label[r];
        }
        t.components = next;
    }

    /// Pass 4, per component (when options.perComponent and there is a component): faces,
    /// edges, vertices and boundary loops of each, then χ, genus and closedness, largest first.
    void analyseComponents()
    {
        const size_t nc = t.components;
        comps.resize(nc);
        badManifold.assign(nc, 0);
        badOrientation.assign(nc, 0);
        countComponentFacesAndEdges();
        countComponentVertices();
        countComponentBoundaryLoops();
        finishComponents();
    }

    /// Faces and edges per component; which components touch a non-manifold or inconsistent
    /// edge.
    void countComponentFacesAndEdges()
    {
        for (size_t f = 0; f < numFaces; ++f) ++comps[faceComponent[f]].faces;
        for (size_t e = 0; e < numEdges; ++e) {
            const std::uint32_t k = faceComponent[cornerFace[firstCorner[e]]];
            const std::uint32_t uses = forward[e] + backward[e];
            ++comps[k].edges;
            if (uses == 1) ++comps[k].boundaryEdges;
            if (uses > 2) badManifold[k] = 1;
            if (uses >= 2 && forward[e] != backward[e]) badOrientation[k] = 1;
        }
    }

    /// A fan lies in one component; a vertex counts once per component it touches.
    void countComponentVertices()
    {
        std::vector<std::pair<std::uint32_t, std::uint32_t>> shared; // (vertex, component)
        for (std::uint32_t c : fanCorners) {
            const std::uint32_t v = cornerVertex[c];
            const std::uint32_t k = faceComponent[cornerFace[c]];
            if (nonManifoldVertex[v]) badManifold[k] = 1;
            if (fans[v] == 1) {
                ++comps[k].vertices;
            } else {
                shared.emplace_back(v, k);
            }
        }
        std::sort(shared.begin(), shared.end());
        shared.erase(std::unique(shared.begin(), shared.end()), shared.end());
        for (const auto& vk : shared) ++comps[vk.second].vertices;
    }

    /// Boundary loops: connected sets of boundary edges (well defined on manifold components,
    /// whose boundary vertices no other component touches).
    void countComponentBoundaryLoops()
    {
        DisjointSets pointSets(numPoints);
        for (size_t e = 0; e < numEdges; ++e) {
            if (forward[e] + backward[e] != 1) continue;
            pointSets.unite(cornerVertex[firstCorner[e]], cornerVertex[nextCorner(firstCorner[e])]);
        }
        std::vector<std::uint8_t> loopSeen(numPoints, 0);
        for (size_t e = 0; e < numEdges; ++e) {
            if (forward[e] + backward[e] != 1) continue;
            const std::uint32_t r = pointSets.find(cornerVertex[firstCorner[e]]);
            if (loopSeen[r]) continue;
            loopSeen[r] = 1;
            ++comps[faceComponent[cornerFace[firstCorner[e]]]].boundaryLoops;
        }
    }

    /// χ, genus and closedness of each component; hands them to @c t, largest (by faces) first.
    void finishComponents()
    {
        for (size_t k = 0; k < comps.size(); ++k) {
            ComponentTopology& ct = comps[k];
            ct.eulerCharacteristic =
                std::int64_t(ct.vertices) - std::int64_t(ct.edges) + std::int64_t(ct.faces);
            if (badManifold[k]) ct.boundaryLoops = -1;
            const std::int64_t twiceGenus = 2 - ct.eulerCharacteristic - ct.boundaryLoops;
            ct.genus =
                (!badManifold[k] && !badOrientation[k] && twiceGenus >= 0 && twiceGenus % 2 == 0)
                    ? twiceGenus / 2
                    : -1;
            ct.closedManifold = !badManifold[k] && !badOrientation[k] && ct.boundaryEdges == 0;
        }
        std::stable_sort(
            comps.begin(), comps.end(), [](const ComponentTopology& a, const ComponentTopology& b) {
                return a.faces > b.faces;
            });
        t.componentTopology = std::move(comps);
    }

    /// Pass 5: geometry over every face as given (quads as (0,1,2) and (0,2,3)). Positions are
    /// taken relative to the first point so that a mesh far from the origin keeps its precision.
    void measureGeometry()
    {
        const Vec3d ref = numPoints ? toVec3d(mesh.points[0]) : Vec3d(0.0);
        double area = 0.0, volume6 = 0.0;
        const double areaTol = std::max(0.0, options.degenerateArea);
        auto triangle = [&](std::uint32_t i, std::uint32_t j, std::uint32_t k) {
            const Vec3d a = toVec3d(mesh.points[i]) - ref, b = toVec3d(mesh.points[j]) - ref,
                        c = toVec3d(mesh.points[k]) - ref;
            const double triArea = 0.5 * (b - a).cross(c - a).length();
            area += triArea;
            volume6 += a.dot(b.cross(c));
            return triArea;
        };
        for (const openvdb::Vec3I& tri : mesh.triangles) {
            const double a = triangle(tri[0], tri[1], tri[2]);
            const bool repeated = tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2];
            if (repeated || a <= areaTol) ++t.degenerateFaces;
        }
        for (const openvdb::Vec4I& q : mesh.quads) {
            const double a0 = triangle(q[0], q[1], q[2]);
            const double a1 = triangle(q[0], q[2], q[3]);
            bool repeated = false;
            for (int k = 0; k < 4; ++k)
                for (int l = k + 1; l < 4; ++l) repeated = repeated || q[k] == q[l];
            if (repeated || a0 <= areaTol || a1 <= areaTol) ++t.degenerateFaces;
        }
        t.area = area;
        t.signedVolume = volume6 / 6.0;
    }

    const PolygonMesh& mesh;
    const MeshTopologyOptions& options;
    MeshTopology& t;
    const size_t numPoints;

    // Pass 1
    /// Corners of topological face f: [faceStart[f], faceStart[f+1]).
    std::vector<std::uint32_t> faceStart;
    std::vector<std::uint32_t> cornerVertex;
    std::vector<std::uint32_t> cornerFace;
    size_t numFaces = 0; // topological faces
    size_t numCorners = 0;
    // Pass 2
    std::vector<std::uint32_t> halfEdge;
    std::vector<std::uint32_t> forward, backward, firstCorner;
    size_t numEdges = 0;
    // Pass 3
    DisjointSets faceSets{0};
    DisjointSets cornerSets{0};
    // Pass 4
    std::vector<std::uint8_t> onNonManifoldEdge;
    std::vector<std::uint32_t> fans;
    std::vector<std::uint32_t> fanCorners; // one corner per fan
    std::vector<std::uint8_t> nonManifoldVertex;
    std::vector<std::uint32_t> faceComponent;
    // Pass 4, per component
    std::vector<ComponentTopology> comps;
    std::vector<std::uint8_t> badManifold, badOrientation;
};

} // namespace

MeshTopology analyseMeshTopology(const PolygonMesh& mesh, const MeshTopologyOptions& options)
{
    MeshTopology t;
    TopologyPasses passes(mesh, options, t);
    passes.countInputAndCheckSize();
    passes.layOutTopologicalFaces();
    passes.mapCornersToFacesAndCountReferencedPoints();
    passes.indexUndirectedEdges();
    passes.joinComponentsAndFans();
    passes.countEdgeKinds();
    passes.countFansAndNonManifoldVertices();
    passes.labelComponents();
    if (options.perComponent && t.components > 0) passes.analyseComponents();
    passes.measureGeometry();
    t.duplicatedPoints = countDuplicatedPoints(mesh.points, options.duplicateTolerance);
    return t;
}

std::string MeshTopology::report() const
{
    std::ostringstream os;
    os << *this;
    return os.str();
}

std::ostream& operator<<(std::ostream& os, const MeshTopology& t)
{
    os << "points: " << t.points << " (" << t.referencedPoints << " referenced, "
       << t.unreferencedPoints << " unreferenced, " << t.duplicatedPoints << " duplicated)\n"
       << "faces: " << t.faces << " (" << t.triangles << " triangles, " << t.quads << " quads, "
       << t.degenerateFaces << " degenerate, " << t.repeatedIndexFaces
       << " with a repeated index)\n"
       << "edges: " << t.edges << " (" << t.boundaryEdges << " boundary, " << t.nonManifoldEdges
       << " non-manifold, " << t.inconsistentEdges << " inconsistently oriented)\n"
       << "non-manifold vertices: " << t.nonManifoldVertices << "\n"
       << "euler characteristic (referenced points): " << t.eulerCharacteristic << "\n"
       << "components: " << t.components << "\n"
       << "closed manifold: " << (t.closedManifold() ? "yes" : "no") << "\n"
       << "area: " << t.area << "\n"
       << "signed volume: " << t.signedVolume << "\n";
    const size_t shown = std::min<size_t>(t.componentTopology.size(), 8);
    for (size_t k = 0; k < shown; ++k) {
        const ComponentTopology& c = t.componentTopology[k];
        os << "  component " << k << ": " << c.faces << " faces, " << c.vertices << " vertices, "
           << c.edges << " edges, chi " << c.eulerCharacteristic << ", boundary loops "
           << c.boundaryLoops << ", genus " << c.genus
           << (c.closedManifold ? ", closed manifold" : "") << "\n";
    }
    if (t.componentTopology.size() > shown) {
        os << "  (" << t.componentTopology.size() - shown << " more components)\n";
    }
    return os;
}

double triangleMinAngle(const openvdb::Vec3d& a, const openvdb::Vec3d& b, const openvdb::Vec3d& c)
{
    // atan2(|u × v|, u · v) is accurate for angles near 0 and π, unlike acos of the cosine.
    auto angle = [](const Vec3d& u, const Vec3d& v) {
        return std::atan2(u.cross(v).length(), u.dot(v));
    };
    const Vec3d ab = b - a, ac = c - a, bc = c - b;
    if (ab.cross(ac).lengthSqr() == 0.0) return 0.0;
    const double angA = angle(ab, ac), angB = angle(-ab, bc), angC = angle(-ac, -bc);
    return std::min({angA, angB, angC}) * (180.0 / M_PI);
}

std::vector<double> triangleMinAngles(const PolygonMesh& mesh)
{
    std::vector<double> out;
    out.reserve(mesh.triangleCount());
    const size_t n = mesh.points.size();
    auto point = [&](std::uint32_t i) {
        if (i >= n) {
            OPENVDB_THROW(openvdb::ValueError,
                "a face refers to point " << i << " but the mesh has only " << n << " points");
        }
        return toVec3d(mesh.points[i]);
    };
    for (const openvdb::Vec3I& t : mesh.triangles) {
        out.push_back(triangleMinAngle(point(t[0]), point(t[1]), point(t[2])));
    }
    for (const openvdb::Vec4I& q : mesh.quads) {
        out.push_back(triangleMinAngle(point(q[0]), point(q[1]), point(q[2])));
        out.push_back(triangleMinAngle(point(q[0]), point(q[2]), point(q[3])));
    }
    return out;
}

TriangleQuality triangleQuality(const PolygonMesh& mesh, double thresholdDegrees)
{
    TriangleQuality q;
    q.thresholdDegrees = thresholdDegrees;
    const std::vector<double> angles = triangleMinAngles(mesh);
    q.triangles = angles.size();
    if (angles.empty()) return q;
    double sum = 0.0, lo = std::numeric_limits<double>::max();
    std::uint64_t below = 0;
    for (double a : angles) {
        sum += a;
        lo = std::min(lo, a);
        if (a < thresholdDegrees) ++below;
    }
    q.minAngle = lo;
    q.meanMinAngle = sum / double(angles.size());
    q.shareBelowThreshold = double(below) / double(angles.size());
    return q;
}

} // namespace bccvdb

// ReferenceMeshers.h: brute-force reference isosurface extractors and a canonical mesh
// comparison, for tests only. They share no code with src/extract/Extract.cc: dense loops over a box
// of anchors, values read one at a time with getValue, points welded through a std::map keyed
// by the two samples of their edge. Slow on purpose, and small enough to check by eye.
//
// - referenceMarchingTetrahedra: straight from docs/cell-geometry.md's definition of the
//   tetrahedra, no case tables; each tetrahedron is handled by direct reasoning (1 vs 3, 2 vs 2) and oriented
//   by a geometric test on its real vertex positions.
// All of them wind faces as PolygonMesh.h says (volumeToMesh's convention): (b - a) × (c - a)
// points towards the *below* side, so a closed surface around a region below the isovalue has a
// negative MeshTopology::signedVolume.
// - referenceTableMesher / referenceMarchingCubes: the product's cells and tables
//   (methodCells), the product's cell rule, naive machinery; to compare with the sparse
//   extractor (same cells, same tables, different code).
// - sameTriangleSets: equality of two meshes up to point order, triangle order and rotation;
//   sameSurfaceUpToQuadDiagonals also allows quads split along the other diagonal.
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/CaseTables.h>
#include <bccvdb/core/Lattice.h>
#include <bccvdb/core/Method.h>
#include <bccvdb/core/PolygonMesh.h>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace bccvdb {
namespace testref {

/// Which cells of the anchor box a reference mesher meshes.
enum class CellRule {
    EveryCell, ///< every cell anchored in the box, whatever its samples' states
    AnyActive, ///< cells with at least one active vertex (the product's Boundary::Active)
    AllActive, ///< cells whose vertices are all active (Boundary::AllActive)
};

/// What a reference mesher did, for tests that look inside.
struct ReferenceInfo {
    /// Per output point: the lattice edge it lies on, smaller sample (sampleLess) first.
    std::vector<std::array<Sample, 2>> pointEdges;
    std::uint64_t cellsVisited = 0;     ///< cells that passed the cell rule
    std::uint64_t cellsIntersected = 0; ///< of those, cells with vertices on both sides
};

/// A total order on samples (lattice, then x, y, z) that fixes each edge's canonical direction.
inline bool sampleLess(const Sample& a, const Sample& b)
{
    return std::make_tuple(int(a.lattice), a.ijk.x(), a.ijk.y(), a.ijk.z()) <
           std::make_tuple(int(b.lattice), b.ijk.x(), b.ijk.y(), b.ijk.z());
}

using SampleKey = std::array<int, 4>;
inline SampleKey sampleKey(const Sample& s)
{
    return SampleKey{int(s.lattice), s.ijk.x(), s.ijk.y(), s.ijk.z()};
}

/// What mergeReferencePoints() removed.
struct ReferenceMergeCounts {
    size_t collapsed = 0;     ///< triangles with a repeated corner
    size_t oppositePairs = 0; ///< pairs of opposite triangles on the same three corners
};

/// The brute-force merge of a reference mesh's points: triangle corner i becomes point @a to[i]
/// of @a points; triangles with a repeated corner go, then pairs of triangles on the same three
/// corners with opposite orientations (the k-th of one orientation with the k-th of the other,
/// in triangle order), then the points no triangle uses (the rest renumbered in order of first
/// use).
inline PolygonMesh mergeReferencePoints(const std::vector<openvdb::Vec3s>& points,
    const std::vector<openvdb::Vec3I>& triangles, const std::vector<std::uint32_t>& to,
    ReferenceMergeCounts* counts = nullptr)
{
    ReferenceMergeCounts c;
    std::vector<openvdb::Vec3I> tris;
    // Each distinct corner set, with the triangles on it of either orientation.
    std::map<std::array<std::uint32_t, 3>, std::array<std::vector<size_t>, 2>> byCorners;
    for (const openvdb::Vec3I& tri : triangles) {
        const openvdb::Vec3I m(to[tri[0]], to[tri[1]], to[tri[2]]);
        if (m[0] == m[1] || m[1] == m[2] || m[0] == m[2]) {
            ++c.collapsed;
            continue;
        }
        // Sorting three corners is an even or odd permutation: the orientation.
        std::array<std::uint32_t, 3> k{m[0], m[1], m[2]};
        int swaps = 0;
        for (int pass = 0; pass < 2; ++pass) {
            for (int i = 0; i < 2; ++i) {
                if (k[size_t(i)] > k[size_t(i) + 1]) {
                    std::swap(k[size_t(i)], k[size_t(i) + 1]);
                    ++swaps;
                }
            }
        }
        byCorners[k][size_t(swaps % 2)].push_back(tris.size());
        tris.push_back(m);
    }
    std::vector<bool> keep(tris.size(), true);
    for (const auto& entry : byCorners) {
        const auto& sides = entry.second;
        const size_t pairs = std::min(sides[0].size(), sides[1].size());
        for (size_t k = 0; k < pairs; ++k) keep[sides[0][k]] = keep[sides[1][k]] = false;
        c.oppositePairs += pairs;
    }
    PolygonMesh out;
    std::map<std::uint32_t, std::uint32_t> renumber;
    for (size_t i = 0; i < tris.size(); ++i) {
        if (!keep[i]) continue;
        openvdb::Vec3I tri;
        for (int k = 0; k < 3; ++k) {
            const auto it = renumber.emplace(tris[i][k], std::uint32_t(out.points.size()));
            if (it.second) out.points.push_back(points[tris[i][k]]);
            tri[k] = it.first->second;
        }
        out.triangles.push_back(tri);
    }
    if (counts) *counts = c;
    return out;
}

/// The active samples' index box of both lattices, grown by @a pad: the anchors a reference
/// mesher visits.
inline openvdb::CoordBBox activeAnchorBox(const BccFloatGrid& g, int pad)
{
    openvdb::CoordBBox box = g.primary().evalActiveVoxelBoundingBox();
    box.expand(g.secondary().evalActiveVoxelBoundingBox());
    box.expand(pad);
    return box;
}


namespace detail {

/// Points on lattice edges, one per edge, welded through a std::map.
class EdgeWelder
{
public:
    EdgeWelder(PolygonMesh& mesh, ReferenceInfo* info)
        : mMesh(mesh)
        , mInfo(info)
    {
    }

    /// The point on edge (a, b) where the linear interpolant of the values equals @a iso, with
    /// world positions @a pa, @a pb. Computed from the canonical end, so that every cell sharing
    /// the edge would get the same point.
    openvdb::Index32 point(
        Sample a, double va, openvdb::Vec3d pa, Sample b, double vb, openvdb::Vec3d pb, double iso)
    {
        if (sampleLess(b, a)) {
            std::swap(a, b);
            std::swap(va, vb);
            std::swap(pa, pb);
        }
        const auto key = std::make_pair(sampleKey(a), sampleKey(b));
        auto it = mIndex.find(key);
        if (it != mIndex.end()) return it->second;
        if ((va < iso) == (vb < iso)) {
            std::ostringstream os;
            os << "reference mesher: edge " << sampleKey(a)[0] << a.ijk << " - " << sampleKey(b)[0]
               << b.ijk << " does not cross the isovalue " << iso << " (values " << va << ", " << vb
               << ")";
            throw std::logic_error(os.str());
        }
        const double t = (iso - va) / (vb - va);
        const openvdb::Vec3d p = pa + t * (pb - pa);
        const auto index = openvdb::Index32(mMesh.points.size());
        mMesh.points.emplace_back(float(p.x()), float(p.y()), float(p.z()));
        if (mInfo) mInfo->pointEdges.push_back({a, b});
        mIndex.emplace(key, index);
        return index;
    }

private:
    PolygonMesh& mMesh;
    ReferenceInfo* mInfo;
    std::map<std::pair<SampleKey, SampleKey>, openvdb::Index32> mIndex;
};

template <typename ActiveFn>
bool passesRule(CellRule rule, int n, ActiveFn&& isActive)
{
    if (rule == CellRule::EveryCell) return true;
    int active = 0;
    for (int i = 0; i < n; ++i) active += isActive(i) ? 1 : 0;
    return rule == CellRule::AnyActive ? active > 0 : active == n;
}

inline double det3(const openvdb::Vec3d& a, const openvdb::Vec3d& b, const openvdb::Vec3d& c)
{
    return a.dot(b.cross(c));
}

} // namespace detail

/// @brief Call @a op(const std::array<Sample,4>&) for every Delaunay tetrahedron anchored in
/// @a anchors, straight from docs/cell-geometry.md: per primary anchor p, per axis a (b, c the
/// next two axes cyclically), the tetrahedra {p, p+e_a, q_m, q_{m+1 mod 4}} with secondary
/// q0 = p, q1 = p-e_b, q2 = p-e_b-e_c, q3 = p-e_c.
template <typename OpT>
void forEachReferenceTetrahedron(const openvdb::CoordBBox& anchors, OpT&& op)
{
    if (anchors.empty()) return;
    for (int x = anchors.min().x(); x <= anchors.max().x(); ++x)
        for (int y = anchors.min().y(); y <= anchors.max().y(); ++y)
            for (int z = anchors.min().z(); z <= anchors.max().z(); ++z) {
                const openvdb::Coord p(x, y, z);
                for (int a = 0; a < 3; ++a) {
                    const int b = (a + 1) % 3, c = (a + 2) % 3;
                    openvdb::Coord ea(0), eb(0), ec(0);
                    ea[a] = 1;
                    eb[b] = 1;
                    ec[c] = 1;
                    const openvdb::Coord q[4] = {p, p - eb, p - eb - ec, p - ec};
                    for (int m = 0; m < 4; ++m) {
                        const std::array<Sample, 4> tet = {Sample{Lattice::Primary, p},
                            Sample{Lattice::Primary, p + ea}, Sample{Lattice::Secondary, q[m]},
                            Sample{Lattice::Secondary, q[(m + 1) % 4]}};
                        op(tet);
                    }
                }
            }
}

/// @brief Marching Tetrahedra by direct reasoning on every tetrahedron anchored in @a anchors.
///
/// A sample is below when its value < @a iso. A tetrahedron with one vertex on its own side
/// gives one triangle on the three edges leaving it; with two on each side, the quad on the four
/// crossing edges, cycle (ac, ad, bd, bc) for below a < b and above c < d (sampleLess), split
/// along its ac–bd diagonal. Each triangle's side is decided from the tetrahedron's vertex
/// positions (so it holds for a triangle shrunk to a point too): first wound so that
/// (q - p) × (r - p) points towards the above side, then emitted reversed, in PolygonMesh's
/// convention (towards the below side).
/// @param anchors  primary anchors, inclusive box
/// @param rule     which tetrahedra to mesh (default: all of them, the pure definition)
inline PolygonMesh referenceMarchingTetrahedra(const BccFloatGrid& grid, double iso,
    const openvdb::CoordBBox& anchors, CellRule rule = CellRule::EveryCell,
    ReferenceInfo* info = nullptr)
{
    using openvdb::Vec3d;
    PolygonMesh mesh;
    detail::EdgeWelder welder(mesh, info);
    forEachReferenceTetrahedron(anchors, [&](const std::array<Sample, 4>& tet) {
        if (!detail::passesRule(rule, 4, [&](int i) { return grid.isActive(tet[i]); })) return;
        if (info) ++info->cellsVisited;
        double v[4];
        Vec3d x[4];
        std::vector<int> below, above;
        for (int i = 0; i < 4; ++i) {
            v[i] = double(grid.getValue(tet[i]));
            x[i] = grid.worldPosition(tet[i]);
            (v[i] < iso ? below : above).push_back(i);
        }
        if (below.empty() || above.empty()) return;
        if (info) ++info->cellsIntersected;
        auto pointOn = [&](int i, int j) {
            return welder.point(tet[i], v[i], x[i], tet[j], v[j], x[j], iso);
        };
        if (below.size() != 2) {
            // One vertex s alone on its side; the triangle on edges s-o1, s-o2, s-o3 has normal
            // n with n·(s - P) = -t1 t2 t3 det(o1-s, o2-s, o3-s), t_i in (0,1]: n points towards
            // s exactly when that determinant is negative.
            const bool sAbove = below.size() == 3;
            const int s = sAbove ? above[0] : below[0];
            std::vector<int> o = sAbove ? below : above;
            const double d = detail::det3(x[o[0]] - x[s], x[o[1]] - x[s], x[o[2]] - x[s]);
            const bool towardsS = d < 0.0;
            if (towardsS != sAbove) std::swap(o[1], o[2]);
            // Reversed on output: PolygonMesh winds towards the below side.
            mesh.triangles.emplace_back(pointOn(s, o[0]), pointOn(s, o[2]), pointOn(s, o[1]));
            return;
        }
        int a = below[0], b = below[1], c = above[0], d = above[1];
        if (sampleLess(tet[b], tet[a])) std::swap(a, b);
        if (sampleLess(tet[d], tet[c])) std::swap(c, d);
        // With the crossings at the edges' midpoints the quad (ac, ad, bd, bc) is a
        // parallelogram with normal (d - c) × (b - a); each of its triangles keeps that sense for
        // any crossings inside the edges, so the tetrahedron's vertices decide the winding.
        const Vec3d n = (x[d] - x[c]).cross(x[b] - x[a]);
        const Vec3d up = (x[c] + x[d]) - (x[a] + x[b]);
        openvdb::Index32 q[4] = {pointOn(a, c), pointOn(a, d), pointOn(b, d), pointOn(b, c)};
        if (n.dot(up) < 0.0) std::swap(q[1], q[3]);
        // Reversed on output: PolygonMesh winds towards the below side.
        mesh.triangles.emplace_back(q[0], q[2], q[1]);
        mesh.triangles.emplace_back(q[0], q[3], q[2]);
    });
    return mesh;
}

namespace detail {

/// The table-driven loop shared by the BCC and Cartesian references. @a sampleAt(Sample) gives
/// {value, active, world position} of an absolute sample.
template <typename SampleFn>
PolygonMesh tableMesh(const MethodCells& mc, double iso, const openvdb::CoordBBox& anchors,
    CellRule rule, ReferenceInfo* info, SampleFn&& sampleAt)
{
    PolygonMesh mesh;
    EdgeWelder welder(mesh, info);
    if (anchors.empty()) return mesh;
    std::vector<Sample> s;
    std::vector<double> v;
    std::vector<openvdb::Vec3d> x;
    std::vector<char> on;
    for (int px = anchors.min().x(); px <= anchors.max().x(); ++px)
        for (int py = anchors.min().y(); py <= anchors.max().y(); ++py)
            for (int pz = anchors.min().z(); pz <= anchors.max().z(); ++pz) {
                const openvdb::Coord p(px, py, pz);
                for (size_t ci = 0; ci < mc.cells.size(); ++ci) {
                    const CellDefinition& cell = mc.cells[ci];
                    const CaseTable& table = mc.tables[ci];
                    const int n = int(cell.vertices.size());
                    s.resize(n);
                    v.resize(n);
                    x.resize(n);
                    on.resize(n);
                    for (int i = 0; i < n; ++i) {
                        s[i] = Sample{cell.vertices[i].lattice, p + cell.vertices[i].ijk};
                        const auto r = sampleAt(s[i]);
                        v[i] = std::get<0>(r);
                        on[i] = std::get<1>(r) ? 1 : 0;
                        x[i] = std::get<2>(r);
                    }
                    if (!passesRule(rule, n, [&](int i) { return on[i] != 0; })) continue;
                    if (info) ++info->cellsVisited;
                    unsigned caseIndex = 0;
                    double sum = 0.0;
                    for (int i = 0; i < n; ++i) {
                        if (v[i] < iso) caseIndex |= 1u << i;
                        sum += v[i];
                    }
                    if (caseIndex == 0 || caseIndex == (1u << n) - 1) continue;
                    if (info) ++info->cellsIntersected;
                    if (cell.centreVertex && sum / n < iso) caseIndex |= 1u << n;
                    for (std::uint32_t t = table.caseOffsets[caseIndex];
                         t < table.caseOffsets[caseIndex + 1]; ++t) {
                        openvdb::Index32 tri[3];
                        for (int k = 0; k < 3; ++k) {
                            const auto& e = table.edges[table.triangles[t][k]];
                            tri[k] = welder.point(
                                s[e[0]], v[e[0]], x[e[0]], s[e[1]], v[e[1]], x[e[1]], iso);
                        }
                        // Tables wind towards the above side, PolygonMesh the other way.
                        mesh.triangles.emplace_back(tri[0], tri[2], tri[1]);
                    }
                }
            }
    return mesh;
}

} // namespace detail

/// @brief Naive dense mesher over the product's cells and case tables (methodCells).
/// For every anchor p in @a anchors and every cell of @a method that passes @a rule, the case
/// index has bit i set when vertex i's value (grid.getValue: inactive samples take the tree's
/// value) is < @a iso; for a cell with a centre vertex (MOAVG) the extra bit is set when the mean
/// of the real vertices' values is < @a iso. Faces are emitted reversed from the tables' winding,
/// in PolygonMesh's convention (as the production extractor does).
inline PolygonMesh referenceTableMesher(const BccFloatGrid& grid, double iso, Method method,
    const openvdb::CoordBBox& anchors, CellRule rule, ReferenceInfo* info = nullptr)
{
    if (!isBccMethod(method)) {
        throw std::invalid_argument("referenceTableMesher: use referenceMarchingCubes for MC");
    }
    return detail::tableMesh(methodCells(method), iso, anchors, rule, info, [&](const Sample& s) {
        return std::make_tuple(double(grid.getValue(s)), grid.isActive(s), grid.worldPosition(s));
    });
}

/// @brief As above; @a requireActiveVertex true is the product's rule (a cell is meshed when at
/// least one vertex is active), false meshes every cell anchored in the box.
inline PolygonMesh referenceTableMesher(const BccFloatGrid& grid, double iso, Method method,
    const openvdb::CoordBBox& anchors, bool requireActiveVertex = true,
    ReferenceInfo* info = nullptr)
{
    return referenceTableMesher(grid, iso, method, anchors,
        requireActiveVertex ? CellRule::AnyActive : CellRule::EveryCell, info);
}

/// @brief Naive dense Marching Cubes with the product's MC table (methodCells(Method::MC)):
/// voxel p is the cell anchored at p; vertices are primary-lattice offsets, i.e. voxels of
/// @a grid, positioned by its transform.
inline PolygonMesh referenceMarchingCubes(const openvdb::FloatGrid& grid, double iso,
    const openvdb::CoordBBox& anchors, CellRule rule = CellRule::AnyActive,
    ReferenceInfo* info = nullptr)
{
    const auto& tree = grid.tree();
    return detail::tableMesh(
        methodCells(Method::MC), iso, anchors, rule, info, [&](const Sample& s) {
            return std::make_tuple(double(tree.getValue(s.ijk)), tree.isValueOn(s.ijk),
                grid.transform().indexToWorld(s.ijk));
        });
}

namespace detail {

using Tri = std::array<std::uint32_t, 3>;

/// Both meshes' triangles over shared position ids (see sameTriangleSets), each rotated to its
/// lexicographically smallest rotation, sorted.
struct CanonicalPair {
    std::vector<Tri> a, b;
    std::vector<openvdb::Vec3d> positions; ///< id -> position
};

inline CanonicalPair canonicalTriangles(const PolygonMesh& ma, const PolygonMesh& mb, double tol)
{
    using Cell = std::array<std::int64_t, 3>;
    CanonicalPair out;
    std::map<Cell, std::vector<std::uint32_t>> cells; // cell -> ids of positions stored there
    const double h = tol > 0.0 ? tol : 0.0;
    auto cellOf = [&](const openvdb::Vec3d& p) {
        Cell c;
        if (h == 0.0) {
            // Exact matching: the cell is the float position itself (+0 and -0 alike).
            for (int i = 0; i < 3; ++i) {
                const float f = float(p[i]) == 0.0f ? 0.0f : float(p[i]);
                std::int32_t bits;
                std::memcpy(&bits, &f, sizeof bits);
                c[i] = bits;
            }
            return c;
        }
        for (int i = 0; i < 3; ++i) c[i] = std::int64_t(std::floor(p[i] / h));
        return c;
    };
    auto idOf = [&](const openvdb::Vec3s& ps) {
        const openvdb::Vec3d p(ps.x(), ps.y(), ps.z());
        const Cell c = cellOf(p);
        const int r = h == 0.0 ? 0 : 1;
        for (int dx = -r; dx <= r; ++dx)
            for (int dy = -r; dy <= r; ++dy)
                for (int dz = -r; dz <= r; ++dz) {
                    auto it = cells.find(Cell{c[0] + dx, c[1] + dy, c[2] + dz});
                    if (it == cells.end()) continue;
                    for (std::uint32_t id : it->second) {
                        const openvdb::Vec3d d = out.positions[id] - p;
                        if (std::abs(d.x()) <= h && std::abs(d.y()) <= h && std::abs(d.z()) <= h) {
                            return id;
                        }
                    }
                }
        const auto id = std::uint32_t(out.positions.size());
        out.positions.push_back(p);
        cells[c].push_back(id);
        return id;
    };
    auto canonical = [&](const PolygonMesh& m) {
        std::vector<std::uint32_t> ids(m.points.size());
        for (size_t i = 0; i < m.points.size(); ++i) ids[i] = idOf(m.points[i]);
        std::vector<Tri> list;
        list.reserve(m.triangleCount());
        auto add = [&](std::uint32_t i, std::uint32_t j, std::uint32_t k) {
            if (i >= ids.size() || j >= ids.size() || k >= ids.size()) {
                throw std::out_of_range("mesh comparison: a face refers to a missing point");
            }
            const Tri t = {ids[i], ids[j], ids[k]};
            Tri best = t;
            for (int r = 1; r < 3; ++r) {
                const Tri rot = {t[r], t[(r + 1) % 3], t[(r + 2) % 3]};
                if (rot < best) best = rot;
            }
            list.push_back(best);
        };
        for (const auto& t : m.triangles) add(t[0], t[1], t[2]);
        for (const auto& q : m.quads) {
            add(q[0], q[1], q[2]);
            add(q[0], q[2], q[3]);
        }
        std::sort(list.begin(), list.end());
        return list;
    };
    out.a = canonical(ma);
    out.b = canonical(mb);
    return out;
}

inline void showTriangles(std::ostream& os, const char* label, const std::vector<Tri>& list,
    const std::vector<openvdb::Vec3d>& positions)
{
    for (size_t i = 0; i < std::min<size_t>(list.size(), 4); ++i) {
        os << "\n  " << label << ": " << positions[list[i][0]] << " " << positions[list[i][1]]
           << " " << positions[list[i][2]];
    }
}

} // namespace detail

/// @brief Whether two meshes have the same triangles, independent of point order, triangle
/// order and rotation, but keeping orientation.
///
/// Points are matched by position: each point joins the first earlier point (of either mesh)
/// within @a tol on every coordinate (world units), found through a grid of cells of size
/// @a tol; @a tol <= 0 asks for equal float coordinates. Quads count as their triangles (0,1,2)
/// and (0,2,3). Each triangle is rotated so that its smallest position id comes first (cyclic
/// order, hence orientation, kept); the two sorted lists must be equal as multisets.
/// Welding is not compared (a mesh with duplicated points matches its welded twin): check it with
/// analyseMeshTopology().duplicatedPoints.
/// @param why  if given and the meshes differ, a few of the triangles found in one mesh only
inline bool sameTriangleSets(
    const PolygonMesh& a, const PolygonMesh& b, double tol, std::string* why = nullptr)
{
    const detail::CanonicalPair c = detail::canonicalTriangles(a, b, tol);
    if (c.a == c.b) return true;
    if (why) {
        std::vector<detail::Tri> onlyA, onlyB;
        std::set_difference(
            c.a.begin(), c.a.end(), c.b.begin(), c.b.end(), std::back_inserter(onlyA));
        std::set_difference(
            c.b.begin(), c.b.end(), c.a.begin(), c.a.end(), std::back_inserter(onlyB));
        std::ostringstream os;
        os << "meshes differ: " << c.a.size() << " vs " << c.b.size() << " triangles; "
           << onlyA.size() << " only in the first, " << onlyB.size() << " only in the second";
        detail::showTriangles(os, "only in first", onlyA, c.positions);
        detail::showTriangles(os, "only in second", onlyB, c.positions);
        *why = os.str();
    }
    return false;
}

/// @brief Like sameTriangleSets, but a quad split along one diagonal in one mesh may be split
/// along the other in the other mesh (Marching Tetrahedra's 2-vs-2 case has two valid splits).
///
/// The triangles found in one mesh only must pair up, in each mesh, across an edge that the
/// other mesh lacks (the diagonal), the two traversing it in opposite directions; the oriented
/// quads so formed (compared up to rotation) must then be the same in both meshes.
/// @param flipped  if given: how many quads were split differently
inline bool sameSurfaceUpToQuadDiagonals(const PolygonMesh& a, const PolygonMesh& b, double tol,
    std::string* why = nullptr, size_t* flipped = nullptr)
{
    using detail::Tri;
    using Quad = std::array<std::uint32_t, 4>;
    using Edge = std::pair<std::uint32_t, std::uint32_t>;
    const detail::CanonicalPair c = detail::canonicalTriangles(a, b, tol);
    std::vector<Tri> onlyA, onlyB;
    std::set_difference(c.a.begin(), c.a.end(), c.b.begin(), c.b.end(), std::back_inserter(onlyA));
    std::set_difference(c.b.begin(), c.b.end(), c.a.begin(), c.a.end(), std::back_inserter(onlyB));
    std::ostringstream os;
    auto undirected = [](std::uint32_t u, std::uint32_t v) {
        return u < v ? Edge(u, v) : Edge(v, u);
    };
    auto edgesOf = [&](const std::vector<Tri>& list) {
        std::set<Edge> e;
        for (const Tri& t : list)
            for (int k = 0; k < 3; ++k) e.insert(undirected(t[k], t[(k + 1) % 3]));
        return e;
    };
    // Pair one mesh's leftover triangles into quads across the edges the other mesh lacks.
    auto quadsOf = [&](const std::vector<Tri>& left, const std::set<Edge>& otherEdges,
                       const char* label, std::vector<Quad>& quads) {
        std::map<Edge, std::vector<std::pair<Tri, int>>> byDiagonal; // (triangle, diagonal's k)
        for (const Tri& t : left) {
            int found = -1, count = 0;
            for (int k = 0; k < 3; ++k) {
                if (!otherEdges.count(undirected(t[k], t[(k + 1) % 3]))) {
                    found = k;
                    ++count;
                }
            }
            if (count != 1) {
                os << label << " has a triangle with " << count
                   << " edges missing from the other mesh (not a flipped quad diagonal)";
                detail::showTriangles(os, label, {t}, c.positions);
                return false;
            }
            byDiagonal[undirected(t[found], t[(found + 1) % 3])].emplace_back(t, found);
        }
        for (const auto& kv : byDiagonal) {
            if (kv.second.size() != 2) {
                os << label << ": " << kv.second.size() << " triangles on a diagonal, not 2";
                return false;
            }
            // Triangle (u, v, o) with diagonal u->v, the other (v, u, o2): quad (u, o2, v, o).
            const Tri& t1 = kv.second[0].first;
            const Tri& t2 = kv.second[1].first;
            const int k1 = kv.second[0].second, k2 = kv.second[1].second;
            const std::uint32_t u = t1[k1], v = t1[(k1 + 1) % 3], o = t1[(k1 + 2) % 3];
            if (t2[k2] != v || t2[(k2 + 1) % 3] != u) {
                os << label << ": two triangles traverse their diagonal the same way";
                return false;
            }
            const std::uint32_t o2 = t2[(k2 + 2) % 3];
            const Quad q = {u, o2, v, o};
            Quad best = q;
            for (int r = 1; r < 4; ++r) {
                const Quad rot = {q[r], q[(r + 1) % 4], q[(r + 2) % 4], q[(r + 3) % 4]};
                if (rot < best) best = rot;
            }
            quads.push_back(best);
        }
        std::sort(quads.begin(), quads.end());
        return true;
    };
    std::vector<Quad> qa, qb;
    bool ok =
        quadsOf(onlyA, edgesOf(c.b), "first", qa) && quadsOf(onlyB, edgesOf(c.a), "second", qb);
    if (ok && qa != qb) {
        os << "the differently split quads differ (" << qa.size() << " vs " << qb.size() << ")";
        ok = false;
    }
    if (flipped) *flipped = ok ? qa.size() : 0;
    if (!ok && why) *why = os.str();
    return ok;
}

} // namespace testref
} // namespace bccvdb

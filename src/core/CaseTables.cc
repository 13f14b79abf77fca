// CaseTables.cc: the cells of every method and their case tables, generated from each cell's
// tetrahedral decomposition (never typed in), and Section 8's triangles-per-cell model computed
// from the generated tables.
//
// How a grouped cell's table is made (docs/cell-geometry.md, paper Sections 5-7), for every
// sign case:
//  1. Marching Tetrahedra on the cell's tetrahedra. Its surface has points on the cell's edges
//     and on interior edges (octahedra: the spine, or the centre's edges for the averaged
//     variants; hexahedra: the spine and the six face diagonals).
//  2. The surface's connected components, their Euler characteristic and their boundary loops on
//     the cell's boundary. Points on face diagonals are dropped from the loops: the straight
//     segment between the two hexahedron-edge crossings of a face depends on that face's signs
//     alone, so the hexahedron on the other side makes the same segment.
//  3. Each component is re-triangulated on its loop points only: a disc (one loop, χ = 1) as a
//     polygon, an annulus (two loops, χ = 0) as a band. Among the triangulations the dynamic
//     programme keeps only those whose triangles cross no interior edge that the component must
//     not cross (judged geometrically on many value sets with the case's signs) and whose
//     triangles do not lie on a face; it prefers one crossing per linked edge, consistent
//     orientation and small area. Where none exists (or the component is neither disc nor
//     annulus) the component keeps its interior point: a fan around the spine point (MMH only).
// Marching Cubes has no tetrahedra: its loops come from a face rule (on an ambiguous face the
// two below corners are connected, the two above corners never), each loop closed as a disc.
#include <bccvdb/core/CaseTables.h>

#include "CellReach.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace bccvdb {
namespace {

using openvdb::Coord;
using openvdb::Vec3d;

// ------------------------------------------------------------------------------------ cells

Coord unitCoord(int axis)
{
    Coord c(0, 0, 0);
    c[axis] = 1;
    return c;
}
Sample primaryAt(const Coord& c) { return Sample(Lattice::Primary, c); }
Sample secondaryAt(const Coord& c) { return Sample(Lattice::Secondary, c); }
const char kAxisName[] = "xyz";

/// The four secondary samples around the primary edge p — p+e_a, in ring order
/// (docs/cell-geometry.md).
std::array<Coord, 4> ringAround(int a)
{
    const Coord eb = unitCoord((a + 1) % 3), ec = unitCoord((a + 2) % 3);
    return {Coord(0, 0, 0), -eb, -eb - ec, -ec};
}

std::vector<CellDefinition> tetrahedronCells()
{
    std::vector<CellDefinition> cells;
    for (int a = 0; a < 3; ++a) {
        const std::array<Coord, 4> q = ringAround(a);
        for (int m = 0; m < 4; ++m) {
            CellDefinition c;
            c.name = std::string("tet ") + kAxisName[a] + char('0' + m);
            c.vertices = {primaryAt(Coord(0, 0, 0)), primaryAt(unitCoord(a)), secondaryAt(q[m]),
                secondaryAt(q[(m + 1) % 4])};
            c.tetrahedra = {{0, 1, 2, 3}};
            cells.push_back(c);
        }
    }
    return cells;
}

/// Octahedra around the primary edges; with @a centre, split into 8 tetrahedra around a virtual
/// centre vertex (index 6) instead of the 4 tetrahedra around the spine.
std::vector<CellDefinition> octahedronCells(bool centre)
{
    std::vector<CellDefinition> cells;
    for (int a = 0; a < 3; ++a) {
        const std::array<Coord, 4> q = ringAround(a);
        CellDefinition c;
        c.name = std::string("oct ") + kAxisName[a];
        c.vertices = {primaryAt(Coord(0, 0, 0)), primaryAt(unitCoord(a))};
        for (int m = 0; m < 4; ++m) c.vertices.push_back(secondaryAt(q[m]));
        for (int m = 0; m < 4; ++m) {
            const int r0 = 2 + m, r1 = 2 + (m + 1) % 4;
            if (centre) {
                c.tetrahedra.push_back({6, 0, r0, r1});
                c.tetrahedra.push_back({6, 1, r0, r1});
            } else {
                c.tetrahedra.push_back({0, 1, r0, r1});
            }
        }
        c.centreVertex = centre;
        cells.push_back(c);
    }
    return cells;
}

std::vector<CellDefinition> hexahedronCells()
{
    const Coord ex = unitCoord(0), ey = unitCoord(1), ez = unitCoord(2), o(0, 0, 0);
    CellDefinition h0;
    h0.name = "hex primary";
    h0.vertices = {primaryAt(o), secondaryAt(o), primaryAt(ex), secondaryAt(-ey), primaryAt(ez),
        secondaryAt(-ex), primaryAt(ey), secondaryAt(-ez)};
    // The hexahedron whose spine runs from secondary q = p - (1,1,1) to primary p.
    const Coord q(-1, -1, -1);
    CellDefinition h1;
    h1.name = "hex secondary";
    h1.vertices = {secondaryAt(q), primaryAt(o), secondaryAt(q + ex), primaryAt(-ey),
        secondaryAt(q + ez), primaryAt(-ex), secondaryAt(q + ey), primaryAt(-ez)};
    for (CellDefinition* h : {&h0, &h1}) {
        for (int k = 0; k < 6; ++k) h->tetrahedra.push_back({0, 1, 2 + k, 2 + (k + 1) % 6});
    }
    return {h0, h1};
}

CellDefinition cubeCell()
{
    CellDefinition c;
    c.name = "cube";
    for (int i = 0; i < 8; ++i) c.vertices.push_back(primaryAt(Coord(i & 1, (i >> 1) & 1, i >> 2)));
    return c;
}

// ------------------------------------------------------------------------ small geometry

double orient3(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d)
{
    return (b - a).cross(c - a).dot(d - a);
}

/// True when segment pq meets the closed triangle abc or passes within a hair of it
/// (conservative: a near miss counts as a hit).
bool segmentMeetsTriangle(
    const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b, const Vec3d& c)
{
    constexpr double tol = 1e-13;
    const double dp = orient3(a, b, c, p), dq = orient3(a, b, c, q);
    if ((dp > tol && dq > tol) || (dp < -tol && dq < -tol)) return false;
    const double s0 = orient3(p, q, a, b), s1 = orient3(p, q, b, c), s2 = orient3(p, q, c, a);
    const bool neg = s0 < -tol || s1 < -tol || s2 < -tol;
    const bool pos = s0 > tol || s1 > tol || s2 > tol;
    return !(neg && pos);
}

/// Deterministic generator (splitmix64), so tables never depend on the standard library.
struct SplitMix {
    std::uint64_t state;
    explicit SplitMix(std::uint64_t seed) : state(seed) { }
    std::uint64_t next()
    {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
};

/// Magnitudes |value - iso| per vertex for the geometric tests: midpoints, each vertex alone
/// very close to the isovalue (crossings near that end of its edges) and alone far from it,
/// random extreme mixtures, and log-uniform random values.
std::vector<std::vector<double>> magnitudeSets(int n, std::uint64_t seed)
{
    constexpr double tiny = 1e-3;
    std::vector<std::vector<double>> sets;
    sets.push_back(std::vector<double>(n, 1.0));
    for (int v = 0; v < n; ++v) {
        std::vector<double> a(n, 1.0), b(n, tiny);
        a[v] = tiny;
        b[v] = 1.0;
        sets.push_back(a);
        sets.push_back(b);
    }
    SplitMix rng(seed);
    for (int s = 0; s < 8; ++s) {
        std::vector<double> a(n);
        for (double& x : a) x = (rng.next() & 1) ? 1.0 : tiny;
        sets.push_back(a);
    }
    for (int s = 0; s < 24; ++s) {
        std::vector<double> a(n);
        for (double& x : a) x = std::pow(tiny, rng.uniform());
        sets.push_back(a);
    }
    return sets;
}

// -------------------------------------------------------------------------- cell analysis

enum class EdgeKind : std::uint8_t { Cell, FaceDiagonal, Interior };

/// A cell's decomposition seen as a complex: every tetrahedron edge classified, the boundary
/// faces (tetrahedron faces used once, merged across face diagonals), and the table's edges.
struct CellAnalysis {
    int realCount = 0; ///< vertices with their own sample
    int bitCount = 0;  ///< realCount plus the centre, if any
    std::vector<Vec3d> pos;
    std::vector<std::array<int, 4>> tets;
    std::vector<std::array<int, 2>> edges;
    std::vector<EdgeKind> kinds;
    std::vector<int> edgeMatrix;             ///< bitCount² -> edge id or -1
    std::vector<std::vector<int>> edgeFaces; ///< per edge: the boundary faces it lies on
    std::vector<Vec3d> faceNormals;          ///< outward unit normals
    std::vector<int> tableIndex;             ///< edge -> CaseTable edge, or -1
    std::vector<int> tableEdges;             ///< CaseTable edge -> edge
    std::vector<int> constraintEdges;        ///< interior edges the surface must respect

    int edgeId(int a, int b) const { return edgeMatrix[a * bitCount + b]; }
    bool shareFace(int e0, int e1) const
    {
        for (int f : edgeFaces[e0]) {
            if (std::find(edgeFaces[e1].begin(), edgeFaces[e1].end(), f) != edgeFaces[e1].end())
                return true;
        }
        return false;
    }
};

int findRoot(std::vector<int>& parent, int i)
{
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
}

/// @param interiorPoints   interior edges may carry mesh points (MMH's spine)
/// @param interiorConstrain the surface must respect interior edges (they are real lattice
///                          edges, not the virtual centre's)
CellAnalysis analyseCell(const CellDefinition& def, bool interiorPoints, bool interiorConstrain)
{
    CellAnalysis A;
    A.realCount = int(def.vertices.size());
    A.bitCount = A.realCount + (def.centreVertex ? 1 : 0);
    for (const Sample& s : def.vertices) A.pos.push_back(s.indexPosition());
    if (def.centreVertex) {
        Vec3d c(0.0);
        for (int i = 0; i < A.realCount; ++i) c += A.pos[i];
        A.pos.push_back(c / double(A.realCount));
    }
    A.tets = def.tetrahedra;
    const int n = A.bitCount;
    std::vector<char> used(n * n, 0);
    for (const auto& t : A.tets) {
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
                if (t[i] < t[j]) used[t[i] * n + t[j]] = 1;
    }
    A.edgeMatrix.assign(n * n, -1);
    for (int a = 0; a < n; ++a) {
        for (int b = a + 1; b < n; ++b) {
            if (!used[a * n + b]) continue;
            A.edgeMatrix[a * n + b] = A.edgeMatrix[b * n + a] = int(A.edges.size());
            A.edges.push_back({a, b});
        }
    }
    // Boundary triangles: tetrahedron faces that only one tetrahedron has.
    struct FaceUse {
        int count = 0;
        int opposite = -1;
    };
    std::map<std::array<int, 3>, FaceUse> faceUse;
    for (const auto& t : A.tets) {
        for (int i = 0; i < 4; ++i) {
            std::array<int, 3> f;
            for (int j = 0, k = 0; j < 4; ++j)
                if (j != i) f[k++] = t[j];
            std::sort(f.begin(), f.end());
            FaceUse& u = faceUse[f];
            ++u.count;
            u.opposite = t[i];
        }
    }
    std::vector<std::array<int, 3>> btris;
    std::vector<Vec3d> bnormals;
    for (const auto& [f, u] : faceUse) {
        if (u.count > 2)
            throw std::logic_error("case tables: cell '" + def.name + "' is not a complex");
        if (u.count != 1) continue;
        Vec3d nrm = (A.pos[f[1]] - A.pos[f[0]]).cross(A.pos[f[2]] - A.pos[f[0]]);
        if (nrm.dot(A.pos[u.opposite] - A.pos[f[0]]) > 0.0) nrm = -nrm;
        btris.push_back(f);
        bnormals.push_back(nrm.unit());
    }
    const int ne = int(A.edges.size());
    std::vector<std::vector<int>> edgeTris(ne);
    for (int t = 0; t < int(btris.size()); ++t) {
        for (int i = 0; i < 3; ++i)
            for (int j = i + 1; j < 3; ++j)
                edgeTris[A.edgeId(btris[t][i], btris[t][j])].push_back(t);
    }
    std::vector<int> parent(btris.size());
    std::iota(parent.begin(), parent.end(), 0);
    A.kinds.resize(ne);
    for (int e = 0; e < ne; ++e) {
        if (edgeTris[e].empty()) {
            A.kinds[e] = EdgeKind::Interior;
        } else if (edgeTris[e].size() == 2) {
            const int t0 = edgeTris[e][0], t1 = edgeTris[e][1];
            const bool flat = (bnormals[t0] - bnormals[t1]).length() < 1e-9;
            A.kinds[e] = flat ? EdgeKind::FaceDiagonal : EdgeKind::Cell;
            if (flat) parent[findRoot(parent, t0)] = findRoot(parent, t1);
        } else {
            throw std::logic_error("case tables: cell '" + def.name + "' has an open boundary");
        }
    }
    std::map<int, int> faceOfRoot;
    std::vector<int> triFace(btris.size());
    for (int t = 0; t < int(btris.size()); ++t) {
        const int r = findRoot(parent, t);
        auto it = faceOfRoot.find(r);
        if (it == faceOfRoot.end()) {
            it = faceOfRoot.emplace(r, int(A.faceNormals.size())).first;
            A.faceNormals.push_back(bnormals[t]);
        }
        triFace[t] = it->second;
    }
    A.edgeFaces.resize(ne);
    for (int e = 0; e < ne; ++e) {
        for (int t : edgeTris[e]) {
            const int f = triFace[t];
            if (std::find(A.edgeFaces[e].begin(), A.edgeFaces[e].end(), f) == A.edgeFaces[e].end())
                A.edgeFaces[e].push_back(f);
        }
    }
    A.tableIndex.assign(ne, -1);
    for (int pass = 0; pass < 2; ++pass) {
        for (int e = 0; e < ne; ++e) {
            const bool take = pass == 0 ? A.kinds[e] == EdgeKind::Cell
                                        : (A.kinds[e] == EdgeKind::Interior && interiorPoints);
            if (!take) continue;
            A.tableIndex[e] = int(A.tableEdges.size());
            A.tableEdges.push_back(e);
        }
    }
    if (interiorConstrain) {
        for (int e = 0; e < ne; ++e)
            if (A.kinds[e] == EdgeKind::Interior) A.constraintEdges.push_back(e);
    }
    return A;
}

// ------------------------------------------------------------ Marching Tetrahedra surface

struct Component {
    std::vector<int> polygons;
    std::vector<std::vector<int>> loops; ///< edge ids, in the surface's boundary orientation
    std::vector<int> points;             ///< sorted edge ids of every point of the component
    int euler = 0;
};

/// Marching Tetrahedra in every tetrahedron of the cell: one polygon (triangle or quad) per
/// straddling tetrahedron, its points given by edge id, wound so that the normal points towards
/// the above side (decided on midpoints, which fixes the winding for every value set).
std::vector<std::vector<int>> mtPolygons(const CellAnalysis& A, std::uint32_t bits)
{
    std::vector<std::vector<int>> polys;
    auto mid = [&](int e) { return 0.5 * (A.pos[A.edges[e][0]] + A.pos[A.edges[e][1]]); };
    for (const auto& t : A.tets) {
        int below[4], above[4], nb = 0, na = 0;
        for (int v : t) {
            if (bits >> v & 1u)
                below[nb++] = v;
            else
                above[na++] = v;
        }
        if (nb == 0 || na == 0) continue;
        std::vector<int> p;
        if (nb == 1 || na == 1) {
            const bool loneBelow = nb == 1;
            const int lone = loneBelow ? below[0] : above[0];
            const int* others = loneBelow ? above : below;
            p = {A.edgeId(lone, others[0]), A.edgeId(lone, others[1]), A.edgeId(lone, others[2])};
            const Vec3d m0 = mid(p[0]);
            const double d = (mid(p[1]) - m0).cross(mid(p[2]) - m0).dot(A.pos[lone] - m0);
            if ((d < 0.0) != loneBelow) std::swap(p[1], p[2]);
        } else {
            const int v = below[0], w = below[1], x = above[0], y = above[1];
            p = {A.edgeId(v, x), A.edgeId(v, y), A.edgeId(w, y), A.edgeId(w, x)};
            Vec3d nrm(0.0);
            for (int i = 0; i < 4; ++i) nrm += mid(p[i]).cross(mid(p[(i + 1) % 4]));
            const Vec3d up = 0.5 * (A.pos[x] + A.pos[y]) - 0.5 * (A.pos[v] + A.pos[w]);
            if (nrm.dot(up) < 0.0) std::reverse(p.begin(), p.end());
        }
        polys.push_back(p);
    }
    return polys;
}

/// Components of the polygon surface, with Euler characteristic and oriented boundary loops.
std::vector<Component> components(const std::vector<std::vector<int>>& polys)
{
    struct SegUse {
        int poly;
        int from, to;
    };
    std::map<std::pair<int, int>, std::vector<SegUse>> segs;
    for (int p = 0; p < int(polys.size()); ++p) {
        const auto& P = polys[p];
        for (size_t i = 0; i < P.size(); ++i) {
            const int a = P[i], b = P[(i + 1) % P.size()];
            segs[{std::min(a, b), std::max(a, b)}].push_back({p, a, b});
        }
    }
    std::vector<int> parent(polys.size());
    std::iota(parent.begin(), parent.end(), 0);
    for (const auto& [key, uses] : segs) {
        if (uses.size() > 2)
            throw std::logic_error("case tables: non-manifold tetrahedral surface");
        if (uses.size() == 2) {
            if (uses[0].from != uses[1].to)
                throw std::logic_error("case tables: inconsistently wound tetrahedral surface");
            parent[findRoot(parent, uses[0].poly)] = findRoot(parent, uses[1].poly);
        }
    }
    std::map<int, int> compOfRoot;
    std::vector<Component> comps;
    std::vector<int> polyComp(polys.size());
    for (int p = 0; p < int(polys.size()); ++p) {
        const int r = findRoot(parent, p);
        auto it = compOfRoot.find(r);
        if (it == compOfRoot.end()) {
            it = compOfRoot.emplace(r, int(comps.size())).first;
            comps.emplace_back();
        }
        polyComp[p] = it->second;
        comps[it->second].polygons.push_back(p);
    }
    std::vector<std::map<int, int>> next(comps.size());
    std::vector<int> edgeCount(comps.size(), 0);
    for (const auto& [key, uses] : segs) {
        const int c = polyComp[uses[0].poly];
        ++edgeCount[c];
        if (uses.size() == 1) next[c][uses[0].from] = uses[0].to;
    }
    for (int c = 0; c < int(comps.size()); ++c) {
        Component& C = comps[c];
        for (int p : C.polygons) C.points.insert(C.points.end(), polys[p].begin(), polys[p].end());
        std::sort(C.points.begin(), C.points.end());
        C.points.erase(std::unique(C.points.begin(), C.points.end()), C.points.end());
        C.euler = int(C.points.size()) - edgeCount[c] + int(C.polygons.size());
        std::map<int, int>& nx = next[c];
        while (!nx.empty()) {
            std::vector<int> loop;
            int cur = nx.begin()->first;
            while (true) {
                auto it = nx.find(cur);
                if (it == nx.end()) break;
                loop.push_back(cur);
                cur = it->second;
                nx.erase(it);
            }
            if (cur != loop.front()) throw std::logic_error("case tables: open boundary loop");
            C.loops.push_back(loop);
        }
    }
    return comps;
}

// --------------------------------------------------------------- triangulation searches

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// Minimum-cost triangulation of the polygon 0..n-1 (its sides always allowed), with chordOk(i,k)
/// and triangle cost cost(i,j,k) (infinite = forbidden). Triangles come out as (i,j,k), i<j<k,
/// which keeps the polygon's orientation. Returns false when every triangulation is forbidden.
template<typename ChordOk, typename Cost>
bool triangulatePolygon(int n, ChordOk chordOk, Cost cost, std::vector<std::array<int, 3>>& out)
{
    std::vector<double> best(n * n, kInfinity);
    std::vector<int> split(n * n, -1);
    std::vector<double> tri(n * n * n, std::numeric_limits<double>::quiet_NaN());
    auto triCost = [&](int i, int j, int k) {
        double& c = tri[(i * n + j) * n + k];
        if (std::isnan(c)) c = cost(i, j, k);
        return c;
    };
    for (int i = 0; i + 1 < n; ++i) best[i * n + i + 1] = 0.0;
    for (int len = 2; len < n; ++len) {
        for (int i = 0; i + len < n; ++i) {
            const int k = i + len;
            if (!(i == 0 && k == n - 1) && !chordOk(i, k)) continue;
            for (int j = i + 1; j < k; ++j) {
                const double a = best[i * n + j], b = best[j * n + k];
                if (a == kInfinity || b == kInfinity) continue;
                const double c = a + b + triCost(i, j, k);
                if (c < best[i * n + k]) {
                    best[i * n + k] = c;
                    split[i * n + k] = j;
                }
            }
        }
    }
    if (best[n - 1] == kInfinity) return false;
    out.clear();
    std::vector<std::pair<int, int>> stack = {{0, n - 1}};
    while (!stack.empty()) {
        const auto [i, k] = stack.back();
        stack.pop_back();
        if (k - i < 2) continue;
        const int j = split[i * n + k];
        out.push_back({i, j, k});
        stack.push_back({i, j});
        stack.push_back({j, k});
    }
    return true;
}

/// Minimum-cost band between loops a (n1 points) and b (n2 points), both in the boundary
/// orientation of the annulus they bound: walking forwards along a means walking backwards
/// along b. Triangles reference points as (loop, index) packed as loop*64 + index.
template<typename ChordOk, typename Cost>
bool triangulateBand(
    int n1, int n2, ChordOk chordOk, Cost cost, std::vector<std::array<int, 3>>& out)
{
    const auto A = [](int i) { return i; };
    const auto B = [](int j) { return 64 + j; };
    double bestTotal = kInfinity;
    std::vector<std::array<int, 3>> bestTris;
    const int W = n2 + 1;
    for (int j0 = 0; j0 < n2; ++j0) {
        // state (i, d): i steps along a, d steps back along b; chord a_i — b_(j0-d).
        auto bIdx = [&](int d) { return ((j0 - d) % n2 + n2) % n2; };
        std::vector<double> best((n1 + 1) * W, kInfinity);
        std::vector<char> from((n1 + 1) * W, 0);
        if (!chordOk(0, bIdx(0))) continue;
        best[0] = 0.0;
        for (int i = 0; i <= n1; ++i) {
            for (int d = 0; d <= n2; ++d) {
                const double c0 = best[i * W + d];
                if (c0 == kInfinity) continue;
                if (i < n1 && chordOk((i + 1) % n1, bIdx(d))) {
                    const double c = c0 + cost(A(i % n1), A((i + 1) % n1), B(bIdx(d)));
                    if (c < best[(i + 1) * W + d]) {
                        best[(i + 1) * W + d] = c;
                        from[(i + 1) * W + d] = 1;
                    }
                }
                if (d < n2 && chordOk(i % n1, bIdx(d + 1))) {
                    const double c = c0 + cost(B(bIdx(d + 1)), B(bIdx(d)), A(i % n1));
                    if (c < best[i * W + d + 1]) {
                        best[i * W + d + 1] = c;
                        from[i * W + d + 1] = 2;
                    }
                }
            }
        }
        const double total = best[n1 * W + n2];
        if (!(total < bestTotal)) continue;
        bestTotal = total;
        bestTris.clear();
        int i = n1, d = n2;
        while (i > 0 || d > 0) {
            if (from[i * W + d] == 1) {
                bestTris.push_back({A((i - 1) % n1), A(i % n1), B(bIdx(d))});
                --i;
            } else {
                bestTris.push_back({B(bIdx(d)), B(bIdx(d - 1)), A(i % n1)});
                --d;
            }
        }
        std::reverse(bestTris.begin(), bestTris.end());
    }
    if (bestTotal == kInfinity) return false;
    out = bestTris;
    return true;
}

// ------------------------------------------------------------------ grouped-cell generator

/// Geometry of one sign case: the crossing point of every straddling edge for every value set.
struct CaseGeometry {
    int sets = 0;
    int edgeCount = 0;
    std::vector<Vec3d> points; ///< sets × edgeCount
    std::vector<std::uint8_t> crossed;
    const Vec3d& at(int s, int e) const { return points[s * edgeCount + e]; }
};

CaseGeometry caseGeometry(const std::vector<Vec3d>& pos,
    const std::vector<std::array<int, 2>>& edges, std::uint32_t bits,
    const std::vector<std::vector<double>>& magnitudes)
{
    CaseGeometry g;
    g.sets = int(magnitudes.size());
    g.edgeCount = int(edges.size());
    g.points.resize(g.sets * g.edgeCount);
    g.crossed.resize(g.edgeCount);
    for (int e = 0; e < g.edgeCount; ++e) {
        const int u = edges[e][0], w = edges[e][1];
        g.crossed[e] = ((bits >> u) ^ (bits >> w)) & 1u;
        if (!g.crossed[e]) continue;
        for (int s = 0; s < g.sets; ++s) {
            const double nu = u < int(magnitudes[s].size()) ? magnitudes[s][u] : 1.0;
            const double nw = w < int(magnitudes[s].size()) ? magnitudes[s][w] : 1.0;
            const double fu = (bits >> u & 1u) ? -nu : nu, fw = (bits >> w & 1u) ? -nw : nw;
            const double t = fu / (fu - fw);
            g.points[s * g.edgeCount + e] = pos[u] + t * (pos[w] - pos[u]);
        }
    }
    return g;
}

// Cost weights: a crossing of an interior edge beyond the one the component must make, and a
// triangle facing the below side on some value set, are each worth far more than area.
constexpr double kCrossingPenalty = 1000.0;
constexpr double kFlipPenalty = 50.0;

/// Scores triangles of one component against the case's geometry.
struct TriangleScorer {
    const CellAnalysis& A;
    const CaseGeometry& G;
    std::uint32_t bits;
    std::vector<std::uint8_t> allowed; ///< per constraint edge: the component may cross it

    double operator()(int e0, int e1, int e2) const
    {
        double cost = 0.0;
        const int pts[3] = {e0, e1, e2};
        for (int s = 0; s < G.sets; ++s) {
            const Vec3d& a = G.at(s, e0);
            const Vec3d& b = G.at(s, e1);
            const Vec3d& c = G.at(s, e2);
            const Vec3d nrm = (b - a).cross(c - a);
            cost += 0.5 * nrm.length();
            Vec3d up(0.0);
            for (int e : pts) {
                const int u = A.edges[e][0], w = A.edges[e][1];
                up += (bits >> u & 1u) ? A.pos[w] - A.pos[u] : A.pos[u] - A.pos[w];
            }
            if (nrm.dot(up) <= 0.0) cost += kFlipPenalty;
            for (size_t k = 0; k < A.constraintEdges.size(); ++k) {
                const auto& ce = A.edges[A.constraintEdges[k]];
                if (!segmentMeetsTriangle(A.pos[ce[0]], A.pos[ce[1]], a, b, c)) continue;
                if (!allowed[k]) return kInfinity;
                cost += kCrossingPenalty;
            }
        }
        return cost;
    }
};

struct CaseResult {
    std::vector<std::array<int, 3>> triangles; ///< table edge indices
    bool interiorVertex = false;
    bool annulus = false;
};

/// The grouped surface of one case: Marching Tetrahedra, then interior points removed where
/// the topology allows it. Throws when a component can be neither re-triangulated nor kept.
CaseResult groupedCase(const CellAnalysis& A, const std::string& cellName, std::uint32_t bits,
    const std::vector<std::vector<double>>& magnitudes)
{
    CaseResult result;
    const std::vector<std::vector<int>> polys = mtPolygons(A, bits);
    if (polys.empty()) return result;
    const CaseGeometry G = caseGeometry(A.pos, A.edges, bits, magnitudes);
    auto fail = [&](const std::string& why) {
        char buf[64];
        std::snprintf(buf, sizeof buf, " (case %u)", unsigned(bits));
        throw std::logic_error("case tables: cell '" + cellName + "'" + buf + ": " + why);
    };
    for (Component& C : components(polys)) {
        if (C.loops.empty()) {
            // A closed surface around the virtual centre: only where the centre's bit
            // contradicts every real vertex, which its mean value never does.
            bool consistent = false;
            for (int v = 0; v < A.realCount; ++v)
                consistent |= ((bits >> v) & 1u) == ((bits >> A.realCount) & 1u);
            if (consistent || A.bitCount == A.realCount) fail("closed component");
            continue;
        }
        for (auto& loop : C.loops) {
            loop.erase(std::remove_if(loop.begin(), loop.end(),
                           [&](int e) { return A.kinds[e] == EdgeKind::FaceDiagonal; }),
                loop.end());
            for (int e : loop)
                if (A.tableIndex[e] < 0) fail("loop point on an edge that carries no point");
            if (loop.size() < 3) fail("degenerate loop");
        }
        TriangleScorer score{A, G, bits, {}};
        int interiorPoint = -1;
        for (int e : C.points) {
            if (A.kinds[e] == EdgeKind::Interior && A.tableIndex[e] >= 0) interiorPoint = e;
        }
        for (int ce : A.constraintEdges) {
            score.allowed.push_back(
                std::binary_search(C.points.begin(), C.points.end(), ce) ? 1 : 0);
        }
        std::vector<std::array<int, 3>> tris; // edge ids
        bool done = false;
        if (C.loops.size() == 1 && C.euler == 1) {
            const std::vector<int>& L = C.loops[0];
            const int n = int(L.size());
            std::vector<std::array<int, 3>> local;
            done = triangulatePolygon(
                n, [&](int i, int k) { return k == i + 1 || !A.shareFace(L[i], L[k]); },
                [&](int i, int j, int k) { return score(L[i], L[j], L[k]); }, local);
            for (const auto& t : local) tris.push_back({L[t[0]], L[t[1]], L[t[2]]});
        } else if (C.loops.size() == 2 && C.euler == 0) {
            const std::vector<int>& L0 = C.loops[0];
            const std::vector<int>& L1 = C.loops[1];
            auto point = [&](int packed) { return packed < 64 ? L0[packed] : L1[packed - 64]; };
            std::vector<std::array<int, 3>> local;
            done = triangulateBand(
                int(L0.size()), int(L1.size()),
                [&](int i, int j) { return !A.shareFace(L0[i], L1[j]); },
                [&](int p, int q, int r) { return score(point(p), point(q), point(r)); }, local);
            for (const auto& t : local) tris.push_back({point(t[0]), point(t[1]), point(t[2])});
            result.annulus |= done;
        }
        if (!done) {
            // Keep the interior point: a fan around the spine's crossing (MMH case 13).
            if (interiorPoint < 0 || C.loops.size() != 1 || C.euler != 1) {
                char buf[96];
                std::snprintf(buf, sizeof buf,
                    "component with %d loops and Euler characteristic %d "
                    "cannot be meshed on the cell's edges",
                    int(C.loops.size()), C.euler);
                fail(buf);
            }
            const std::vector<int>& L = C.loops[0];
            tris.clear();
            for (size_t i = 0; i < L.size(); ++i)
                tris.push_back({L[i], L[(i + 1) % L.size()], interiorPoint});
            result.interiorVertex = true;
        }
        for (const auto& t : tris) {
            result.triangles.push_back(
                {A.tableIndex[t[0]], A.tableIndex[t[1]], A.tableIndex[t[2]]});
        }
    }
    return result;
}

/// How an octahedral variant decides the virtual centre's side (it only matters in case 3,
/// where it picks 3A or 3B).
enum class CentreRule { Own, Majority, TubeAlways };

std::uint32_t centreBit(CentreRule rule, std::uint32_t bits6)
{
    const int below = __builtin_popcount(bits6);
    // The lone pair of case 3: two opposite vertices on one side, the other four on the other.
    // Opposite pairs of our octahedra: (0,1) spine, (2,4) and (3,5) ring diagonals.
    auto isOppositePair = [](std::uint32_t s) { return s == 0x03u || s == 0x14u || s == 0x28u; };
    bool centreBelow = below >= 4; // majority side; 3:3 goes above (no topological effect)
    if (rule == CentreRule::TubeAlways) {
        if (isOppositePair(bits6)) centreBelow = true;
        if (isOppositePair(~bits6 & 0x3Fu)) centreBelow = false;
    }
    return centreBelow ? (1u << 6) : 0u;
}

CaseTable buildTable(const CellAnalysis& A, int caseBits,
    const std::function<CaseResult(std::uint32_t)>& generate, std::vector<int>& interiorCases,
    std::vector<int>& annulusCases)
{
    CaseTable t;
    for (int e : A.tableEdges)
        t.edges.push_back({std::uint8_t(A.edges[e][0]), std::uint8_t(A.edges[e][1])});
    t.caseOffsets.push_back(0);
    for (int c = 0; c < (1 << caseBits); ++c) {
        const CaseResult r = generate(std::uint32_t(c));
        for (const auto& tri : r.triangles)
            t.triangles.push_back(
                {std::uint8_t(tri[0]), std::uint8_t(tri[1]), std::uint8_t(tri[2])});
        t.caseOffsets.push_back(std::uint32_t(t.triangles.size()));
        if (r.interiorVertex) interiorCases.push_back(c);
        if (r.annulus) annulusCases.push_back(c);
    }
    return t;
}

// ------------------------------------------------------------------------- Marching Cubes

/// Marching Cubes from the face rule: on every face the curve segments follow from the face's
/// four signs (ambiguous face: the two below corners connected, the two above corners never),
/// the segments close into loops on the cube, and every loop is closed by a disc.
CaseTable marchingCubesTable(const CellDefinition& cube)
{
    std::vector<Vec3d> pos;
    for (const Sample& s : cube.vertices) pos.push_back(s.indexPosition());
    std::vector<std::array<int, 2>> edges;
    std::vector<int> edgeMatrix(64, -1);
    for (int a = 0; a < 8; ++a) {
        for (int b = a + 1; b < 8; ++b) {
            if (__builtin_popcount(unsigned(a ^ b)) != 1) continue;
            edgeMatrix[a * 8 + b] = edgeMatrix[b * 8 + a] = int(edges.size());
            edges.push_back({a, b});
        }
    }
    struct CubeFace {
        std::array<int, 4> corners; // cyclic
        Vec3d normal;               // outward
    };
    std::vector<CubeFace> faces;
    std::vector<std::vector<int>> edgeFaces(edges.size());
    for (int a = 0; a < 3; ++a) {
        const int b = (a + 1) % 3, c = (a + 2) % 3;
        for (int side = 0; side < 2; ++side) {
            CubeFace f;
            const int uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
            for (int k = 0; k < 4; ++k)
                f.corners[k] = (side << a) | (uv[k][0] << b) | (uv[k][1] << c);
            f.normal = Vec3d(0.0);
            f.normal[a] = side ? 1.0 : -1.0;
            for (int k = 0; k < 4; ++k)
                edgeFaces[edgeMatrix[f.corners[k] * 8 + f.corners[(k + 1) % 4]]].push_back(
                    int(faces.size()));
            faces.push_back(f);
        }
    }
    auto shareFace = [&](int e0, int e1) {
        for (int f : edgeFaces[e0])
            if (std::find(edgeFaces[e1].begin(), edgeFaces[e1].end(), f) != edgeFaces[e1].end())
                return true;
        return false;
    };
    const std::vector<std::vector<double>> magnitudes = magnitudeSets(8, 0x4D43u);
    CaseTable t;
    for (const auto& e : edges) t.edges.push_back({std::uint8_t(e[0]), std::uint8_t(e[1])});
    t.caseOffsets.push_back(0);
    for (std::uint32_t bits = 0; bits < 256; ++bits) {
        auto below = [&](int v) { return (bits >> v & 1u) != 0; };
        auto mid = [&](int e) { return 0.5 * (pos[edges[e][0]] + pos[edges[e][1]]); };
        std::map<int, int> next;
        for (const CubeFace& f : faces) {
            std::vector<std::pair<int, int>> segs; // indices k of crossed sides (c_k, c_k+1)
            std::vector<int> crossed;
            for (int k = 0; k < 4; ++k)
                if (below(f.corners[k]) != below(f.corners[(k + 1) % 4])) crossed.push_back(k);
            if (crossed.size() == 2) {
                segs.push_back({crossed[0], crossed[1]});
            } else if (crossed.size() == 4) {
                for (int k = 0; k < 4; ++k)
                    if (!below(f.corners[k])) segs.push_back({(k + 3) % 4, k});
            }
            for (auto [i, j] : segs) {
                const int ei = edgeMatrix[f.corners[i] * 8 + f.corners[(i + 1) % 4]];
                const int ej = edgeMatrix[f.corners[j] * 8 + f.corners[(j + 1) % 4]];
                // A corner on the side of the segment where all corners agree.
                int ref = f.corners[(i + 1) % 4];
                bool uniform = true;
                for (int k = (i + 1) % 4; k != (j + 1) % 4; k = (k + 1) % 4)
                    uniform &= below(f.corners[k]) == below(ref);
                if (!uniform) ref = f.corners[(j + 1) % 4];
                const Vec3d X = mid(ei), Y = mid(ej);
                const double side = f.normal.dot((Y - X).cross(pos[ref] - X));
                // Walking X -> Y the above side lies to the left, seen from outside.
                const bool forward = (side > 0.0) == !below(ref);
                next[forward ? ei : ej] = forward ? ej : ei;
            }
        }
        const CaseGeometry G = caseGeometry(pos, edges, bits, magnitudes);
        while (!next.empty()) {
            std::vector<int> L;
            int cur = next.begin()->first;
            while (next.count(cur)) {
                L.push_back(cur);
                const int nx = next[cur];
                next.erase(cur);
                cur = nx;
            }
            if (cur != L.front()) throw std::logic_error("case tables: open Marching Cubes loop");
            auto cost = [&](int i, int j, int k) {
                double c = 0.0;
                for (int s = 0; s < G.sets; ++s) {
                    const Vec3d nrm
                        = (G.at(s, L[j]) - G.at(s, L[i])).cross(G.at(s, L[k]) - G.at(s, L[i]));
                    c += 0.5 * nrm.length();
                    Vec3d up(0.0);
                    for (int e : {L[i], L[j], L[k]}) {
                        const int u = edges[e][0], w = edges[e][1];
                        up += below(u) ? pos[w] - pos[u] : pos[u] - pos[w];
                    }
                    if (nrm.dot(up) <= 0.0) c += kFlipPenalty;
                }
                return c;
            };
            std::vector<std::array<int, 3>> local;
            const int n = int(L.size());
            if (!triangulatePolygon(
                    n, [&](int i, int k) { return k == i + 1 || !shareFace(L[i], L[k]); }, cost,
                    local)) {
                throw std::logic_error("case tables: Marching Cubes loop without triangulation");
            }
            for (const auto& tri : local) {
                t.triangles.push_back(
                    {std::uint8_t(L[tri[0]]), std::uint8_t(L[tri[1]]), std::uint8_t(L[tri[2]])});
            }
        }
        t.caseOffsets.push_back(std::uint32_t(t.triangles.size()));
    }
    return t;
}

// ------------------------------------------------------------------------------ registry

struct GeneratedMethod {
    MethodCells cells;
    TableGenerationInfo info;
};

GeneratedMethod generateMethod(Method m)
{
    const auto start = std::chrono::steady_clock::now();
    GeneratedMethod g;
    g.cells.method = m;
    MethodCells& mc = g.cells;
    auto addGrouped = [&](const CellDefinition& shown, const CellDefinition& decomposed,
                          bool interiorPoints, bool interiorConstrain, CentreRule rule) {
        const CellAnalysis A = analyseCell(decomposed, interiorPoints, interiorConstrain);
        // One seed for every cell: congruent cells then get congruent tables.
        const auto magnitudes = magnitudeSets(A.realCount, 0xBCC0u);
        const int caseBits = int(shown.vertices.size()) + (shown.centreVertex ? 1 : 0);
        std::vector<int> interiorCases, annulusCases;
        auto generate = [&](std::uint32_t c) {
            std::uint32_t bits = c;
            if (decomposed.centreVertex && !shown.centreVertex) bits |= centreBit(rule, c);
            return groupedCase(A, shown.name, bits, magnitudes);
        };
        mc.tables.push_back(buildTable(A, caseBits, generate, interiorCases, annulusCases));
        mc.cells.push_back(shown);
        g.info.interiorVertexCases.push_back(interiorCases);
        g.info.annulusCases.push_back(annulusCases);
    };
    switch (m) {
    case Method::MT:
        mc.cellsPerSample = 6.0;
        for (const CellDefinition& c : tetrahedronCells())
            addGrouped(c, c, false, false, CentreRule::Own);
        break;
    case Method::MO:
    case Method::MO3B:
    case Method::MOAVG: {
        mc.cellsPerSample = 1.5;
        const std::vector<CellDefinition> plain = octahedronCells(false);
        const std::vector<CellDefinition> centred = octahedronCells(true);
        const CentreRule rule = m == Method::MO ? CentreRule::Majority
            : m == Method::MO3B                 ? CentreRule::TubeAlways
                                                : CentreRule::Own;
        for (size_t i = 0; i < plain.size(); ++i)
            addGrouped(m == Method::MOAVG ? centred[i] : plain[i], centred[i], false, false, rule);
        break;
    }
    case Method::MMO:
        mc.cellsPerSample = 1.5;
        for (const CellDefinition& c : octahedronCells(false))
            addGrouped(c, c, false, true, CentreRule::Own);
        break;
    case Method::MMH:
        mc.cellsPerSample = 1.0;
        for (const CellDefinition& c : hexahedronCells())
            addGrouped(c, c, true, true, CentreRule::Own);
        break;
    case Method::MC:
        mc.cellsPerSample = 1.0;
        mc.cells.push_back(cubeCell());
        mc.tables.push_back(marchingCubesTable(mc.cells.back()));
        g.info.interiorVertexCases.emplace_back();
        g.info.annulusCases.emplace_back();
        break;
    }
    g.info.seconds
        = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return g;
}

int methodIndex(Method m) { return int(m); }
constexpr int kMethodCount = 7;

const GeneratedMethod& generated(Method m)
{
    static std::once_flag flags[kMethodCount];
    static std::unique_ptr<GeneratedMethod> methods[kMethodCount];
    const int i = methodIndex(m);
    if (i < 0 || i >= kMethodCount) throw std::invalid_argument("case tables: unknown method");
    std::call_once(
        flags[i], [&] { methods[i] = std::make_unique<GeneratedMethod>(generateMethod(m)); });
    return *methods[i];
}

double paperTrianglesPerCell(Method m)
{
    switch (m) {
    case Method::MT: return 1.43;
    case Method::MO: return 4.00;
    case Method::MMO: return 4.07;
    case Method::MMH: return 3.51;
    case Method::MC: return 2.85;
    default: return 0.0;
    }
}

double paperRatio(Method m)
{
    switch (m) {
    case Method::MT: return 1.32;
    case Method::MO: return 1.46;
    case Method::MMO: return 1.48;
    case Method::MMH: return 0.98;
    case Method::MC: return 1.0;
    default: return 0.0;
    }
}

} // namespace

const MethodCells& methodCells(Method m) { return generated(m).cells; }

const TableGenerationInfo& tableGenerationInfo(Method m) { return generated(m).info; }

TheoreticalCounts theoreticalCounts(Method m)
{
    const MethodCells& mc = methodCells(m);
    const CaseTable& t = mc.tables.front();
    const std::uint32_t realMask = (1u << mc.cells.front().vertices.size()) - 1u;
    TheoreticalCounts out;
    long total = 0;
    for (int c = 0; c < t.caseCount(); ++c) {
        const std::uint32_t real = std::uint32_t(c) & realMask;
        if (real == 0 || real == realMask) continue; // the empty cases (MOAVG: with either centre)
        const int k = t.triangleCount(c);
        if (int(out.histogram.size()) <= k) out.histogram.resize(k + 1, 0);
        ++out.histogram[k];
        ++out.nonEmptyCases;
        total += k;
    }
    out.trianglesPerCell = out.nonEmptyCases ? double(total) / out.nonEmptyCases : 0.0;
    out.paperTrianglesPerCell = paperTrianglesPerCell(m);
    return out;
}

PredictedRatio predictedRatio(Method m)
{
    auto coefficient = [](Method k) {
        const double t = theoreticalCounts(k).trianglesPerCell;
        if (!isBccMethod(k)) return t;
        return t * std::pow(methodCells(k).cellsPerSample * std::sqrt(0.5), 2.0 / 3.0);
    };
    PredictedRatio r;
    r.cellsPerSample = methodCells(m).cellsPerSample;
    r.trianglesPerN23 = coefficient(m);
    r.ratioToMC = r.trianglesPerN23 / coefficient(Method::MC);
    r.paperRatioToMC = paperRatio(m);
    return r;
}

bool cellOffsetBounds(Method m, Lattice lattice, Coord& lo, Coord& hi)
{
    bool any = false;
    for (const CellDefinition& c : methodCells(m).cells) {
        for (const Sample& s : c.vertices) {
            if (s.lattice != lattice) continue;
            if (!any) {
                lo = hi = s.ijk;
                any = true;
            }
            lo.minComponent(s.ijk);
            hi.maxComponent(s.ijk);
        }
    }
    return any;
}

std::string formatTheoryReport()
{
    std::ostringstream os;
    char line[256];
    os << "Section 8 model from bccvdb's generated case tables: every case equally likely, the "
          "two\n"
          "empty cases left out; a BCC volume holds sqrt(1/2) N samples for N Cartesian ones, so\n"
          "triangles ~ t (cells/sample sqrt(1/2))^(2/3) N^(2/3) (MC: t N^(2/3)).\n\n";
    std::snprintf(line, sizeof line, "%-6s %5s %6s %8s %6s %9s %7s %7s %6s %7s\n", "method",
        "cases", "cells/", "tri/cell", "paper", "tri/N^2/3", "ratio", "ratio", "paper", "gen");
    os << line;
    std::snprintf(line, sizeof line, "%-6s %5s %6s %8s %6s %9s %7s %7s %6s %7s\n", "", "", "sample",
        "t", "t", "", "vs MC", "vs 2.85", "ratio", "ms");
    os << line;
    double totalSeconds = 0.0;
    for (Method m : allMethods()) {
        const TheoreticalCounts tc = theoreticalCounts(m);
        const PredictedRatio pr = predictedRatio(m);
        auto orDash = [](double v) {
            char b[32];
            if (v > 0.0)
                std::snprintf(b, sizeof b, "%.2f", v);
            else
                std::snprintf(b, sizeof b, "-");
            return std::string(b);
        };
        totalSeconds += tableGenerationInfo(m).seconds;
        std::snprintf(line, sizeof line, "%-6s %5d %6.2f %8.4f %6s %9.4f %7.4f %7.4f %6s %7.1f\n",
            methodName(m), tc.nonEmptyCases, pr.cellsPerSample, tc.trianglesPerCell,
            orDash(tc.paperTrianglesPerCell).c_str(), pr.trianglesPerN23, pr.ratioToMC,
            pr.trianglesPerN23 / 2.85, orDash(pr.paperRatioToMC).c_str(),
            1000.0 * tableGenerationInfo(m).seconds);
        os << line;
    }
    std::snprintf(line, sizeof line,
        "(\"vs 2.85\": against the paper's MC figure; tables generated "
        "in %.1f ms in all)\n",
        1000.0 * totalSeconds);
    os << line;
    os << "\nTriangles per case (histogram over the non-empty cases, triangles:cases):\n";
    for (Method m : allMethods()) {
        const TheoreticalCounts tc = theoreticalCounts(m);
        os << "  " << methodName(m) << ":";
        for (size_t k = 0; k < tc.histogram.size(); ++k)
            if (tc.histogram[k]) os << " " << k << ":" << tc.histogram[k];
        os << "\n";
    }
    os << "\nCases that keep an interior vertex (first cell of each method):\n";
    for (Method m : allMethods()) {
        const TableGenerationInfo& info = tableGenerationInfo(m);
        const std::vector<int>& cases = info.interiorVertexCases.front();
        os << "  " << methodName(m) << ": " << cases.size();
        if (!cases.empty()) {
            os << " (";
            for (size_t i = 0; i < cases.size(); ++i) os << (i ? " " : "") << cases[i];
            os << ")";
        }
        os << "\n";
    }
    // The notes quote figures computed from the tables, not typed in.
    const TheoreticalCounts mmh = theoreticalCounts(Method::MMH);
    const int mmhTotal = int(std::lround(mmh.trianglesPerCell * mmh.nonEmptyCases));
    const int fans = int(tableGenerationInfo(Method::MMH).interiorVertexCases.front().size());
    const TheoreticalCounts mc = theoreticalCounts(Method::MC);
    os << "\nPaper, for comparison: MT 20/14 = 1.43, MO 248/62 = 4.00, MMO 4.07, MMH 3.51, "
          "MC 2.85.\n";
    std::snprintf(line, sizeof line,
        "MMO: both case-3B instances (spine ends alone) add 4 triangles: (248 + 8)/62 = %.4f.\n",
        theoreticalCounts(Method::MMO).trianglesPerCell);
    os << line;
    std::snprintf(line, sizeof line,
        "MMH: %d/%d = %.4f. Closing every disc as a polygon would give %d/%d = %.4f, but in\n",
        mmhTotal, mmh.nonEmptyCases, mmh.trianglesPerCell, mmhTotal - 2 * fans, mmh.nonEmptyCases,
        double(mmhTotal - 2 * fans) / mmh.nonEmptyCases);
    os << line;
    std::snprintf(line, sizeof line,
        "  %d cases every polygon needs a chord along an ambiguous face, which would touch that\n"
        "  face's diagonal; those keep the spine point (a fan of n triangles instead of n - 2):\n",
        fans);
    os << line;
    os << "  case 13 and its complement, and the cases where a spine end and two of its three\n"
          "  face-diagonal neighbours are alone on their side.\n";
    std::snprintf(line, sizeof line,
        "MC (crack-free face rule, every loop a disc): %d/%d = %.4f, Lorensen's total.\n",
        int(std::lround(mc.trianglesPerCell * mc.nonEmptyCases)), mc.nonEmptyCases,
        mc.trianglesPerCell);
    os << line;
    return os.str();
}

} // namespace bccvdb

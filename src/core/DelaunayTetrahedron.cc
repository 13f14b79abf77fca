// DelaunayTetrahedron.cc: point location in the BCC lattice's Delaunay mesh.
#include <bccvdb/core/DelaunayTetrahedron.h>

#include <cmath>
#include <utility>

namespace bccvdb {

DelaunayTetrahedron containingTetrahedron(const openvdb::Vec3d& x)
{
    // In the primary cube c + [0,1)³ with centre s = secondary c, take g = x − c − ½; a is the
    // axis of largest |g| (the pyramid on the face g_a = ±½ with apex s), b the next (the edge of
    // that face); the tetrahedron is {s, s + σ_a e_a, P0, P0 + e_c} with P0 the face corner on
    // the b side at g_c = −½. The weights solve g = λ1 σ_a e_a + λ2 (P0 − s) + λ3 (P0 + e_c − s).
    const openvdb::Coord c(int(std::floor(x.x())), int(std::floor(x.y())), int(std::floor(x.z())));
    const openvdb::Vec3d g = x - c.asVec3d() - openvdb::Vec3d(0.5);
    const openvdb::Vec3d ag(std::abs(g.x()), std::abs(g.y()), std::abs(g.z()));
    int a = 0;
    if (ag[1] > ag[a]) a = 1;
    if (ag[2] > ag[a]) a = 2;
    int b = (a + 1) % 3, cc = (a + 2) % 3;
    if (ag[cc] > ag[b]) std::swap(b, cc);
    const int sa = g[a] >= 0.0 ? 1 : 0, sb = g[b] >= 0.0 ? 1 : 0;
    openvdb::Coord s1 = c;
    s1[a] += sa ? 1 : -1;
    openvdb::Coord p0 = c;
    p0[a] += sa;
    p0[b] += sb;
    openvdb::Coord p1 = p0;
    p1[cc] += 1;
    DelaunayTetrahedron t;
    t.vertices = {Sample{Lattice::Secondary, c}, Sample{Lattice::Secondary, s1}, Sample{Lattice::Primary, p0},
        Sample{Lattice::Primary, p1}};
    t.weights = {1.0 - ag[a] - ag[b], ag[a] - ag[b], ag[b] - g[cc], ag[b] + g[cc]};
    return t;
}

} // namespace bccvdb

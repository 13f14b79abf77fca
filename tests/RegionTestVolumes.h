// RegionTestVolumes.h: volumes on which the weld has work in some places and not in others, for
// the tests of the streamed merge (TestRegionStream.cc) and of mesh stretches
// (TestRegionColumns.cc): where a mesh can be cut depends on where the weld works.
#pragma once

#include <bccvdb/core/Synthetic.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

namespace bccvdb {
namespace testutil {

/// A level-set sphere whose samples miss the surface, but for a few samples set exactly to the
/// isovalue in three clusters along x: the weld has work there and nowhere else.
inline BccFloatGrid sphereWithDimples(double radius)
{
    BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(radius, openvdb::Vec3d(0.0), 1.0, 3.0);
    const int r = int(radius);
    for (int x : {-r + 8, 0, r - 8}) {
        const int y = int(std::floor(std::sqrt(std::max(0.0, radius * radius - double(x) * x))));
        for (int dz = -1; dz <= 1; ++dz) {
            g.setValue(Lattice::Primary, openvdb::Coord(x, y, dz), 0.0f);
            g.setValue(Lattice::Secondary, openvdb::Coord(x, y - 1, dz), 0.0f);
        }
    }
    return g;
}

/// Random values along a long box, quantised to multiples of 0.5 (so a fifth of them lie at the
/// isovalue 0, with saddles there) only in the x-ranges of @a quantised.
inline BccFloatGrid longRandomField(unsigned seed, int length, const std::vector<std::pair<int, int>>& quantised)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
    std::uniform_int_distribution<int> level(-2, 2);
    BccFloatGrid g(1.0, openvdb::Vec3d(0.0), 1.0f);
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        for (int i = 0; i < length; ++i)
            for (int j = 0; j < 7; ++j)
                for (int k = 0; k < 6; ++k) {
                    bool q = false;
                    for (const auto& r : quantised) q = q || (i >= r.first && i < r.second);
                    g.setValue(l, openvdb::Coord(i - 40, j, k), q ? 0.5f * float(level(rng)) : uni(rng));
                }
    }
    return g;
}

} // namespace testutil
} // namespace bccvdb

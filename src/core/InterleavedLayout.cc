// InterleavedLayout.cc: dense arrays (Eq. 7 interleaved and Cartesian) to sparse grids and back.
#include <bccvdb/core/InterleavedLayout.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

namespace bccvdb {

namespace {

using openvdb::Coord;
using openvdb::CoordBBox;
using FloatLeaf = openvdb::FloatTree::LeafNodeType;

void checkDims(int nx, int ny, int nz, const char* what)
{
    if (nx <= 0 || ny <= 0 || nz <= 0) {
        OPENVDB_THROW(openvdb::ValueError,
            what << " dimensions must be positive, got " << nx << "x" << ny << "x" << nz);
    }
    const double count = double(nx) * double(ny) * double(nz);
    if (count > double(std::numeric_limits<std::ptrdiff_t>::max() / sizeof(float))) {
        OPENVDB_THROW(openvdb::ValueError,
            what << " dimensions " << nx << "x" << ny << "x" << nz << " are too large to address");
    }
}

void checkSpacing(double spacing, const char* what)
{
    if (!(spacing > 0.0) || !std::isfinite(spacing)) {
        OPENVDB_THROW(openvdb::ValueError, what << " must be positive and finite, got " << spacing);
    }
}

/// Voxel `start + (x, y, k)` of @a tree takes `data[x + nx·(y + ny·(first + step·k))]` for
/// x < nx, y < ny, k < planes, and becomes active. Leaves are built in parallel and then linked
/// into the tree one by one (the tree's topology is not thread-safe to grow).
void fillPlanes(openvdb::FloatTree& tree, const float* data, int nx, int ny, int planes,
    size_t first, size_t step, const Coord& start)
{
    if (planes <= 0) return;
    const CoordBBox box(start, start + Coord(nx - 1, ny - 1, planes - 1));
    const Coord lo = box.min() & ~int(FloatLeaf::DIM - 1);
    const Coord hi = box.max() & ~int(FloatLeaf::DIM - 1);
    const int dim = int(FloatLeaf::DIM);
    const size_t cx = size_t((hi.x() - lo.x()) / dim + 1);
    const size_t cy = size_t((hi.y() - lo.y()) / dim + 1);
    const size_t cz = size_t((hi.z() - lo.z()) / dim + 1);
    std::vector<std::unique_ptr<FloatLeaf>> leaves(cx * cy * cz);
    const float background = tree.background();

    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, leaves.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t n = r.begin(); n != r.end(); ++n) {
                const Coord origin = lo + Coord(int(n % cx) * dim, int((n / cx) % cy) * dim,
                                              int(n / (cx * cy)) * dim);
                auto leaf = std::make_unique<FloatLeaf>(origin, background, false);
                const Coord a = Coord::maxComponent(origin, box.min());
                const Coord b = Coord::minComponent(origin + Coord(dim - 1), box.max());
                for (int z = a.z(); z <= b.z(); ++z) {
                    const size_t plane = first + step * size_t(z - start.z());
                    for (int y = a.y(); y <= b.y(); ++y) {
                        const float* row =
                            data + size_t(nx) * (size_t(y - start.y()) + size_t(ny) * plane);
                        for (int x = a.x(); x <= b.x(); ++x) {
                            leaf->setValueOn(
                                FloatLeaf::coordToOffset(Coord(x, y, z)), row[x - start.x()]);
                        }
                    }
                }
                leaves[n] = std::move(leaf);
            }
        });
    for (auto& leaf : leaves)
        tree.addLeaf(leaf.release());
}

openvdb::math::Transform::Ptr linearTransform(double voxelSize, const openvdb::Vec3d& origin)
{
    auto xform = openvdb::math::Transform::createLinearTransform(voxelSize);
    xform->postTranslate(origin);
    return xform;
}

} // namespace

CoordBBox InterleavedExtent::indexBox(Lattice l) const
{
    const int planes = l == Lattice::Primary ? primaryPlanes() : secondaryPlanes();
    if (empty() || planes <= 0) return CoordBBox();
    return CoordBBox(start, start + Coord(nx - 1, ny - 1, planes - 1));
}

InterleavedExtent interleavedExtent(const BccFloatGrid& grid)
{
    const CoordBBox p = grid.activeIndexBBox(Lattice::Primary);
    const CoordBBox s = grid.activeIndexBBox(Lattice::Secondary);
    InterleavedExtent e;
    if (p.empty() && s.empty()) return e;
    CoordBBox both;
    if (!p.empty()) both.expand(p);
    if (!s.empty()) both.expand(s);
    e.start = both.min();
    e.nx = both.max().x() - both.min().x() + 1;
    e.ny = both.max().y() - both.min().y() + 1;
    // Primary k sits in plane 2(k − start.z), secondary k in plane 2(k − start.z) + 1.
    const int zp = p.empty() ? 0 : 2 * (p.max().z() - e.start.z()) + 1;
    const int zs = s.empty() ? 0 : 2 * (s.max().z() - e.start.z()) + 2;
    e.nz = std::max(zp, zs);
    return e;
}

BccFloatGrid interleavedToBcc(const float* data, int nx, int ny, int nz, double spacing,
    const openvdb::Vec3d& origin, float background)
{
    checkDims(nx, ny, nz, "interleaved BCC array");
    checkSpacing(spacing, "BCC lattice spacing");
    if (!data) OPENVDB_THROW(openvdb::ValueError, "interleaved BCC array: no data (null pointer)");
    BccFloatGrid grid(spacing, origin, background);
    InterleavedExtent e;
    e.nx = nx;
    e.ny = ny;
    e.nz = nz;
    fillPlanes(grid.primary().tree(), data, nx, ny, e.primaryPlanes(), 0, 2, e.start);
    fillPlanes(grid.secondary().tree(), data, nx, ny, e.secondaryPlanes(), 1, 2, e.start);
    return grid;
}

std::vector<float> bccToInterleaved(const BccFloatGrid& grid, const InterleavedExtent& extent)
{
    if (extent.empty()) {
        OPENVDB_THROW(openvdb::ValueError, "cannot lay out a BCC volume in an empty extent ("
                                               << extent.nx << "x" << extent.ny << "x" << extent.nz
                                               << ")");
    }
    checkDims(extent.nx, extent.ny, extent.nz, "interleaved BCC array");
    std::vector<float> out(extent.size());
    tbb::parallel_for(tbb::blocked_range<int>(0, extent.nz), [&](const tbb::blocked_range<int>& r) {
        auto pacc = grid.primary().getConstAccessor();
        auto sacc = grid.secondary().getConstAccessor();
        for (int z = r.begin(); z != r.end(); ++z) {
            auto& acc = (z & 1) ? sacc : pacc;
            float* dst = out.data() + extent.offset(0, 0, z);
            for (int y = 0; y < extent.ny; ++y) {
                for (int x = 0; x < extent.nx; ++x) {
                    *dst++ = acc.getValue(extent.start + Coord(x, y, z >> 1));
                }
            }
        }
    });
    return out;
}

openvdb::FloatGrid::Ptr denseToGrid(const float* data, int nx, int ny, int nz, double voxelSize,
    const openvdb::Vec3d& origin, float background)
{
    checkDims(nx, ny, nz, "dense array");
    checkSpacing(voxelSize, "voxel size");
    if (!data) OPENVDB_THROW(openvdb::ValueError, "dense array: no data (null pointer)");
    auto grid = openvdb::FloatGrid::create(background);
    grid->setTransform(linearTransform(voxelSize, origin));
    fillPlanes(grid->tree(), data, nx, ny, nz, 0, 1, Coord(0));
    return grid;
}

std::vector<float> gridToDense(const openvdb::FloatGrid& grid, const CoordBBox& box)
{
    if (box.empty()) OPENVDB_THROW(openvdb::ValueError, "cannot copy an empty box " << box);
    const Coord d = box.dim();
    checkDims(d.x(), d.y(), d.z(), "dense array");
    std::vector<float> out(size_t(d.x()) * size_t(d.y()) * size_t(d.z()));
    tbb::parallel_for(tbb::blocked_range<int>(0, d.z()), [&](const tbb::blocked_range<int>& r) {
        auto acc = grid.getConstAccessor();
        for (int z = r.begin(); z != r.end(); ++z) {
            float* dst = out.data() + size_t(d.x()) * size_t(d.y()) * size_t(z);
            for (int y = 0; y < d.y(); ++y) {
                for (int x = 0; x < d.x(); ++x) {
                    *dst++ = acc.getValue(box.min() + Coord(x, y, z));
                }
            }
        }
    });
    return out;
}

} // namespace bccvdb

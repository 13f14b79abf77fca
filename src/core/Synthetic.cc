// Synthetic.cc: Marschner–Lobb and sphere level sets on Cartesian and BCC lattices. The only
// bccvdb source that includes OpenVDB's level-set tools headers.
#include <bccvdb/core/Synthetic.h>

#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/core/TreeMemory.h>

#include <tbb/task_arena.h>

#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace bccvdb {

namespace {

using U64 = std::uint64_t;
using openvdb::Vec3d;
constexpr U64 kMax = kUnboundedBytes;
constexpr double kPi = 3.14159265358979323846;
U64 fromDouble(double v)
{
    return v >= 1.8e19 ? kMax : (v > 0.0 ? U64(std::ceil(v)) : 0);
}
using NodeCounts = TreeNodeCounts;

std::int64_t floorDiv(std::int64_t a, std::int64_t b) // b > 0
{
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// ----- sphere bands

/// @brief Aligned boxes [b·B, b·B + B − 1]³ (index space) that meet the open shell
/// r − w < |p − c| < r + w: a superset of the blocks holding an active sample of a narrow band
/// of half-width w. Exact per column of blocks for up to 4M columns; past that a volume bound
/// (every such block lies in the shell widened by its diagonal).
U64 shellBlocks(const Vec3d& c, double r, double w, int B)
{
    const double ro = r + w, ri = r - w;
    const double lo[3] = {std::floor(c.x() - ro), std::floor(c.y() - ro), std::floor(c.z() - ro)};
    const double hi[3] = {std::ceil(c.x() + ro), std::ceil(c.y() + ro), std::ceil(c.z() + ro)};
    const double span = (hi[0] - lo[0]) / B + 2.0;
    if (span * span > double(1 << 22)) {
        const double d = std::sqrt(3.0) * B;
        const double inner = std::max(0.0, ri - d);
        const double v = 4.0 / 3.0 * kPi * (std::pow(ro + d, 3) - std::pow(inner, 3));
        return fromDouble(v / (double(B) * B * B));
    }
    // Distances of the voxel range [b·B, b·B + B − 1] from t along one axis: nearest, farthest.
    auto near = [B](std::int64_t b, double t) {
        return std::max({0.0, double(b * B) - t, t - double(b * B + B - 1)});
    };
    auto far = [B](std::int64_t b, double t) {
        return std::max(std::abs(double(b * B) - t), std::abs(double(b * B + B - 1) - t));
    };
    // Rounding goes towards more blocks, by more than the float arithmetic of OpenVDB's sphere.
    const double eps = 1e-6 * (ro + 1.0);
    U64 total = 0;
    for (std::int64_t bx = floorDiv(std::int64_t(lo[0]), B); bx <= floorDiv(std::int64_t(hi[0]), B);
         ++bx) {
        for (std::int64_t by = floorDiv(std::int64_t(lo[1]), B);
             by <= floorDiv(std::int64_t(hi[1]), B); ++by) {
            const double qNear =
                near(bx, c.x()) * near(bx, c.x()) + near(by, c.y()) * near(by, c.y());
            const double qFar = far(bx, c.x()) * far(bx, c.x()) + far(by, c.y()) * far(by, c.y());
            if (qNear >= ro * ro + eps) continue;
            // z blocks whose nearest point lies within the outer sphere...
            const double hz = std::sqrt(std::max(0.0, ro * ro - qNear)) + eps;
            const std::int64_t z0 = std::int64_t(std::floor((c.z() - hz - B + 1) / B)) + 1;
            const std::int64_t z1 = std::int64_t(std::ceil((c.z() + hz) / B)) - 1;
            if (z1 < z0) continue;
            U64 n = U64(z1 - z0 + 1);
            // ...less those whose farthest point lies within the inner one.
            if (ri > 0.0 && qFar < ri * ri) {
                const double hi2 = std::sqrt(ri * ri - qFar) - eps;
                const std::int64_t i0 = std::int64_t(std::ceil((c.z() - hi2) / B));
                const std::int64_t i1 = std::int64_t(std::floor((c.z() + hi2 - B + 1) / B));
                if (i1 >= i0) n -= std::min<U64>(n, U64(i1 - i0 + 1));
            }
            total = saturatingAdd(total, n);
        }
    }
    return total;
}

NodeCounts shellNodes(const Vec3d& c, double r, double w)
{
    return {shellBlocks(c, r, w, 8), shellBlocks(c, r, w, 128), shellBlocks(c, r, w, 4096)};
}

bool sphereArgumentsValid(double radius, double spacing, double halfWidth)
{
    return radius > 0.0 && spacing > 0.0 && halfWidth > 0.0 && std::isfinite(radius) &&
           std::isfinite(spacing) && std::isfinite(halfWidth);
}

U64 workerThreads()
{
    return U64(std::max(1, tbb::this_task_arena::max_concurrency()));
}

} // namespace

std::uint64_t estimateCartesianLevelSetSphereBytes(
    double radius, const openvdb::Vec3d& center, double voxelSize, double halfWidth)
{
    if (!sphereArgumentsValid(radius, voxelSize, halfWidth)) return 0;
    const double r = radius / voxelSize;
    if (r > 1e12) return kMax;
    const NodeCounts band = shellNodes(center / voxelSize, r, halfWidth);
    // Each thread fills a tree of its own over chunks of 65 to 128 voxels in x (the grain of
    // OpenVDB's parallel_for), which the merge then steals from: a leaf lies in one chunk or
    // straddles two (at most one leaf layer in eight holds a chunk's edge, and a shell has about
    // as many leaves in each layer), a lower node (128 wide) meets at most three chunks, and each
    // tree may hold every upper node.
    const U64 chunks = fromDouble((2.0 * (r + halfWidth) + 2.0) / 64.0);
    const U64 trees = std::max<U64>(1, std::min(workerThreads(), chunks));
    NodeCounts peak;
    peak.leaves = saturatingAdd(band.leaves, band.leaves / 4);
    peak.lowers = std::min(saturatingMul(band.lowers, 3), saturatingMul(band.lowers, trees));
    peak.uppers = saturatingMul(band.uppers, trees);
    return saturatingAdd(treeBytes<openvdb::FloatTree>(peak), saturatingMul(band.leaves, sizeof(void*)));
}

std::uint64_t estimateBccLevelSetSphereBytes(double radius, const openvdb::Vec3d& center,
    double spacing, double halfWidth, const openvdb::Vec3d& origin)
{
    if (!sphereArgumentsValid(radius, spacing, halfWidth)) return 0;
    const double r = radius / spacing;
    if (r > 1e12) return kMax;
    U64 bytes = 0;
    for (double offset : {0.0, 0.5}) {
        // The sphere's centre in each lattice's index space, as Synthetic.cc places it.
        const NodeCounts band =
            shellNodes((center - origin) / spacing - Vec3d(offset), r, halfWidth);
        bytes = saturatingAdd(bytes, treeBytes<openvdb::FloatTree>(band));
        // Leaf lists: a vector per 8×8 column of leaves over the sphere's box, and a pointer
        // per leaf in it and in the flood fill's leaf list.
        const U64 columns = fromDouble(std::pow(2.0 * (r + halfWidth) / 8.0 + 2.0, 2.0));
        bytes = saturatingAdd(bytes,
            saturatingAdd(saturatingMul(columns, 3 * sizeof(void*)), saturatingMul(band.leaves, 2 * sizeof(void*))));
    }
    return bytes;
}


namespace {

openvdb::math::Transform::Ptr makeTransform(double voxelSize, const openvdb::Vec3d& origin)
{
    auto xform = openvdb::math::Transform::createLinearTransform(voxelSize);
    xform->postTranslate(origin);
    return xform;
}

void requirePositive(double value, const char* what)
{
    if (!(value > 0.0) || !std::isfinite(value)) {
        std::ostringstream os;
        os << what << " must be positive and finite, got " << value;
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
}

/// Make every voxel of @a box an active leaf voxel and set it to f(indexToWorld(ijk)), where
/// indexToWorld(ijk) = origin + spacing·(ijk + offset). One task per leaf.
template <typename TreeT>
void fillBox(TreeT& tree, const openvdb::CoordBBox& box, const ScalarFunction& f, double spacing,
    const openvdb::Vec3d& origin, double offset)
{
    using ValueT = typename TreeT::ValueType;
    if (box.empty()) return;
    tree.denseFill(box, tree.background(), /*active=*/true);
    openvdb::tree::LeafManager<TreeT> leaves(tree);
    leaves.foreach ([&](typename TreeT::LeafNodeType& leaf, size_t) {
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const openvdb::Coord ijk = it.getCoord();
            if (!box.isInside(ijk)) continue; // leaves of other boxes filled earlier
            const openvdb::Vec3d p = origin + spacing * openvdb::Vec3d(ijk.x() + offset,
                                                            ijk.y() + offset, ijk.z() + offset);
            it.setValue(ValueT(f(p)));
        }
    });
}

ScalarFunction quantised(ScalarFunction f)
{
    return [f](const openvdb::Vec3d& p) { return std::round(255.0 * f(p)); };
}

ScalarFunction marschnerLobbFunction()
{
    return [](const openvdb::Vec3d& p) { return marschnerLobb(p); };
}

int floorDiv8(int i)
{
    return i >= 0 ? i / 8 : -((-i + 7) / 8);
}

/// Write the band |d| < halfWidth (index units) of a sphere into @a tree, where sample (i,j,k)
/// lies at index position (i,j,k) and the sphere has centre @a c and radius @a r0 in the same
/// index units; values are world distances spacing·d. Work is proportional to the band: each
/// (i,j) column is entered only inside the outer sphere and skips the inner one, and leaves are
/// built directly, one task per 8×8 column of leaves, then handed to the tree.
template <typename TreeT>
void rasterSphereBand(TreeT& tree, const openvdb::Vec3d& c, double r0, double w, double spacing)
{
    using ValueT = typename TreeT::ValueType;
    using LeafT = typename TreeT::LeafNodeType;
    const ValueT background = tree.background();
    const double ro = r0 + w, ri = r0 - w;
    const double ro2 = ro * ro, ri2 = ri > 0.0 ? ri * ri : -1.0;
    const int bx0 = floorDiv8(int(std::floor(c.x() - ro))),
              bx1 = floorDiv8(int(std::ceil(c.x() + ro)));
    const int by0 = floorDiv8(int(std::floor(c.y() - ro))),
              by1 = floorDiv8(int(std::ceil(c.y() + ro)));
    const int bz0 = floorDiv8(int(std::floor(c.z() - ro))),
              bz1 = floorDiv8(int(std::ceil(c.z() + ro)));
    const int nbx = bx1 - bx0 + 1, nby = by1 - by0 + 1, nbz = bz1 - bz0 + 1;
    std::vector<std::vector<LeafT*>> columns(size_t(nbx) * size_t(nby));

    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, columns.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
            std::vector<LeafT*> stack(size_t(nbz), nullptr); // leaves of this column, by z block
            for (size_t col = r.begin(); col != r.end(); ++col) {
                const int bx = bx0 + int(col / size_t(nby)), by = by0 + int(col % size_t(nby));
                // Skip columns of leaves that miss the outer sphere entirely.
                const double qx = std::max({0.0, 8.0 * bx - c.x(), c.x() - (8.0 * bx + 7.0)});
                const double qy = std::max({0.0, 8.0 * by - c.y(), c.y() - (8.0 * by + 7.0)});
                if (qx * qx + qy * qy >= ro2) continue;
                std::fill(stack.begin(), stack.end(), nullptr);
                for (int i = 8 * bx; i < 8 * bx + 8; ++i) {
                    const double dx2 = (i - c.x()) * (i - c.x());
                    for (int j = 8 * by; j < 8 * by + 8; ++j) {
                        const double rho2 = dx2 + (j - c.y()) * (j - c.y());
                        if (rho2 >= ro2) continue;
                        const double hz = std::sqrt(ro2 - rho2);
                        const int k0 = int(std::floor(c.z() - hz)), k1 = int(std::ceil(c.z() + hz));
                        // Samples with |k − c.z| ≤ hInner − 1 lie strictly inside the inner sphere.
                        int skip0 = k1 + 1, skip1 = k1;
                        if (rho2 < ri2) {
                            const double hInner = std::sqrt(ri2 - rho2);
                            skip0 = int(std::ceil(c.z() - hInner)) + 1;
                            skip1 = int(std::floor(c.z() + hInner)) - 1;
                        }
                        const openvdb::Index xy = openvdb::Index(((i & 7) << 6) | ((j & 7) << 3));
                        for (int k = k0; k <= k1; ++k) {
                            if (k == skip0 && skip0 <= skip1) k = skip1 + 1;
                            const double dz = k - c.z();
                            const double d = std::sqrt(rho2 + dz * dz) - r0;
                            if (!(std::abs(d) < w)) continue;
                            LeafT*& leaf = stack[size_t(floorDiv8(k) - bz0)];
                            if (!leaf) {
                                leaf = new LeafT(openvdb::Coord(8 * bx, 8 * by, 8 * floorDiv8(k)),
                                    background, false);
                            }
                            leaf->setValueOn(xy | openvdb::Index(k & 7), ValueT(spacing * d));
                        }
                    }
                }
                for (LeafT* leaf : stack) {
                    if (leaf) columns[col].push_back(leaf);
                }
            }
        });
    for (auto& column : columns) {
        for (LeafT* leaf : column)
            tree.addLeaf(leaf);
    }
}

std::string sphereText(
    double radius, double spacing, double halfWidth, const char* spacingName, const char* unit)
{
    std::ostringstream os;
    os << "a level-set sphere of radius " << radius << " (" << spacingName << " " << spacing
       << ", band half-width " << halfWidth << " " << unit << ")";
    return os.str();
}

std::string dimsText(const openvdb::CoordBBox& box)
{
    if (box.empty()) return "0";
    const openvdb::Coord d = box.dim();
    return std::to_string(d.x()) + "x" + std::to_string(d.y()) + "x" + std::to_string(d.z());
}

/// sampleCartesian, refused before allocating when @a what would not fit in memory.
openvdb::FloatGrid::Ptr sampleCartesianChecked(const ScalarFunction& f,
    const openvdb::CoordBBox& box, double voxelSize, const openvdb::Vec3d& origin,
    float background, const std::string& what)
{
    requirePositive(voxelSize, "voxel size");
    checkAllocation(estimateDenseFloatGridBytes(box), what + " on " + dimsText(box) + " voxels");
    auto grid = openvdb::FloatGrid::create(background);
    grid->setTransform(makeTransform(voxelSize, origin));
    fillBox(grid->tree(), box, f, voxelSize, origin, 0.0);
    return grid;
}

BccFloatGrid sampleBccChecked(const ScalarFunction& f, const BccBox& box, double spacing,
    const openvdb::Vec3d& origin, float background, const std::string& what)
{
    requirePositive(spacing, "BCC lattice spacing");
    checkAllocation(estimateDenseFloatGridBytes(box.primary) +
                        estimateDenseFloatGridBytes(box.secondary),
        what + " on " + dimsText(box.primary) + " + " + dimsText(box.secondary) +
            " BCC samples");
    BccFloatGrid grid(spacing, origin, background);
    fillBox(grid.primary().tree(), box.primary, f, spacing, origin, 0.0);
    fillBox(grid.secondary().tree(), box.secondary, f, spacing, origin, 0.5);
    return grid;
}

} // namespace

openvdb::FloatGrid::Ptr sampleCartesian(const ScalarFunction& f, const openvdb::CoordBBox& box,
    double voxelSize, const openvdb::Vec3d& origin, float background)
{
    return sampleCartesianChecked(f, box, voxelSize, origin, background, "sampling a function");
}

BccFloatGrid sampleBcc(const ScalarFunction& f, const BccBox& box, double spacing,
    const openvdb::Vec3d& origin, float background)
{
    return sampleBccChecked(f, box, spacing, origin, background, "sampling a function");
}

double marschnerLobb(const openvdb::Vec3d& p, double fM, double alpha)
{
    const double r = std::sqrt(p.x() * p.x() + p.y() * p.y());
    const double rhoR = std::cos(2.0 * kPi * fM * std::cos(kPi * r / 2.0));
    return (1.0 - std::sin(kPi * p.z() / 2.0) + alpha * (1.0 + rhoR)) / (2.0 * (1.0 + alpha));
}

openvdb::FloatGrid::Ptr createCartesianMarschnerLobb(int n, bool eightBit)
{
    if (n < 2) {
        std::ostringstream os;
        os << "Marschner-Lobb needs at least 2 samples per axis, got " << n;
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    const ScalarFunction f =
        eightBit ? quantised(marschnerLobbFunction()) : marschnerLobbFunction();
    auto grid = sampleCartesianChecked(f,
        openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(n - 1)), 2.0 / (n - 1),
        openvdb::Vec3d(-1.0), 0.0f, "Marschner-Lobb");
    grid->setName("marschner_lobb");
    return grid;
}

BccFloatGrid createBccMarschnerLobb(int m, bool eightBit)
{
    if (m < 2) {
        std::ostringstream os;
        os << "Marschner-Lobb needs at least 2 primary samples per axis, got " << m;
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    const ScalarFunction f =
        eightBit ? quantised(marschnerLobbFunction()) : marschnerLobbFunction();
    const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(m - 1));
    BccFloatGrid grid = sampleBccChecked(
        f, BccBox{box, box}, 2.0 / (m - 1), openvdb::Vec3d(-1.0), 0.0f, "Marschner-Lobb");
    grid.setName("marschner_lobb");
    return grid;
}

openvdb::FloatGrid::Ptr createCartesianLevelSetSphere(
    float radius, const openvdb::Vec3f& center, float voxelSize, float halfWidth)
{
    checkAllocation(
        estimateCartesianLevelSetSphereBytes(radius, openvdb::Vec3d(center), voxelSize, halfWidth),
        sphereText(radius, voxelSize, halfWidth, "voxel size", "voxels"));
    return openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        radius, center, voxelSize, halfWidth);
}

template <typename TreeT>
BccGrid<TreeT> createBccLevelSetSphere(double radius, const openvdb::Vec3d& center, double spacing,
    double halfWidth, const openvdb::Vec3d& origin)
{
    using ValueT = typename TreeT::ValueType;
    requirePositive(radius, "sphere radius");
    requirePositive(spacing, "BCC lattice spacing");
    if (!(halfWidth > 1.0) || !std::isfinite(halfWidth)) {
        std::ostringstream os;
        os << "narrow-band half-width must be larger than one lattice spacing, got " << halfWidth;
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    checkAllocation(estimateBccLevelSetSphereBytes(radius, center, spacing, halfWidth, origin),
        sphereText(radius, spacing, halfWidth, "BCC spacing", "spacings"));
    BccGrid<TreeT> grid(spacing, origin, ValueT(halfWidth * spacing));
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        const double offset = l == Lattice::Primary ? 0.0 : 0.5;
        const openvdb::Vec3d c = (center - origin) / spacing - openvdb::Vec3d(offset);
        rasterSphereBand(grid.grid(l).tree(), c, radius / spacing, halfWidth, spacing);
        grid.grid(l).setGridClass(openvdb::GRID_LEVEL_SET);
    }
    signedFloodFill(grid);
    grid.setName("sphere");
    return grid;
}

template <typename TreeT> void signedFloodFill(BccGrid<TreeT>& grid)
{
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        openvdb::tools::signedFloodFill(grid.grid(l).tree());
    }
}

void signedFloodFill(openvdb::FloatGrid& grid)
{
    openvdb::tools::signedFloodFill(grid.tree());
}
void signedFloodFill(openvdb::DoubleGrid& grid)
{
    openvdb::tools::signedFloodFill(grid.tree());
}

template BccGrid<openvdb::FloatTree> createBccLevelSetSphere<openvdb::FloatTree>(
    double, const openvdb::Vec3d&, double, double, const openvdb::Vec3d&);
template BccGrid<openvdb::DoubleTree> createBccLevelSetSphere<openvdb::DoubleTree>(
    double, const openvdb::Vec3d&, double, double, const openvdb::Vec3d&);
template void signedFloodFill<openvdb::FloatTree>(BccGrid<openvdb::FloatTree>&);
template void signedFloodFill<openvdb::DoubleTree>(BccGrid<openvdb::DoubleTree>&);

} // namespace bccvdb

// TestVdbTreeCheck.cc: the walk over each grid's tree data that readVdb runs before OpenVDB reads
// it. Files OpenVDB writes, in every compression mode, pass it and read bit for bit as OpenVDB's
// own reader reads them; damaged chunk sizes, masks and flags are refused with the byte at fault;
// the node counts it finds are the trees' own, and a read that would not fit in memory is refused
// before anything is allocated.
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/io/VdbIO.h>

#include <io/VdbFileCheck.h>

#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>
#include <openvdb/tools/PointIndexGrid.h>

#include "TestUtil.h"

#include <blosc.h>
#include <gtest/gtest.h>

#include <openvdb/tools/LevelSetSphere.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace bccvdb;
using namespace bccvdb::testutil;
using openvdb::Coord;

namespace {

/// A grid with what every mask-compression case needs: root tiles, internal tiles (active,
/// inactive, at minus the background), leaves in three top-level nodes (one at negative
/// coordinates), and leaves whose inactive values are the background, minus it, one other
/// value, background and minus it, background and another, two others, and many.
template <typename GridT> typename GridT::Ptr modesGrid(const std::string& name)
{
    using V = typename GridT::ValueType;
    const V bg = V(2);
    auto g = GridT::create(bg);
    g->setName(name);
    auto& t = g->tree();
    t.addTile(3, Coord(8192, 0, 0), V(5), true);          // root tiles
    t.addTile(3, Coord(0, 0, -4096), V(-7.5), false);
    t.addTile(2, Coord(0, 128, 0), V(3.5), true);          // upper-node tiles
    t.addTile(2, Coord(128, 128, 0), -bg, false);
    t.addTile(1, Coord(64, 0, 0), V(0.25), true);          // lower-node tiles
    t.addTile(1, Coord(64, 8, 0), V(9.125), false);
    // Leaf k at (8k, 0, 0): voxel n active where (n + k) % 3 == 0, the others inactive with
    // values that make case k of io::readCompressedValues.
    for (int k = 0; k < 8; ++k) {
        for (int n = 0; n < 512; ++n) {
            const Coord xyz(8 * k + (n >> 6), (n >> 3) & 7, n & 7);
            if ((n + k) % 3 == 0) {
                t.setValueOn(xyz, V(0.37 * n - 40.0 + k));
                continue;
            }
            V off = bg;
            switch (k) {
            case 1: off = -bg; break;
            case 2: off = V(1.5); break;
            case 3: off = n % 2 ? bg : -bg; break;
            case 4: off = n % 2 ? bg : V(-0.75); break;
            case 5: off = n % 2 ? V(4.5) : V(-0.75); break;
            case 6: off = V(0.01 * n); break;
            default: break;
            }
            t.setValueOff(xyz, off);
        }
    }
    // An all-active leaf and one with a single active voxel, in other top-level nodes.
    for (int n = 0; n < 512; ++n)
        t.setValueOn(Coord(-4096 + (n >> 6), (n >> 3) & 7, n & 7), V(n * 0.5));
    t.setValueOn(Coord(4100, 4100, 4100), V(-1));
    return g;
}

/// Every value of @a a and @a b, tiles and voxels, active or not, with the same bits.
template <typename GridT> void expectSameBits(const GridT& a, const GridT& b)
{
    using V = typename GridT::ValueType;
    const V bgA = a.background(), bgB = b.background();
    EXPECT_EQ(std::memcmp(&bgA, &bgB, sizeof(V)), 0) << "background";
    EXPECT_EQ(a.tree().leafCount(), b.tree().leafCount());
    EXPECT_EQ(a.tree().activeTileCount(), b.tree().activeTileCount());
    auto ia = a.tree().cbeginValueAll();
    auto ib = b.tree().cbeginValueAll();
    size_t n = 0, differing = 0;
    for (; ia && ib; ++ia, ++ib, ++n) {
        const V va = *ia, vb = *ib;
        if (ia.getCoord() != ib.getCoord() || ia.getDepth() != ib.getDepth() ||
            ia.isValueOn() != ib.isValueOn() || std::memcmp(&va, &vb, sizeof(V)) != 0) {
            if (++differing <= 3) {
                ADD_FAILURE() << "value " << n << " at " << ia.getCoord() << " (depth "
                              << ia.getDepth() << "): " << va << " vs " << vb << " at "
                              << ib.getCoord();
            }
        }
    }
    EXPECT_FALSE(ia || ib) << "one tree has more values after " << n;
    EXPECT_EQ(differing, 0u);
    EXPECT_GT(n, 4000u);
}

/// The layout check's verdict on a file, as readVdb gets it.
detail::VdbLayout checkFile(const std::string& path)
{
    openvdb::initialize();
    std::ifstream is(path, std::ios::binary);
    is.seekg(0, std::ios::end);
    const auto size = std::uint64_t(is.tellg());
    return detail::checkVdbLayout(is, size);
}

struct Mode {
    const char* name;
    uint32_t flags;
};
const Mode kModes[] = {
    {"none", openvdb::io::COMPRESS_NONE},
    {"zip", openvdb::io::COMPRESS_ZIP},
    {"blosc", openvdb::io::COMPRESS_BLOSC},
    {"active", openvdb::io::COMPRESS_ACTIVE_MASK},
    {"zip+active", openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK},
    {"blosc+active", openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK},
};

template <typename GridT> typename GridT::Ptr gridOf(const VdbContents& c, const std::string& n)
{
    return openvdb::gridPtrCast<GridT>(c.findCartesian(n));
}

/// Where Blosc chunks start in @a bytes: size fields whose chunk's own header agrees.
std::vector<size_t> bloscChunkSizes(const std::string& bytes)
{
    std::vector<size_t> at;
    for (size_t i = 0; i + 8 + 16 <= bytes.size(); ++i) {
        int64_t size;
        std::memcpy(&size, bytes.data() + i, 8);
        if (size < 16 || uint64_t(size) > bytes.size() - i - 8) continue;
        size_t nbytes = 0, cbytes = 0, block = 0;
        blosc_cbuffer_sizes(bytes.data() + i + 8, &nbytes, &cbytes, &block);
        if (cbytes == uint64_t(size) && nbytes > 0 && nbytes <= 512 * 8) at.push_back(i);
    }
    return at;
}

} // namespace

TEST(VdbTreeCheck, FilesOpenVdbWritesInEveryModeReadBitForBitAsOpenVdbReadsThem)
{
    TempDir dir("treecheck");
    for (const Mode& mode : kModes) {
        for (const bool half : {false, true}) {
            SCOPED_TRACE(std::string(mode.name) + (half ? ", half floats" : ""));
            auto f = modesGrid<openvdb::FloatGrid>("f");
            auto d = modesGrid<openvdb::DoubleGrid>("d");
            auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(1, 2, 3));
            v->setName("v");
            v->tree().setValueOn(Coord(3, 4, 5), openvdb::Vec3s(0.5f, -1, 7));
            v->tree().setValueOff(Coord(3, 4, 6), openvdb::Vec3s(9, 9, 9));
            f->setSaveFloatAsHalf(half);
            d->setSaveFloatAsHalf(half);
            v->setSaveFloatAsHalf(half);
            const std::string p = dir.file(std::string(mode.name) + (half ? "_half" : "") + ".vdb");
            {
                openvdb::io::File file(p);
                file.setCompression(mode.flags);
                file.write({f, d, v});
            }
            const detail::VdbLayout layout = checkFile(p);
            EXPECT_EQ(layout.problem, "");
            ASSERT_EQ(layout.trees.size(), 3u);
            EXPECT_EQ(layout.trees[0].nodes.leaves, f->tree().leafCount());
            EXPECT_EQ(layout.trees[1].valueType, "double");

            // OpenVDB's own reader is the reference: the same bits, tiles and voxels.
            openvdb::io::File ref(p);
            ref.open(/*delayLoad=*/false);
            auto refF = openvdb::gridPtrCast<openvdb::FloatGrid>(ref.readGrid("f"));
            auto refD = openvdb::gridPtrCast<openvdb::DoubleGrid>(ref.readGrid("d"));
            auto refV = openvdb::gridPtrCast<openvdb::Vec3SGrid>(ref.readGrid("v"));
            ref.close();
            VdbContents c;
            try {
                c = readVdb(p);
            } catch (const std::exception& e) {
                FAIL() << e.what();
            }
            ASSERT_TRUE(gridOf<openvdb::FloatGrid>(c, "f") && gridOf<openvdb::DoubleGrid>(c, "d") &&
                        gridOf<openvdb::Vec3SGrid>(c, "v"));
            expectSameBits(*refF, *gridOf<openvdb::FloatGrid>(c, "f"));
            expectSameBits(*refD, *gridOf<openvdb::DoubleGrid>(c, "d"));
            expectSameBits(*refV, *gridOf<openvdb::Vec3SGrid>(c, "v"));
            // And without half floats, the values written.
            if (!half) {
                expectSameBits(*f, *gridOf<openvdb::FloatGrid>(c, "f"));
                expectSameBits(*d, *gridOf<openvdb::DoubleGrid>(c, "d"));
            } else {
                const float x = gridOf<openvdb::FloatGrid>(c, "f")->tree().getValue(Coord(6, 0, 0));
                // Voxel 384 of leaf 0, active: 0.37 * 384 - 40, through a half.
                EXPECT_EQ(x, float(openvdb::math::half(float(0.37 * 384 - 40.0))));
            }
        }
    }
}

TEST(VdbTreeCheck, TheWalksNodeCountsAreTheTreesAndBoundTheirMemory)
{
    TempDir dir("treecheck");
    auto f = modesGrid<openvdb::FloatGrid>("f");
    auto b = openvdb::BoolGrid::create(false);
    b->setName("b");
    b->tree().setValueOn(Coord(1, 2, 3), true);
    b->tree().setValueOff(Coord(-100, 2, 3), true);
    auto m = openvdb::MaskGrid::create();
    m->setName("m");
    m->tree().setValueOn(Coord(500, 2, 3));
    auto i = openvdb::Int64Grid::create(-1);
    i->setName("i");
    i->tree().setValueOn(Coord(7, 7, 7), 1 << 30);
    const openvdb::GridPtrVec grids{f, b, m, i};
    const std::string p = dir.file("counts.vdb");
    {
        openvdb::io::File file(p);
        file.write(grids);
    }
    const detail::VdbLayout layout = checkFile(p);
    ASSERT_EQ(layout.problem, "");
    ASSERT_EQ(layout.trees.size(), grids.size());
    for (size_t k = 0; k < grids.size(); ++k) {
        const openvdb::TreeBase& t = grids[k]->baseTree();
        std::vector<openvdb::Index32> perLevel = t.nodeCount(); // leaves first, root last
        ASSERT_EQ(perLevel.size(), 4u);
        EXPECT_EQ(layout.trees[k].nodes.leaves, perLevel[0]) << grids[k]->getName();
        EXPECT_EQ(layout.trees[k].nodes.lowers, perLevel[1]) << grids[k]->getName();
        EXPECT_EQ(layout.trees[k].nodes.uppers, perLevel[2]) << grids[k]->getName();
        EXPECT_GE(layout.trees[k].heapBytes, t.memUsage()) << grids[k]->getName();
        // The active box from the leaves' value masks is OpenVDB's (bool and mask leaves whole).
        const openvdb::CoordBBox active = grids[k]->evalActiveVoxelBoundingBox();
        if (grids[k]->isType<openvdb::BoolGrid>() || grids[k]->isType<openvdb::MaskGrid>()) {
            EXPECT_TRUE(layout.trees[k].activeBounds.isInside(active)) << grids[k]->getName();
        } else {
            EXPECT_EQ(layout.trees[k].activeBounds, active) << grids[k]->getName();
        }
    }
    {
        // A level set with tiles inside, an active tile far off and a leaf with one voxel on.
        auto s = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(30.f, openvdb::Vec3f(3.f, -7.f, 1.f), 1.f);
        const std::string q = dir.file("sphere.vdb");
        openvdb::io::File(q).write(openvdb::GridPtrVec{s});
        EXPECT_EQ(checkFile(q).trees.at(0).activeBounds, s->evalActiveVoxelBoundingBox());
        s->tree().addTile(1, Coord(-1024, 512, 0), 2.f, true);
        s->tree().setValueOn(Coord(-2000, 3, 1999), 1.f);
        openvdb::io::File(q).write(openvdb::GridPtrVec{s});
        EXPECT_EQ(checkFile(q).trees.at(0).activeBounds, s->evalActiveVoxelBoundingBox());
    }
    // Read, the same file is the same grids.
    const VdbContents c = readVdb(p);
    ASSERT_EQ(c.cartesian.size(), 4u);
    EXPECT_TRUE(gridOf<openvdb::BoolGrid>(c, "b")->tree().isValueOn(Coord(1, 2, 3)));
    EXPECT_TRUE(gridOf<openvdb::BoolGrid>(c, "b")->tree().getValue(Coord(-100, 2, 3)));
    EXPECT_TRUE(gridOf<openvdb::MaskGrid>(c, "m")->tree().isValueOn(Coord(500, 2, 3)));
    EXPECT_EQ(gridOf<openvdb::Int64Grid>(c, "i")->tree().getValue(Coord(7, 7, 7)), 1 << 30);
}

TEST(VdbTreeCheck, AReadThatWouldNotFitInMemoryIsRefusedBeforeAllocating)
{
    TempDir dir("treecheck");
    auto f = openvdb::FloatGrid::create(0.0f);
    f->setName("big");
    for (int k = 0; k < 200; ++k)
        f->tree().setValueOn(Coord(8 * k, 0, 0), 1.0f); // 200 leaves, about 400 KB read
    const std::string p = dir.file("big.vdb");
    openvdb::io::File(p).write({f});
    ASSERT_GT(readVdb(p).cartesian.size(), 0u);
    setMaxMemory(currentMemoryUsageBytes() + (std::uint64_t(64) << 10));
    std::string m;
    try {
        readVdb(p);
        ADD_FAILURE() << "read with 64 KiB to spare";
    } catch (const NotEnoughMemoryError& e) {
        m = e.what();
    }
    setMaxMemory(0);
    EXPECT_CONTAINS(m, "reading VDB file '" + p + "' (1 tree, 200 leaves)");
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

TEST(VdbTreeCheck, DamagedBloscChunkSizesAreRefusedWithTheirByte)
{
    if (!openvdb::io::Archive::hasBloscCompression()) GTEST_SKIP() << "OpenVDB without Blosc";
    TempDir dir("treecheck");
    auto f = modesGrid<openvdb::FloatGrid>("f");
    const std::string p = dir.file("blosc.vdb");
    {
        openvdb::io::File file(p);
        file.setCompression(openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
        file.write({f});
    }
    const std::string good = readText(p);
    const std::vector<size_t> chunks = bloscChunkSizes(good);
    ASSERT_GE(chunks.size(), 5u) << "the leaves' Blosc chunks";
    const size_t at = chunks[chunks.size() / 2];
    int64_t size;
    std::memcpy(&size, good.data() + at, 8);
    const std::string byte = "at byte " + std::to_string(at);

    auto withSize = [&](int64_t s) {
        std::string b = good;
        std::memcpy(&b[at], &s, 8);
        return b;
    };
    // Negative: OpenVDB 10 would copy that many bytes into the leaf's 2 KB buffer.
    expectVdbRefused(dir.file("neg.vdb"), withSize(-1000000), "chunk size " + byte + " is -1000000");
    expectVdbRefused(dir.file("min.vdb"), withSize(INT64_MIN), byte);
    // Huge: OpenVDB 10 would allocate it.
    expectVdbRefused(dir.file("huge.vdb"), withSize(int64_t(1) << 52),
        "chunk size 4503599627370496 " + byte + " is more than the");
    // One byte off either way: the chunk's own header disagrees.
    const std::string header = "at byte " + std::to_string(at + 8) + " says it is " +
                               std::to_string(size) + " bytes long, but its size field says ";
    expectVdbRefused(dir.file("longer.vdb"), withSize(size + 1), header + std::to_string(size + 1));
    expectVdbRefused(dir.file("shorter.vdb"), withSize(size - 1), header + std::to_string(size - 1));
    // The chunk's header says it unpacks to more than the node's values.
    std::string b = good;
    b[at + 8 + 5] = char(b[at + 8 + 5] + 1); // nbytes, second byte
    expectVdbRefused(dir.file("nbytes.vdb"), b, "unpacks to");
}

TEST(VdbTreeCheck, DamagedZipChunksMasksAndFlagsAreRefusedWithTheirByte)
{
    TempDir dir("treecheck");
    auto f = openvdb::FloatGrid::create(0.0f);
    f->setName("z");
    for (int n = 0; n < 512; ++n)
        f->tree().setValueOn(Coord(n >> 6, (n >> 3) & 7, n & 7), float(n % 7));
    const std::string p = dir.file("zip.vdb");
    {
        openvdb::io::File file(p);
        file.setCompression(openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);
        file.write({f});
    }
    const std::string good = readText(p);
    // The leaf's buffer ends the grid: its value mask (all on), the mask-compression byte
    // (0: no inactive values), the zip chunk's size and its bytes.
    const std::string allOn(64, '\xff');
    const size_t mask = good.rfind(allOn);
    ASSERT_NE(mask, std::string::npos);
    const size_t flag = mask + 64, sizeAt = flag + 1;
    ASSERT_EQ(good[flag], 0);
    int64_t size;
    std::memcpy(&size, good.data() + sizeAt, 8);
    ASSERT_GT(size, 0);
    ASSERT_LT(size, 2048);

    std::string b = good;
    int64_t s = -2049;
    std::memcpy(&b[sizeAt], &s, 8);
    expectVdbRefused(dir.file("neg.vdb"), b, "zip chunk size at byte " + std::to_string(sizeAt));
    s = 2048 + 10;
    std::memcpy(&b[sizeAt], &s, 8);
    expectVdbRefused(dir.file("long.vdb"), b, "at byte " + std::to_string(sizeAt));
    b = good;
    b[flag] = 7;
    expectVdbRefused(dir.file("flag.vdb"), b,
        "mask-compression byte at byte " + std::to_string(flag) + " is 7");
    // A mask with a voxel off: one value fewer is unpacked (zlib stops at the buffer's end,
    // which OpenVDB does not mind), and the file reads with that voxel off.
    b = good;
    b[mask] = char(0xfe);
    writeText(dir.file("mask.vdb"), b);
    try {
        const VdbContents c = readVdb(dir.file("mask.vdb"));
        auto z = gridOf<openvdb::FloatGrid>(c, "z");
        ASSERT_TRUE(z);
        EXPECT_FALSE(z->tree().isValueOn(Coord(0, 0, 0)));
        EXPECT_TRUE(z->tree().isValueOn(Coord(0, 0, 1)));
    } catch (const std::exception& e) {
        ADD_FAILURE() << e.what();
    }
}

TEST(VdbTreeCheck, DamagedTopologyIsRefusedWithTheByte)
{
    TempDir dir("treecheck");
    auto f = openvdb::FloatGrid::create(0.0f);
    f->setName("t");
    f->tree().setValueOn(Coord(0), 1.0f);
    f->tree().setValueOn(Coord(5000, 0, 0), 2.0f);
    f->tree().addTile(3, Coord(-4096, 0, 0), 3.0f, true);
    const std::string p = dir.file("topo.vdb");
    {
        openvdb::io::File file(p);
        file.setCompression(openvdb::io::COMPRESS_NONE); // so that the layout is known
        file.write({f});
    }
    const std::string good = readText(p);
    // The root: the buffer count 1, the background 0.0f, 1 tile, 2 children, then the tile at
    // (-4096, 0, 0) with value 3 and flag 1, then the children.
    std::string root;
    auto put = [&](const auto& v) { root.append(reinterpret_cast<const char*>(&v), sizeof(v)); };
    put(int32_t(1));
    put(0.0f);
    put(uint32_t(1));
    put(uint32_t(2));
    put(int32_t(-4096));
    put(int32_t(0));
    put(int32_t(0));
    put(3.0f);
    const size_t at = good.find(root);
    ASSERT_NE(at, std::string::npos);
    const size_t active = at + root.size(), child = active + 1;
    // The first child's origin, its masks, its values (the compression byte, 32768 floats),
    // then its one lower node's masks and values and its one leaf's mask; then the second's.
    const size_t second = child + 12 + 2 * 4096 + 1 + 4 * 32768 + 2 * 512 + 1 + 4 * 4096 + 64;
    int32_t x;
    std::memcpy(&x, good.data() + second, 4);
    ASSERT_EQ(x, 4096) << "the second child's origin";

    std::string b = good;
    b[active] = 2;
    expectVdbRefused(dir.file("active.vdb"), b, "active flag at byte " + std::to_string(active));
    b = good;
    b[at] = 3;
    expectVdbRefused(dir.file("buffers.vdb"), b, "buffer count at byte " + std::to_string(at));
    b = good;
    b[at + 12] = char(0xff); // children: 2 -> 255
    expectVdbRefused(dir.file("children.vdb"), b, "(counts at byte " + std::to_string(at + 8));
    b = good;
    b[child] = 1; // the first child's origin x: 0 -> 1
    expectVdbRefused(dir.file("origin.vdb"), b,
        "origin at byte " + std::to_string(child) + " is not a multiple of 4096");
    // A node at z = -2^31 (the flip that made the extractor read out of bounds; found by the
    // flipped-byte test): bccvdb's index arithmetic needs room around its nodes.
    b = good;
    b[child + 11] = char(0x80);
    expectVdbRefused(dir.file("far.vdb"), b,
        "(0, 0, -2147483648): the origin at byte " + std::to_string(child) +
            " is outside the index range -536870912 to 536870911");
    b = good;
    b[second + 1] = 0; // the second child at (0, 0, 0) too
    expectVdbRefused(dir.file("order.vdb"), b,
        "origin at byte " + std::to_string(second) + " does not follow (0, 0, 0)");
    // Its compression byte: the grid is stored without mask compression, where it is 6.
    b = good;
    const size_t flag = child + 12 + 2 * 4096;
    ASSERT_EQ(good[flag], 6);
    b[flag] = 0;
    expectVdbRefused(dir.file("flag.vdb"), b,
        "mask-compression byte at byte " + std::to_string(flag) + " is 0, but the grid");
    // A value-mask bit on where the child mask has one.
    b = good;
    ASSERT_EQ(good[child + 12], 1) << "the first child's first lower node";
    b[child + 12 + 4096] = 1;
    expectVdbRefused(dir.file("both.vdb"), b,
        "child and value masks at byte " + std::to_string(child + 12) + " both have a bit on");
}

TEST(VdbTreeCheck, StreamFilesAreWalkedGridByGrid)
{
    TempDir dir("treecheck");
    auto a = modesGrid<openvdb::FloatGrid>("a");
    auto b = modesGrid<openvdb::DoubleGrid>("b");
    const std::string p = dir.file("stream.vdb");
    {
        std::ofstream os(p, std::ios::binary);
        openvdb::io::Stream(os).write({a, b});
    }
    const detail::VdbLayout layout = checkFile(p);
    EXPECT_EQ(layout.problem, "");
    ASSERT_EQ(layout.trees.size(), 2u);
    EXPECT_EQ(layout.trees[1].nodes.leaves, b->tree().leafCount());
    const VdbContents c = readVdb(p);
    expectSameBits(*b, *gridOf<openvdb::DoubleGrid>(c, "b"));
}

TEST(VdbTreeCheck, PointGridsAndOldFormatsAreRefusedByName)
{
    TempDir dir("treecheck");
    auto points = openvdb::tools::PointIndexGrid::create();
    points->setName("pts");
    const std::string pts = dir.file("points.vdb");
    openvdb::io::File(pts).write({points});
    expectVdbRefused(pts, readText(pts), "grid 1 of 1 ('pts'): grid type '" +
                                            openvdb::tools::PointIndexGrid::gridType() +
                                            "' (at byte ");

    auto f = openvdb::FloatGrid::create();
    f->setName("f");
    const std::string p = dir.file("f.vdb");
    openvdb::io::File(p).write({f});
    std::string b = readText(p);
    const uint32_t old = 221;
    std::memcpy(&b[8], &old, 4);
    expectVdbRefused(dir.file("old.vdb"), b, "file format version 221 (at byte 8)");
    // A float tree named as a vec3s one: its 4-byte values are read as 12-byte ones.
    b = readText(p);
    const size_t type = b.find("Tree_float_5_4_3");
    ASSERT_NE(type, std::string::npos);
    b.replace(type, 16, "Tree_vec3s_5_4_3");
    expectVdbRefused(dir.file("retyped.vdb"), b, "at byte");
}

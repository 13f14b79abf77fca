// TestOutOfCore.cc: volumes larger than memory (issue 14, part 2): a .vdb file read a slab at a
// time (VdbSlabReader.h), a PLY file written in pieces (PlyStreamWriter.h), and the two joined
// (MeshVdbFile.h, vdb_bcc -read outofcore=): the PLY file is the one the whole extraction writes,
// byte for byte, and a memory bound far below the volume's size is met instead of refused.
#include <bccvdb/core/Gradient.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/io/MeshIO.h>
#include <bccvdb/io/PlyStreamWriter.h>
#include <bccvdb/io/VdbIO.h>
#include <bccvdb/io/VdbSlabReader.h>
#include <bccvdb/outofcore/MeshVdbFile.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <openvdb/io/Stream.h>

#include <fstream>

using namespace bccvdb;
using namespace bccvdb::testutil;
using openvdb::Coord;
using openvdb::CoordBBox;

namespace {

/// Every leaf of @a a whose origin lies in @a box is in @a b with the same values and states,
/// and @a b has no leaf outside @a box.
template <typename GridT> void expectLeavesInBox(const GridT& a, const GridT& b, const CoordBBox& box, const std::string& what)
{
    size_t inBox = 0, missing = 0, differ = 0, outside = 0;
    for (auto it = a.tree().cbeginLeaf(); it; ++it) {
        if (!box.isInside(it->origin())) continue;
        ++inBox;
        const auto* other = b.tree().probeConstLeaf(it->origin());
        if (!other) {
            ++missing;
            continue;
        }
        bool same = other->getValueMask() == it->getValueMask();
        for (openvdb::Index i = 0; i < it->SIZE; ++i) same = same && other->getValue(i) == it->getValue(i);
        differ += same ? 0 : 1;
    }
    for (auto it = b.tree().cbeginLeaf(); it; ++it) outside += box.isInside(it->origin()) ? 0 : 1;
    EXPECT_GT(inBox, 0u) << what;
    EXPECT_EQ(missing, 0u) << what;
    EXPECT_EQ(differ, 0u) << what;
    EXPECT_EQ(outside, 0u) << what;
}

} // namespace

TEST(OutOfCore, ASlabReadHoldsTheFilesLeavesInItsBoxAndNothingElse)
{
    const TempDir dir("slab");
    openvdb::initialize();
    BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(100.0, openvdb::Vec3d(3.0, -2.0, 1.0), 0.5, 3.0);
    g.setName("ball");
    BccDoubleGrid dd = createBccLevelSetSphere<openvdb::DoubleTree>(40.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    dd.setName("fine");
    VdbOutput out;
    out.bcc = {&g};
    out.bccDouble = {&dd};
    openvdb::FloatGrid::Ptr other = openvdb::FloatGrid::create(1.0f);
    other->setName("other");
    out.cartesian = {other};
    writeVdb(dir.file("two.vdb"), out);

    const VdbSlabReader file(dir.file("two.vdb"));
    ASSERT_EQ(file.volumes().size(), 2u);
    EXPECT_THROW(file.volume(), openvdb::ValueError); // two volumes, no name
    const VdbSlabReader::Volume& v = file.volume("ball");
    EXPECT_EQ(v.gridClass, openvdb::GRID_LEVEL_SET);
    EXPECT_FALSE(v.isDouble);
    EXPECT_TRUE(file.volume("fine").isDouble);
    for (int l = 0; l < 2; ++l) {
        const openvdb::FloatGrid& grid = g.grid(Lattice(l));
        EXPECT_EQ(v.nodes[l].leaves, grid.tree().leafCount());
        std::uint64_t columns = 0;
        for (const auto& c : v.leafColumns[l]) columns += c.second;
        EXPECT_EQ(columns, grid.tree().leafCount());
        const CoordBBox active = grid.evalActiveVoxelBoundingBox();
        EXPECT_TRUE(v.bounds[l].isInside(active)) << v.bounds[l] << " " << active;
    }
    EXPECT_GT(v.wholeBytes, g.memUsage() / 2);
    for (const auto& [x0, x1] : std::vector<std::pair<int, int>>{{-200, -150}, {-20, 5}, {100, 300}}) {
        const CoordBBox box = VdbSlabReader::slabBox(x0, x1);
        EXPECT_EQ(box.min().x() % 128, 0);
        EXPECT_EQ((box.max().x() + 1) % 128, 0);
        EXPECT_LT(box.max().x() - box.min().x(), x1 - x0 + 256);
        EXPECT_LE(box.min().x(), x0);
        EXPECT_GE(box.max().x(), x1);
        const BccFloatGrid slab = file.readSlab(v, x0, x1);
        EXPECT_EQ(slab.name(), "ball");
        EXPECT_EQ(slab.spacing(), g.spacing());
        EXPECT_EQ(slab.primary().getGridClass(), openvdb::GRID_LEVEL_SET);
        for (int l = 0; l < 2; ++l) {
            expectLeavesInBox(g.grid(Lattice(l)), slab.grid(Lattice(l)), box, "slab " + std::to_string(x0) + " lattice " + std::to_string(l));
        }
    }
    // A double volume comes as float, as readVdb() gives it.
    const BccFloatGrid fine = file.readSlab(file.volume("fine"), -10, 10);
    const VdbContents whole = readVdb(dir.file("two.vdb"));
    expectLeavesInBox(whole.findBcc("fine")->primary(), fine.primary(), VdbSlabReader::slabBox(-10, 10), "double");
    // The memory check comes before the read.
    setMaxMemory(currentMemoryUsageBytes() + file.slabBytes(v, -20, 5) / 2);
    EXPECT_THROW(file.readSlab(v, -20, 5), NotEnoughMemoryError);
    setMaxMemory(0);
}

TEST(OutOfCore, FilesTheSlabReaderCannotSkipThroughOrThatChangeAreRefused)
{
    const TempDir dir("slabbad");
    openvdb::initialize();
    BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(20.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    g.setName("s");
    writeVdb(dir.file("s.vdb"), {g});
    {
        // io::Stream writes no grid offsets: such a file can only be read whole.
        std::ofstream os(dir.file("stream.vdb"), std::ios::binary);
        openvdb::GridPtrVec grids;
        for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
            openvdb::GridBase::Ptr c = g.grid(l).copyGrid();
            c->setName(std::string("s") + (l == Lattice::Primary ? ".primary" : ".secondary"));
            grids.push_back(c);
        }
        openvdb::io::Stream(os).write(grids);
    }
    try {
        const VdbSlabReader r(dir.file("stream.vdb"));
        ADD_FAILURE() << "a file without grid offsets was accepted";
    } catch (const openvdb::IoError& e) {
        EXPECT_CONTAINS(std::string(e.what()), "grid offsets");
    }
    EXPECT_NO_THROW(readVdb(dir.file("stream.vdb")));
    EXPECT_THROW(VdbSlabReader(dir.file("missing.vdb")), openvdb::IoError);
    const VdbSlabReader r(dir.file("s.vdb"));
    // Written again (another size): refused rather than read out of step with the check.
    BccFloatGrid bigger = createBccLevelSetSphere<openvdb::FloatTree>(30.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    bigger.setName("s");
    writeVdb(dir.file("s.vdb"), {bigger});
    try {
        r.readSlab(r.volume(), 0, 10);
        ADD_FAILURE() << "a changed file was read";
    } catch (const openvdb::IoError& e) {
        EXPECT_CONTAINS(std::string(e.what()), "changed since it was checked");
    }
}

TEST(OutOfCore, APlyWrittenInPiecesIsTheOneWrittenWhole)
{
    const TempDir dir("plystream");
    const BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(12.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    ExtractionOptions withNormals;
    withNormals.gradientNormals = true;
    const ExtractionResult r = extractIsosurface(g, 0.0, Method::MMH, withNormals);
    ASSERT_EQ(r.normals.size(), r.mesh.points.size());
    for (bool binary : {true, false}) {
        for (bool normals : {true, false}) {
            const std::string whole = dir.file("whole.ply"), pieces = dir.file("pieces.ply");
            std::filesystem::remove(pieces);
            writeMesh(whole, r.mesh, binary ? MeshFormat::PlyBinary : MeshFormat::PlyAscii,
                normals ? r.normals : std::vector<openvdb::Vec3s>());
            PlyStreamWriter w(pieces, normals, binary);
            // Three pieces: points first, then triangles whose corners are all given by then.
            const size_t np = r.mesh.points.size(), nt = r.mesh.triangles.size();
            std::vector<openvdb::Vec3s> p1(r.mesh.points.begin(), r.mesh.points.begin() + np / 2),
                p2(r.mesh.points.begin() + np / 2, r.mesh.points.end());
            std::vector<openvdb::Vec3s> n1, n2;
            if (normals) {
                n1.assign(r.normals.begin(), r.normals.begin() + np / 2);
                n2.assign(r.normals.begin() + np / 2, r.normals.end());
            }
            std::vector<openvdb::Vec3I> t1, t2;
            for (size_t t = 0; t < nt; ++t) {
                const openvdb::Vec3I& tri = r.mesh.triangles[t];
                (tri[0] < np / 2 && tri[1] < np / 2 && tri[2] < np / 2 && t2.empty() ? t1 : t2).push_back(tri);
            }
            ASSERT_GT(t1.size(), 0u);
            w.add(p1, n1, t1);
            EXPECT_FALSE(std::filesystem::exists(pieces)) << "the target appeared before commit()";
            w.add(p2, n2, t2);
            w.add({}, {}, {});
            // A corner beyond the points given is refused.
            EXPECT_THROW(w.add({}, {}, {openvdb::Vec3I(0, 1, openvdb::Index32(np))}), openvdb::ValueError);
            w.commit();
            EXPECT_TRUE(readText(whole) == readText(pieces)) << "binary " << binary << " normals " << normals;
            // Only the target is left in the folder (no spool files).
            size_t files = 0;
            for (const auto& e : std::filesystem::directory_iterator(dir.path)) files += e.is_regular_file() ? 1 : 0;
            EXPECT_EQ(files, 2u);
        }
    }
    // Not committed: the target is left as it was, and no spool file stays.
    std::ofstream(dir.file("old.ply")) << "old";
    {
        PlyStreamWriter w(dir.file("old.ply"), false);
        w.add(r.mesh.points, {}, r.mesh.triangles);
    }
    EXPECT_EQ(readText(dir.file("old.ply")), "old");
    size_t files = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path)) files += e.is_regular_file() ? 1 : 0;
    EXPECT_EQ(files, 3u);
    // An input is never overwritten.
    EXPECT_THROW(PlyStreamWriter(dir.file("old.ply"), false, true, {dir.file("old.ply")}), openvdb::IoError);
}

TEST(OutOfCore, PlyBytesPlacedByHandAreTheFileWrittenWhole)
{
    // The MPI tool's ranks each write their records at their own offsets: the header and the
    // records, made apart and put in order, are writeMesh()'s file.
    const TempDir dir("plybytes");
    const BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(9.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    ExtractionOptions withNormals;
    withNormals.gradientNormals = true;
    const ExtractionResult r = extractIsosurface(g, 0.0, Method::MT, withNormals);
    for (bool binary : {true, false}) {
        for (bool normals : {true, false}) {
            writeMesh(dir.file("whole.ply"), r.mesh, binary ? MeshFormat::PlyBinary : MeshFormat::PlyAscii,
                normals ? r.normals : std::vector<openvdb::Vec3s>());
            const size_t np = r.mesh.points.size() / 3, nt = r.mesh.triangles.size() / 2;
            std::string bytes = plyHeaderBytes("x.ply", r.mesh.points.size(), r.mesh.triangles.size(), normals, binary);
            const std::vector<openvdb::Vec3s> none;
            appendPlyVertexBytes(bytes, {r.mesh.points.begin(), r.mesh.points.begin() + np},
                normals ? std::vector<openvdb::Vec3s>(r.normals.begin(), r.normals.begin() + np) : none, binary);
            appendPlyVertexBytes(bytes, {r.mesh.points.begin() + np, r.mesh.points.end()},
                normals ? std::vector<openvdb::Vec3s>(r.normals.begin() + np, r.normals.end()) : none, binary);
            appendPlyTriangleBytes(bytes, {r.mesh.triangles.begin(), r.mesh.triangles.begin() + nt}, binary);
            appendPlyTriangleBytes(bytes, {r.mesh.triangles.begin() + nt, r.mesh.triangles.end()}, binary);
            EXPECT_TRUE(bytes == readText(dir.file("whole.ply"))) << "binary " << binary << " normals " << normals;
        }
    }
    std::string out;
    EXPECT_THROW(appendPlyVertexBytes(out, r.mesh.points, {openvdb::Vec3s(0.0f)}, true), openvdb::ValueError);
    EXPECT_THROW(plyHeaderBytes("x.ply", std::uint64_t(1) << 31, 0, false, true), openvdb::ValueError);
}

TEST(OutOfCore, ASerializedSlabReaderReadsWhatTheCheckedOneReads)
{
    // The MPI tool's rank 0 checks the file and hands the others what it found.
    const TempDir dir("serial");
    openvdb::initialize();
    BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(60.0, openvdb::Vec3d(1.0, 0.0, -2.0), 0.5, 3.0);
    g.setName("ball");
    BccDoubleGrid dd = createBccLevelSetSphere<openvdb::DoubleTree>(20.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    dd.setName("fine");
    VdbOutput out;
    out.bcc = {&g};
    out.bccDouble = {&dd};
    writeVdb(dir.file("two.vdb"), out);
    const VdbSlabReader checked(dir.file("two.vdb"));
    const VdbSlabReader copy = VdbSlabReader::deserialize(checked.serialize());
    EXPECT_EQ(copy.path(), checked.path());
    EXPECT_EQ(copy.cartesianGrids(), checked.cartesianGrids());
    ASSERT_EQ(copy.volumes().size(), checked.volumes().size());
    for (size_t i = 0; i < copy.volumes().size(); ++i) {
        const VdbSlabReader::Volume &a = checked.volumes()[i], &b = copy.volumes()[i];
        EXPECT_EQ(a.name, b.name);
        EXPECT_EQ(a.gridClass, b.gridClass);
        EXPECT_EQ(a.isDouble, b.isDouble);
        EXPECT_TRUE(*a.transform == *b.transform);
        EXPECT_EQ(a.wholeBytes, b.wholeBytes);
        for (int l = 0; l < 2; ++l) {
            EXPECT_EQ(a.bounds[l], b.bounds[l]);
            EXPECT_EQ(a.leafColumns[l], b.leafColumns[l]);
            EXPECT_EQ(a.nodes[l].leaves, b.nodes[l].leaves);
            EXPECT_EQ(a.nodes[l].lowers, b.nodes[l].lowers);
            EXPECT_EQ(a.gridIndex[l], b.gridIndex[l]);
        }
        const BccFloatGrid s1 = checked.readSlab(a, -30, 10), s2 = copy.readSlab(b, -30, 10);
        for (int l = 0; l < 2; ++l) {
            expectLeavesInBox(s1.grid(Lattice(l)), s2.grid(Lattice(l)), VdbSlabReader::slabBox(-30, 10), a.name);
        }
    }
    // Bytes it did not write are refused; so is a file changed since the check.
    EXPECT_THROW(VdbSlabReader::deserialize("not a reader"), openvdb::ValueError);
    const std::string bytes = checked.serialize();
    EXPECT_THROW(VdbSlabReader::deserialize(bytes.substr(0, bytes.size() - 3)), openvdb::ValueError);
    EXPECT_THROW(VdbSlabReader::deserialize(bytes + "x"), openvdb::ValueError);
    writeVdb(dir.file("two.vdb"), {g});
    EXPECT_THROW(copy.readSlab(copy.volume("ball"), 0, 10), openvdb::IoError);
}

TEST(OutOfCore, AVolumeMeshedSlabBySlabWritesTheWholeExtractionsPly)
{
    const TempDir dir("ooc");
    openvdb::initialize();
    // A sphere off the origin, and one through samples (the weld merges points there).
    BccFloatGrid a = createBccLevelSetSphere<openvdb::FloatTree>(70.3, openvdb::Vec3d(5.0, 1.0, -3.0), 1.0, 3.0);
    a.setName("a");
    BccFloatGrid b = createBccLevelSetSphere<openvdb::FloatTree>(60.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    b.setName("b");
    writeVdb(dir.file("ab.vdb"), {a, b});
    const VdbSlabReader file(dir.file("ab.vdb"));
    struct Case {
        const BccFloatGrid* grid;
        Method method;
        int width;
        bool normals, weld, binary;
        double snap;
    };
    const std::vector<Case> cases = {{&a, Method::MMH, 16, true, true, true, 0.0}, {&a, Method::MT, 0, false, true, true, 0.0},
        {&b, Method::MMH, 40, true, true, true, 0.0}, {&b, Method::MMO, 8, false, false, false, 0.0},
        {&b, Method::MT, 24, true, true, true, 0.3}};
    for (const Case& c : cases) {
        ExtractionOptions o;
        o.gradientNormals = c.normals;
        o.weldSamplePoints = c.weld;
        o.snap = c.snap;
        const ExtractionResult whole = extractIsosurface(*c.grid, 0.0, c.method, o);
        const std::string expected = dir.file("whole.ply");
        writeMesh(expected, whole.mesh, c.binary ? MeshFormat::PlyBinary : MeshFormat::PlyAscii,
            c.normals ? whole.normals : std::vector<openvdb::Vec3s>());
        OutOfCoreOptions oo;
        oo.extraction = o;
        oo.slabWidth = c.width;
        oo.binary = c.binary;
        const OutOfCoreResult r =
            meshVdbFileToPly(file, file.volume(c.grid->name()), 0.0, c.method, dir.file("slabs.ply"), oo);
        const std::string what = c.grid->name() + " " + methodName(c.method) + " slabs of " + std::to_string(r.slabWidth);
        EXPECT_TRUE(readText(expected) == readText(dir.file("slabs.ply"))) << what << ": the PLY files differ";
        EXPECT_EQ(r.stats.triangles, whole.stats.triangles) << what;
        EXPECT_EQ(r.stats.weldedPoints, whole.stats.weldedPoints) << what;
        EXPECT_EQ(r.stats.cellsIntersected, whole.stats.cellsIntersected) << what;
        if (c.width > 0) {
            EXPECT_GE(r.slabs, size_t(140 / c.width)) << what;
        }
        if (c.snap == 0.0 && c.width > 0) {
            // Without snapping the merge holds a few slabs (RegionStream.h), not the volume.
            EXPECT_LE(r.mostSlabsHeld * size_t(c.width), size_t(56 + 2 * c.width + 24)) << what;
        }
        const auto range = c.grid->valueRange();
        EXPECT_EQ(r.valueMin, range.first) << what;
        EXPECT_EQ(r.valueMax, range.second) << what;
    }
    // Refusals: no file is written, and an old one stays.
    std::ofstream(dir.file("keep.ply")) << "keep";
    OutOfCoreOptions oo;
    try {
        meshVdbFileToPly(file, file.volume("a"), 1000.0, Method::MMH, dir.file("keep.ply"), oo);
        ADD_FAILURE() << "an isovalue outside the data was accepted";
    } catch (const openvdb::ValueError& e) {
        EXPECT_CONTAINS(std::string(e.what()), "lies outside the values");
    }
    EXPECT_THROW(meshVdbFileToPly(file, file.volume("a"), 0.0, Method::MC, dir.file("keep.ply"), oo), openvdb::ValueError);
    // The file being read is never the target, whatever options.inputs says.
    EXPECT_THROW(meshVdbFileToPly(file, file.volume("a"), 0.0, Method::MMH, dir.file("ab.vdb"), oo), openvdb::IoError);
    EXPECT_NO_THROW(VdbSlabReader(dir.file("ab.vdb")));
    EXPECT_EQ(readText(dir.file("keep.ply")), "keep");
}

TEST(OutOfCore, TheToolMeshesAVolumeOverItsMemoryBoundToTheSamePly)
{
    // Meshed in memory the sphere takes about 55 MiB beyond what the tool holds at start; under
    // max_memory=100M (about 60 MiB beyond it) -read leaves it in the file, as more than a
    // quarter of what may be used, and -mesh ... -write meshes it slab by slab, to the same
    // bytes. (Under AddressSanitizer the resident size means little: outofcore=on instead.)
#if defined(BCCVDB_UNDER_ASAN)
    const std::string limit = "-read big.vdb outofcore=on";
#else
    const std::string limit = "-limit max_memory=100M -read big.vdb";
#endif
    const TempDir dir("ooctool");
    const ToolRun made = runToolWords(dir, "-sphere radius=160 lattice=bcc -write big.vdb");
    ASSERT_EQ(made.exitCode, 0) << made.err;
    const ToolRun whole = runToolWords(dir, "-read big.vdb -mesh method=mmh -write whole.ply");
    ASSERT_EQ(whole.exitCode, 0) << whole.err;
    EXPECT_CONTAINS(whole.out, "wrote whole.ply");
    const ToolRun bounded = runToolWords(dir, limit + " -info -mesh method=mmh -write slabs.ply");
    ASSERT_EQ(bounded.exitCode, 0) << bounded.err;
    EXPECT_CONTAINS(bounded.out, "out of core");
    EXPECT_CONTAINS(bounded.out, "wrote slabs.ply");
    EXPECT_TRUE(readText(dir.file("whole.ply")) == readText(dir.file("slabs.ply"))) << bounded.out;
    // What does not work on a volume left in its file says so, and writes nothing.
    auto expectRefused = [&](const std::string& words, const std::string& part) {
        const ToolRun r = runToolWords(dir, "-read big.vdb outofcore=on " + words);
        EXPECT_NE(r.exitCode, 0) << words;
        EXPECT_CONTAINS(r.err, part);
    };
    expectRefused("-tocart", "out of core");
    expectRefused("-mesh -write m.obj", "PLY");
    expectRefused("-mesh -render m.png", "out of core");
    expectRefused("-write copy.vdb", "out of core");
    EXPECT_FALSE(std::filesystem::exists(dir.file("copy.vdb")));
    expectRefused("-mesh iso=99 -write m.ply", "lies outside the values");
    EXPECT_FALSE(std::filesystem::exists(dir.file("m.ply")));
}

TEST(OutOfCore, TheToolResamplesAGridOverItsMemoryBoundToTheSameVolume)
{
    // Resampled in memory the Cartesian sphere takes about 140 MiB beyond what the tool holds at
    // start (about 40 MiB); under max_memory=110M (it peaks near 89 MiB) -read leaves it in the file and -tobcc ... -write resamples it
    // slab by slab into the file the whole resampling writes. -mesh then meshes that file out of
    // core into the PLY the volume meshed whole gives. (Under AddressSanitizer the resident size
    // means little: outofcore=on instead.)
#if defined(BCCVDB_UNDER_ASAN)
    const std::string limit = "-read c.vdb outofcore=on", radius = "120"; // several reads still
#else
    const std::string limit = "-limit max_memory=110M -read c.vdb", radius = "250";
#endif
    const TempDir dir("ooctobcc");
    ASSERT_EQ(runToolWords(dir, "-sphere radius=" + radius + " lattice=cartesian -write c.vdb").exitCode, 0);
    const ToolRun whole = runToolWords(dir, "-read c.vdb -tobcc -write whole.vdb lattice=bcc -mesh -write whole.ply");
    ASSERT_EQ(whole.exitCode, 0) << whole.err;
    const ToolRun bounded = runToolWords(dir, limit + " -info -tobcc chunk=256 -write slabs.vdb");
    ASSERT_EQ(bounded.exitCode, 0) << bounded.err;
    EXPECT_CONTAINS(bounded.out, "cartesian, out of core in c.vdb");
    EXPECT_CONTAINS(bounded.out, "resampling out of core");
    EXPECT_CONTAINS(bounded.out, "wrote slabs.vdb");
    expectSameVdbFiles<openvdb::FloatGrid>(dir.file("whole.vdb"), dir.file("slabs.vdb"));
    // The volume written stays out of core, in its new file, for -mesh.
    const ToolRun chained = runToolWords(dir, "-read c.vdb outofcore=on -tobcc -write again.vdb -mesh -write slabs.ply");
    ASSERT_EQ(chained.exitCode, 0) << chained.err;
    EXPECT_CONTAINS(chained.out, "out of core, made slab by slab");
    EXPECT_TRUE(readText(dir.file("whole.ply")) == readText(dir.file("slabs.ply"))) << chained.out;
    // What does not work on a grid left in its file says so, and writes nothing.
    auto expectRefused = [&](const std::string& words, const std::string& part) {
        const ToolRun r = runToolWords(dir, "-read c.vdb outofcore=on " + words);
        EXPECT_NE(r.exitCode, 0) << words;
        EXPECT_CONTAINS(r.err, part);
    };
    expectRefused("-mesh -write m.ply", "resample it to a file first");
    expectRefused("-tocart", "only -tobcc ... -write FILE.vdb works on it");
    expectRefused("-write copy.vdb", "only its BCC volume can be written");
    expectRefused("-tobcc -write copy.raw", "written as .vdb");
    expectRefused("-tobcc -write copy.vdb lattice=cartesian", "stays in");
    expectRefused("-tobcc chunk=100 -write copy.vdb", "multiple of 128");
    expectRefused("-tobcc -write c.vdb", "c.vdb");
    const ToolRun inMemory = runToolWords(dir, "-read c.vdb outofcore=off -tobcc chunk=256");
    EXPECT_NE(inMemory.exitCode, 0);
    EXPECT_CONTAINS(inMemory.err, "is in memory and is resampled whole");
    EXPECT_FALSE(std::filesystem::exists(dir.file("copy.vdb")));
    EXPECT_FALSE(std::filesystem::exists(dir.file("copy.raw")));
    EXPECT_FALSE(std::filesystem::exists(dir.file("m.ply")));
    // The input is whole after the refused write over it.
    const ToolRun again = runToolWords(dir, "-read c.vdb -info");
    EXPECT_EQ(again.exitCode, 0) << again.err;
}

// TestBccVdbLeafWriter.cc: a BCC volume's .vdb written a leaf at a time (BccVdbLeafWriter.h)
// reads back, through OpenVDB's own reader, as writeVdb() of the same volume: the same grids,
// metadata, topology, tiles and values; the tiles of a level set filled as OpenVDB's
// signedFloodFill fills them in a whole tree.
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/io/BccVdbLeafWriter.h>
#include <bccvdb/io/VdbIO.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <openvdb/tools/SignedFloodFill.h>

#include <algorithm>
#include <random>

using namespace bccvdb;
using namespace bccvdb::testutil;

namespace {

/// @a v with each leaf's inactive values set to the background and no tiles: what a resampler
/// hands over before the fill.
template <typename TreeT> BccGrid<TreeT> unfilled(const BccGrid<TreeT>& v)
{
    BccGrid<TreeT> out = v.deepCopy();
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        const TreeT& tree = out.grid(l).tree();
        const auto fresh = std::make_shared<TreeT>(tree.background());
        for (auto it = tree.cbeginLeaf(); it; ++it) {
            auto* leaf = new typename TreeT::LeafNodeType(*it);
            for (auto vi = leaf->beginValueOff(); vi; ++vi) vi.setValue(tree.background());
            fresh->addLeaf(leaf);
        }
        out.grid(l).setTree(fresh);
    }
    return out;
}

/// The leaves of @a v handed to a writer in a random order (both lattices mixed).
template <typename TreeT>
void writeLeafByLeaf(const BccGrid<TreeT>& v, const std::string& path, bool fill, unsigned seed)
{
    BccGrid<TreeT> description = v.deepCopy();
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) description.grid(l).tree().clear();
    BccVdbLeafWriter<TreeT> writer(path, description, fill);
    std::vector<std::pair<Lattice, const typename TreeT::LeafNodeType*>> leaves;
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        for (auto it = v.grid(l).tree().cbeginLeaf(); it; ++it) leaves.emplace_back(l, &*it);
    }
    std::shuffle(leaves.begin(), leaves.end(), std::mt19937(seed));
    for (const auto& [l, leaf] : leaves) writer.add(l, std::make_unique<typename TreeT::LeafNodeType>(*leaf));
    EXPECT_EQ(writer.leaves(), leaves.size());
    writer.finish(nullptr);
}

} // namespace

TEST(BccVdbLeafWriter, LevelSetReadsBackAsTheFilledVolume)
{
    // A sphere about the origin meets eight upper nodes and many tiles inside; its leaves
    // unfilled, then filled by the writer, against OpenVDB's fill of the whole trees.
    const TempDir dir("leafwriter");
    BccFloatGrid sphere = createBccLevelSetSphere(40.0, openvdb::Vec3d(0.0), 1.0);
    const BccFloatGrid raw = unfilled(sphere);
    BccFloatGrid reference = raw.deepCopy();
    signedFloodFill(reference);
    writeVdb(dir.file("whole.vdb"), std::vector<BccFloatGrid>{reference});
    writeLeafByLeaf(raw, dir.file("leaves.vdb"), /*fill=*/true, 7);
    expectSameVdbFiles<openvdb::FloatGrid>(dir.file("whole.vdb"), dir.file("leaves.vdb"));
    // bccvdb's reader pairs it as the volume.
    const BccFloatGrid back = readBccVolume(dir.file("leaves.vdb"), "sphere");
    EXPECT_EQ(back.primary().activeVoxelCount(), reference.primary().activeVoxelCount());
    EXPECT_EQ(back.primary().tree().getValue(openvdb::Coord(0)), reference.primary().tree().getValue(openvdb::Coord(0)));
    EXPECT_LT(back.primary().tree().getValue(openvdb::Coord(0)), 0.f);
    // Nothing but the file is left in the folder (the spool is gone).
    EXPECT_EQ(dir.names(), (std::set<std::string>{"whole.vdb", "leaves.vdb"}));
}

TEST(BccVdbLeafWriter, ALevelSetWithANegativeBackgroundIsCodedAgainstTheFilledOne)
{
    // The fill makes the background |b|: the leaves' inactive values must be coded against it.
    const TempDir dir("leafwriter");
    BccFloatGrid sphere = createBccLevelSetSphere(12.0, openvdb::Vec3d(0.0), 1.0);
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        openvdb::FloatTree& t = sphere.grid(l).tree();
        t.root().setBackground(-t.background(), /*updateChildNodes=*/false);
    }
    const BccFloatGrid raw = unfilled(sphere);
    BccFloatGrid reference = raw.deepCopy();
    signedFloodFill(reference);
    EXPECT_GT(reference.primary().background(), 0.f);
    writeVdb(dir.file("whole.vdb"), std::vector<BccFloatGrid>{reference});
    writeLeafByLeaf(raw, dir.file("leaves.vdb"), /*fill=*/true, 5);
    expectSameVdbFiles<openvdb::FloatGrid>(dir.file("whole.vdb"), dir.file("leaves.vdb"));
}

TEST(BccVdbLeafWriter, FogAndDoubleVolumesAsWritten)
{
    const TempDir dir("leafwriter");
    // A fog volume: no fill, inactive values kept as the leaves hold them.
    BccFloatGrid fog = createBccLevelSetSphere(20.0, openvdb::Vec3d(3.5, -2.0, 1.0), 1.0);
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) fog.grid(l).setGridClass(openvdb::GRID_FOG_VOLUME);
    const BccFloatGrid raw = unfilled(fog);
    writeVdb(dir.file("fog_whole.vdb"), std::vector<BccFloatGrid>{raw});
    writeLeafByLeaf(raw, dir.file("fog_leaves.vdb"), /*fill=*/false, 3);
    expectSameVdbFiles<openvdb::FloatGrid>(dir.file("fog_whole.vdb"), dir.file("fog_leaves.vdb"));

    BccDoubleGrid d = createBccLevelSetSphere<openvdb::DoubleTree>(15.0, openvdb::Vec3d(0.25), 0.5);
    const BccDoubleGrid rawD = unfilled(d);
    BccDoubleGrid refD = rawD.deepCopy();
    signedFloodFill(refD);
    VdbOutput out;
    out.bccDouble.push_back(&refD);
    writeVdb(dir.file("d_whole.vdb"), out);
    writeLeafByLeaf(rawD, dir.file("d_leaves.vdb"), /*fill=*/true, 11);
    expectSameVdbFiles<openvdb::DoubleGrid>(dir.file("d_whole.vdb"), dir.file("d_leaves.vdb"));
}

TEST(BccVdbLeafWriter, RefusesWhatItCannotWrite)
{
    const TempDir dir("leafwriter");
    const BccFloatGrid sphere = createBccLevelSetSphere(10.0, openvdb::Vec3d(0.0), 1.0);
    EXPECT_NE(messageOf<openvdb::ValueError>([&] { BccVdbLeafWriter<openvdb::FloatTree> w(dir.file("a.vdb"), sphere, true); })
                  .find("already has leaves"),
        std::string::npos);
    BccFloatGrid empty = sphere.deepCopy();
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) empty.grid(l).tree().clear();
    {
        BccVdbLeafWriter<openvdb::FloatTree> w(dir.file("a.vdb"), empty, true);
        const auto& leaf = *sphere.primary().tree().cbeginLeaf();
        w.add(Lattice::Primary, std::make_unique<openvdb::FloatTree::LeafNodeType>(leaf));
        EXPECT_NE(messageOf<openvdb::ValueError>([&] {
            w.add(Lattice::Primary, std::make_unique<openvdb::FloatTree::LeafNodeType>(leaf));
        }).find("came twice"),
            std::string::npos);
        EXPECT_NE(messageOf<openvdb::ValueError>([&] { w.add(Lattice::Secondary, nullptr); }).find("null"), std::string::npos);
        // Never finished: nothing under the name, no spool left.
    }
    EXPECT_TRUE(dir.names().empty());
    // A target folder that does not exist is refused at once.
    EXPECT_THROW(BccVdbLeafWriter<openvdb::FloatTree>(dir.file("no/such/folder.vdb"), empty, true), openvdb::IoError);
}

// The measurement harness (Measurement.h) that the benchmarks and -compare share: what it
// computes, never how fast anything runs.
#include <bccvdb/analysis/Measurement.h>

#include <openvdb/openvdb.h>

#include <gtest/gtest.h>

using namespace bccvdb;

TEST(Measurement, MedianOfOddAndEvenCounts)
{
    EXPECT_EQ(median({}), 0.0);
    EXPECT_EQ(median({3.0}), 3.0);
    EXPECT_EQ(median({5.0, 1.0, 3.0}), 3.0);
    EXPECT_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);
}

TEST(Measurement, MedianSecondsRunsOnceMoreThanItTimes)
{
    int calls = 0;
    const double t = medianSeconds(4, [&] { ++calls; });
    EXPECT_EQ(calls, 5); // the warm-up is not timed
    EXPECT_GE(t, 0.0);
}

TEST(Measurement, LeafAndMeshBytesCountWhatTheArraysHold)
{
    openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create(0.0f);
    g->tree().setValue(openvdb::Coord(0), 1.0f);
    g->tree().setValue(openvdb::Coord(100), 1.0f);
    EXPECT_EQ(leafBytes(g->tree()), 2u * (512u * 4u + 64u));
    PolygonMesh m;
    m.points.resize(5);
    m.triangles.resize(3);
    m.quads.resize(2);
    EXPECT_EQ(meshBytes(m), 5u * 12u + 3u * 12u + 2u * 16u);
}

TEST(Measurement, TextTableAlignsColumns)
{
    TextTable t({"method", "t ms", "ratio"});
    t.add({"volumeToMesh", "272.9", "1.00"});
    t.add({"mmh", TextTable::cell("%.1f", 104.25), TextTable::cell("%.2f", 0.382)});
    EXPECT_EQ(t.str(),
        "method         t ms  ratio\n"
        "volumeToMesh  272.9   1.00\n"
        "mmh           104.2   0.38\n");
}

TEST(Measurement, PeakResidentGrowthSeesALargeAllocation)
{
    std::vector<char> keep;
    const double mib = peakResidentGrowthMiB([&] { keep.assign(64u << 20, 1); });
    if (mib < 0) GTEST_SKIP() << "this kernel cannot reset the peak resident size";
#ifndef BCCVDB_UNDER_ASAN
    EXPECT_GE(mib, 60.0);
#endif
    EXPECT_LT(mib, 1024.0);
}

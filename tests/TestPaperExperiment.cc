// TestPaperExperiment.cc: Tables 2–4 statistics on hand-made counts whose answers are known.
#include <bccvdb/experiment/PaperExperiment.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace bccvdb;

TEST(PaperExperiment, SummarySkipsIsovaluesWithoutASurfaceAndAveragesTheRest)
{
    SweepCounts mc, mt;
    mc.method = Method::MC;
    mt.method = Method::MT;
    mc.isovalues = mt.isovalues = {0.5, 1.5, 2.5, 3.5};
    mc.cellsIntersected = {10, 20, 0, 5};
    mc.triangles = {20, 40, 0, 10};
    mt.cellsIntersected = {30, 40, 7, 0};
    mt.triangles = {30, 80, 9, 0};
    // Only isovalues 0.5 and 1.5 have a surface on both lattices.
    const MethodSummary s = summarise(mt, mc);
    EXPECT_EQ(s.isovalues, 2);
    EXPECT_DOUBLE_EQ(s.trianglesPerCell, (30.0 / 30 + 80.0 / 40) / 2); // 1.5
    EXPECT_DOUBLE_EQ(s.meanTriangles, (30.0 + 80.0) / 2);
    EXPECT_DOUBLE_EQ(s.meanCells, (30.0 + 40.0) / 2);
    EXPECT_DOUBLE_EQ(s.ratioMean, (1.5 + 2.0) / 2);
    EXPECT_NEAR(s.ratioStd, 0.25, 1e-12); // population deviation of {1.5, 2.0}
    const MethodSummary self = summarise(mc, mc);
    EXPECT_DOUBLE_EQ(self.ratioMean, 1.0);
    EXPECT_DOUBLE_EQ(self.ratioStd, 0.0);
    EXPECT_EQ(self.isovalues, 3);
}

TEST(PaperExperiment, ConventionsMapToTheBoundaryRules)
{
    EXPECT_EQ(bccBoundary(BoundaryConvention::Open), Boundary::AllActive);
    EXPECT_EQ(cartesianBoundary(BoundaryConvention::Open), Boundary::AllActive);
    EXPECT_EQ(bccBoundary(BoundaryConvention::Closed), Boundary::Active);
    EXPECT_EQ(cartesianBoundary(BoundaryConvention::Closed), Boundary::Active);
    EXPECT_EQ(bccBoundary(BoundaryConvention::Paper), Boundary::AllPrimaryActive);
    EXPECT_EQ(cartesianBoundary(BoundaryConvention::Paper), Boundary::AllActive);
    BoundaryConvention c;
    EXPECT_TRUE(parseConvention("paper", c));
    EXPECT_EQ(c, BoundaryConvention::Paper);
    EXPECT_FALSE(parseConvention("papr", c));
}

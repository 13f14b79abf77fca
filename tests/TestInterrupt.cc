// Progress and cancellation (Interrupt.h): every long call reports rising percentages to the
// interrupter, calls start and end once each, and, when told to stop, throws InterruptedError
// and leaves nothing behind (no output, no file, no leak: the sanitizer build checks leaks).
#include "TestUtil.h"

#include <bccvdb/core/Interrupt.h>
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/extract/Sweep.h>
#include <bccvdb/io/MeshIO.h>
#include <bccvdb/io/VdbIO.h>
#include <bccvdb/resample/Resample.h>

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <functional>
#include <mutex>
#include <vector>

using namespace bccvdb;
namespace fs = std::filesystem;

namespace {

/// Records what it is told; asks to stop at its @a stopAt-th poll (never when 0).
struct Recorder : Interrupter {
    explicit Recorder(int stopAt = 0) : stopAt(stopAt) {}
    void start(const char* name) override
    {
        ++starts;
        if (name) names.push_back(name);
    }
    void end() override { ++ends; }
    bool wasInterrupted(int percent) override
    {
        std::lock_guard<std::mutex> lock(mutex);
        percents.push_back(percent);
        return stopAt > 0 && int(percents.size()) >= stopAt;
    }
    int stopAt;
    std::atomic<int> starts{0}, ends{0};
    std::vector<std::string> names;
    std::mutex mutex;
    std::vector<int> percents;
};

bool identical(const PolygonMesh& a, const PolygonMesh& b)
{
    return a.points == b.points && a.triangles == b.triangles && a.quads == b.quads;
}

/// One thread's percentages rise from the first stage to at least 90 and never fall.
void expectRising(const Recorder& r, const std::string& what)
{
    ASSERT_FALSE(r.percents.empty()) << what;
    int last = -1, top = -1;
    for (int p : r.percents) {
        if (p < 0) continue;
        EXPECT_GE(p, last) << what;
        EXPECT_LE(p, 100) << what;
        last = p;
        top = std::max(top, p);
    }
    EXPECT_GE(top, 90) << what;
    EXPECT_EQ(r.starts.load(), 1) << what;
    EXPECT_EQ(r.ends.load(), 1) << what;
}

const BccFloatGrid& sphere()
{
    static const BccFloatGrid g = createBccLevelSetSphere<openvdb::FloatTree>(40.0, openvdb::Vec3d(0.0), 1.0, 3.0);
    return g;
}

} // namespace

TEST(Interrupt, ExtractionReportsRisingProgressAndGivesTheSameMesh)
{
    for (Method m : {Method::MT, Method::MMH}) {
        Recorder r;
        ExtractionOptions o;
        o.threads = 1;
        o.interrupter = &r;
        const ExtractionResult got = extractIsosurface(sphere(), 0.0, m, o);
        expectRising(r, methodName(m));
        EXPECT_TRUE(identical(got.mesh, extractIsosurface(sphere(), 0.0, m))) << methodName(m);
        ASSERT_EQ(r.names.size(), 1u);
        EXPECT_NE(r.names[0].find(std::string("meshing with ") + methodName(m)), std::string::npos) << r.names[0];
    }
}

TEST(Interrupt, EveryLongCallStopsWhenAskedAndEndsOnce)
{
    const BccFloatGrid& bcc = sphere();
    const openvdb::FloatGrid::Ptr cart = resampleToCartesian(bcc);
    const PolygonMesh mesh = extractIsosurface(bcc, 0.0, Method::MMH);
    testutil::TempDir dir("interrupt");
    const std::string target = dir.file("mesh.ply");
    struct Call {
        const char* name;
        std::function<void(Interrupter*, int threads)> run;
    };
    const std::vector<Call> calls = {
        {"extract mt", [&](Interrupter* i, int t) {
             ExtractionOptions o;
             o.interrupter = i;
             o.threads = t;
             (void)extractIsosurface(bcc, 0.0, Method::MT, o);
         }},
        {"marching cubes", [&](Interrupter* i, int t) {
             ExtractionOptions o;
             o.interrupter = i;
             o.threads = t;
             (void)marchingCubes(*cart, 0.0, o);
         }},
        {"sweep", [&](Interrupter* i, int t) {
             ExtractionOptions o;
             o.interrupter = i;
             o.threads = t;
             (void)sweepIsovalues(bcc, Method::MMO, {-1.0, 0.0, 1.0}, o);
         }},
        {"to BCC", [&](Interrupter* i, int t) {
             ResampleOptions o;
             o.interrupter = i;
             o.threaded = t != 1;
             (void)resampleToBcc(*cart, o);
         }},
        {"to Cartesian", [&](Interrupter* i, int t) {
             ResampleOptions o;
             o.interrupter = i;
             o.threaded = t != 1;
             (void)resampleToCartesian(bcc, o);
         }},
        {"write mesh", [&](Interrupter* i, int) { writeMesh(target, mesh, MeshFormat::PlyAscii, {}, {}, i); }},
        {"write vdb", [&](Interrupter* i, int) {
             VdbOutput out;
             out.bcc.push_back(&bcc);
             writeVdb(target, out, {}, i);
         }},
    };
    for (const Call& c : calls) {
        for (int threads : {1, 2}) {
            // Uninterrupted: how many polls the call makes in this configuration (the threaded
            // loops may split their work into fewer pieces than the serial ones).
            Recorder all;
            c.run(&all, threads);
            if (threads == 1) expectRising(all, c.name);
            const int polls = int(all.percents.size());
            ASSERT_GE(polls, 2) << c.name << ", " << threads << " thread(s)";
            // Stopped at the first poll, half-way and at the last (on two threads only early:
            // how the work splits, and so how often it polls, varies from run to run).
            const std::vector<int> stops = threads == 1 ? std::vector<int>{1, std::max(1, polls / 2), polls}
                                                        : std::vector<int>{1, 2};
            for (int stopAt : stops) {
                fs::remove(target);
                Recorder r(stopAt);
                EXPECT_THROW(c.run(&r, threads), InterruptedError) << c.name << " stopped at poll " << stopAt;
                EXPECT_EQ(r.starts.load(), 1) << c.name;
                EXPECT_EQ(r.ends.load(), 1) << c.name << ": end() is called on the way out too";
                EXPECT_FALSE(fs::exists(target)) << c.name << ": an interrupted write left its target";
                EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()), 0)
                    << c.name << ": an interrupted write left a temporary";
            }
        }
    }
}

TEST(Interrupt, ProgressWithoutAnInterrupterDoesNothing)
{
    Progress p(nullptr, "nothing");
    EXPECT_FALSE(p.active());
    p.beginStage(0.0, 1.0, 10);
    for (int i = 0; i < 20; ++i) EXPECT_NO_THROW(p.advance());
    EXPECT_NO_THROW(p.check());
}

TEST(Interrupt, ProgressPollsOncePerPermilleAndMapsStagesOntoTheWhole)
{
    Recorder r;
    {
        Progress p(&r, "stages");
        p.beginStage(0.0, 0.5, 4);
        for (int i = 0; i < 4; ++i) p.advance();
        p.beginStage(0.5, 1.0, 1000000);
        for (int i = 0; i < 1000000; ++i) p.advance();
    }
    // 0, 12, 25, 37, 50 from the first stage; then one poll per permille up to 1000.
    EXPECT_LE(r.percents.size(), 1001u + 5u);
    EXPECT_EQ(r.percents.front(), 0);
    EXPECT_EQ(r.percents.back(), 100);
    EXPECT_TRUE(std::is_sorted(r.percents.begin(), r.percents.end()));
    EXPECT_EQ(r.ends.load(), 1);
}

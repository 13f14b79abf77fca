// SampleSnap.cc: snapping crossings onto samples (SampleSnap.h).
#include "SampleSnap.h"

#include "HugePages.h"
#include "ParallelCollect.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <limits>
#include <type_traits>

namespace bccvdb {
namespace detail {

namespace {

/// A crossing lying within snap of an end of its edge: the end (samplePointKey), the distance as
/// a fraction of the edge's length, and the crossing's point.
struct ViolatedSample {
    std::uint64_t sample = 0;
    double fraction = 0.0;
    std::uint32_t point = 0;
    bool operator<(const ViolatedSample& o) const
    {
        if (sample != o.sample) return sample < o.sample;
        return fraction != o.fraction ? fraction < o.fraction : point < o.point;
    }
};

/// A warped sample and where it went.
struct Warped {
    std::uint64_t sample;
    openvdb::Vec3s position;
};

/// The warped samples by key: open addressing over a power-of-two table at most half full, so
/// that finding each point's two ends costs a probe or two rather than a binary search.
class WarpedTable
{
public:
    /// Built in parallel: a slot is claimed by compare-and-swap, and as the keys are distinct the
    /// table finds each whatever the order of the claims.
    explicit WarpedTable(const std::vector<Warped>& warped) : mWarped(warped)
    {
        size_t capacity = 16;
        mShift = 60;
        while (capacity < 2 * warped.size()) {
            capacity *= 2;
            --mShift;
        }
        mMask = capacity - 1;
        mSlots.reset(new std::atomic<std::uint32_t>[capacity]);
        adviseHugePages(mSlots.get(), capacity * sizeof(std::atomic<std::uint32_t>));
        tbb::parallel_for(tbb::blocked_range<size_t>(0, capacity, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t s = r.begin(); s < r.end(); ++s) mSlots[s].store(kEmpty, std::memory_order_relaxed);
        });
        tbb::parallel_for(tbb::blocked_range<size_t>(0, warped.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                for (size_t s = slotOf(warped[i].sample);; s = (s + 1) & mMask) {
                    std::uint32_t expected = kEmpty;
                    if (mSlots[s].compare_exchange_strong(expected, std::uint32_t(i), std::memory_order_relaxed)) break;
                }
            }
        });
    }
    const Warped* find(std::uint64_t key) const
    {
        for (size_t s = slotOf(key);; s = (s + 1) & mMask) {
            const std::uint32_t i = mSlots[s].load(std::memory_order_relaxed);
            if (i == kEmpty) return nullptr;
            if (mWarped[i].sample == key) return &mWarped[i];
        }
    }

private:
    static constexpr std::uint32_t kEmpty = std::numeric_limits<std::uint32_t>::max();
    /// Fibonacci hashing: the top bits of the product, which every bit of the key reaches (the
    /// lattice bit and each coordinate), so that neighbouring samples spread over the table.
    size_t slotOf(std::uint64_t key) const { return size_t((key * 0x9E3779B97F4A7C15ull) >> mShift); }
    const std::vector<Warped>& mWarped;
    std::unique_ptr<std::atomic<std::uint32_t>[]> mSlots;
    size_t mMask = 0;
    int mShift = 60; ///< 64 - log2(capacity)
};

} // namespace

SnapRecords::SnapRecords(size_t points, Start start)
{
    static_assert(std::is_trivially_default_constructible<Crossing>::value, "records are made unwritten");
    crossings.allocate(points);
    if (start == Start::Halfway) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, points, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t p = r.begin(); p < r.end(); ++p) crossings[p] = {{{0, 0}}, 0.5};
        });
    }
}

SampleWeldStats snapPointsToSamples(PolygonMesh& mesh, SnapRecords&& records,
    const openvdb::math::Transform& xform, double snap, SampleWeldTrace* trace)
{
    if (trace) *trace = SampleWeldTrace();
    const Buffer<SnapRecords::Crossing>& crossings = records.crossings;
    // The violations: each crossing within snap of an end violates that end (one at most, as
    // snap < 0.5).
    std::vector<ViolatedSample> violated = parallelCollect<ViolatedSample>(crossings.size(),
        [&](size_t p) { return crossings[p].t < snap || crossings[p].t > 1.0 - snap ? 1 : 0; },
        [&](size_t p, ViolatedSample* o) {
            const SnapRecords::Crossing& c = crossings[p];
            if (c.t < snap) *o++ = {c.ends[0], c.t, std::uint32_t(p)};
            else if (c.t > 1.0 - snap) *o++ = {c.ends[1], 1.0 - c.t, std::uint32_t(p)};
            return o;
        });
    if (violated.empty()) return SampleWeldStats();
    // The warped samples, each with its nearest violating crossing's position (ties: the lower
    // point index, so that the result does not depend on the threads).
    tbb::parallel_sort(violated.begin(), violated.end());
    auto firstOfSample = [&](size_t i) { return i == 0 || violated[i].sample != violated[i - 1].sample; };
    std::vector<Warped> warped = parallelCollect<Warped>(violated.size(), [&](size_t i) { return firstOfSample(i) ? 1 : 0; },
        [&](size_t i, Warped* o) {
            if (firstOfSample(i)) *o++ = {violated[i].sample, mesh.points[violated[i].point]};
            return o;
        });
    std::vector<ViolatedSample>().swap(violated); // (= {} would keep the capacity)
    std::unique_ptr<const WarpedTable> table(new WarpedTable(warped));

    // Every crossing on an edge that ends at a warped sample moves there (the nearer, if both ends
    // are warped): each warped sample's points, counted, and the lowest of them.
    constexpr std::uint32_t kNone = SampleGroups::kNone;
    const size_t nw = warped.size();
    std::vector<std::uint32_t> to;
    resizeForWriting(to, crossings.size());
    std::unique_ptr<std::atomic<std::uint32_t>[]> count(new std::atomic<std::uint32_t>[nw]), lowest(new std::atomic<std::uint32_t>[nw]);
    tbb::parallel_for(size_t(0), nw, [&](size_t w) {
        count[w].store(0, std::memory_order_relaxed);
        lowest[w].store(kNone, std::memory_order_relaxed);
    });
    tbb::parallel_for(tbb::blocked_range<size_t>(0, crossings.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p < r.end(); ++p) {
            const Warped* a = table->find(crossings[p].ends[0]);
            const Warped* b = table->find(crossings[p].ends[1]);
            const openvdb::Vec3s here = mesh.points[p];
            if (a && b && (b->position - here).lengthSqr() < (a->position - here).lengthSqr()) a = b;
            const Warped* w = a ? a : b;
            if (!w) {
                to[p] = kNone;
                continue;
            }
            const std::uint32_t i = std::uint32_t(w - warped.data());
            to[p] = i;
            count[i].fetch_add(1, std::memory_order_relaxed);
            std::uint32_t low = lowest[i].load(std::memory_order_relaxed);
            while (std::uint32_t(p) < low && !lowest[i].compare_exchange_weak(low, std::uint32_t(p), std::memory_order_relaxed)) {
            }
        }
    });
    // The samples with several points are the weld's groups, in the samples' order; a lone point
    // moves to its sample now.
    SampleGroups groups;
    std::vector<std::uint32_t> groupOfWarped = hugeVector<std::uint32_t>(nw, kNone);
    const std::vector<std::uint32_t> warpedOfGroup =
        parallelPack(nw, [&](size_t w) { return count[w].load(std::memory_order_relaxed) > 1; });
    {
        const std::vector<std::uint32_t>& several = warpedOfGroup;
        groups.first.resize(several.size());
        groups.size.resize(several.size());
        groups.position.resize(several.size());
        tbb::parallel_for(size_t(0), several.size(), [&](size_t g) {
            const std::uint32_t w = several[g];
            groupOfWarped[w] = std::uint32_t(g);
            groups.first[g] = lowest[w].load(std::memory_order_relaxed);
            groups.size[g] = count[w].load(std::memory_order_relaxed);
            groups.position[g] = warped[w].position;
        });
    }
    count.reset();
    lowest.reset();
    resizeForWriting(groups.groupOfPoint, crossings.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, crossings.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p < r.end(); ++p) {
            const std::uint32_t w = to[p];
            const std::uint32_t g = w == kNone ? kNone : groupOfWarped[w];
            groups.groupOfPoint[p] = g;
            if (w != kNone && g == kNone) mesh.points[p] = warped[w].position;
        }
    });
    std::vector<std::uint32_t>().swap(to);
    std::vector<std::uint32_t>().swap(groupOfWarped);
    table.reset();
    // A point of an undone merge stays at its own crossing, unless that is exactly its warped
    // sample's position and the sample itself: then a little way along its edge, as the weld does
    // for such points. Those are found now, so that the records go before the weld.
    struct Apart {
        std::uint32_t point;
        openvdb::Vec3s position;
    };
    // Whether each group's warped position is its sample's own (a crossing exactly at it), once
    // a group; then the points there.
    std::vector<std::uint8_t> atSample(groups.first.size());
    tbb::parallel_for(size_t(0), groups.first.size(), [&](size_t g) {
        const openvdb::Vec3d sample = xform.indexToWorld(samplePointIndexPosition(warped[warpedOfGroup[g]].sample));
        atSample[g] = openvdb::Vec3s(float(sample.x()), float(sample.y()), float(sample.z())) == groups.position[g];
    });
    auto isExact = [&](size_t p) {
        const std::uint32_t g = groups.groupOfPoint[p];
        return g != kNone && atSample[g] && mesh.points[p] == groups.position[g];
    };
    const std::vector<Apart> exact = parallelCollect<Apart>(crossings.size(), [&](size_t p) { return isExact(p) ? 1 : 0; },
        [&](size_t p, Apart* o) {
            if (!isExact(p)) return o;
            const std::uint64_t key = warped[warpedOfGroup[groups.groupOfPoint[p]]].sample;
            const std::uint64_t other = crossings[p].ends[0] == key ? crossings[p].ends[1] : crossings[p].ends[0];
            *o++ = {std::uint32_t(p), apartFromSample(xform.indexToWorld(samplePointIndexPosition(key)),
                                          xform.indexToWorld(samplePointIndexPosition(other)))};
            return o;
        });
    records = SnapRecords();
    std::vector<Warped>().swap(warped);
    return weldSampleGroups(mesh, groups,
        [&](std::uint32_t, std::uint32_t, std::uint32_t p) {
            const auto it = std::lower_bound(exact.begin(), exact.end(), p,
                [](const Apart& a, std::uint32_t q) { return a.point < q; });
            return it != exact.end() && it->point == p ? it->position : mesh.points[p];
        },
        trace);
}

} // namespace detail
} // namespace bccvdb

// SampleSnap.cc: snapping crossings onto samples (SampleSnap.h).
#include "SampleSnap.h"

#include "HugePages.h"
#include "ParallelCollect.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <limits>
#include <type_traits>
#include <utility>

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

/// A warped sample and its nearest violating crossing.
struct Warped {
    std::uint64_t sample;
    std::uint32_t nearest;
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

SnapRecords::SnapRecords(size_t points)
{
    crossings.allocate(points);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, points, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p < r.end(); ++p) crossings[p] = {{{0, 0}}, 0.5};
    });
}

SampleWeldStats weldWarpedPoints(PolygonMesh& mesh, WarpTargets&& targets, SampleWeldTrace* trace)
{
    if (trace) *trace = SampleWeldTrace();
    constexpr std::uint32_t kNone = SampleGroups::kNone;
    const size_t np = mesh.points.size();
    std::vector<std::uint32_t>& nearest = targets.nearest;
    // Each warped sample's points merge into its nearest crossing, which lies at the warped
    // position already: the nearest crossings are the groups' representatives. First, which of
    // them another point goes to (a warped sample whose only point is its nearest crossing is no
    // group; the flags are relaxed stores of one value, so their order does not matter), and the
    // points whose nearest crossing went to its edge's other end: that end's warped position is
    // exactly as near (a tie of float distances), the two warped samples lie at one position,
    // and their points make one group, represented by the end of the chain.
    std::unique_ptr<std::atomic<std::uint8_t>[]> joined(new std::atomic<std::uint8_t>[np]);
    adviseHugePages(joined.get(), np);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, np, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p < r.end(); ++p) joined[p].store(0, std::memory_order_relaxed);
    });
    tbb::enumerable_thread_specific<std::vector<std::uint32_t>> chained;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, np, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p < r.end(); ++p) {
            const std::uint32_t q = nearest[p];
            if (q == kNone || q == p) continue;
            joined[q].store(1, std::memory_order_relaxed);
            if (nearest[q] != q) chained.local().push_back(std::uint32_t(p));
        }
    });
    {
        // (Resolved from the targets as they were, then written.)
        std::vector<std::pair<std::uint32_t, std::uint32_t>> resolved;
        size_t n = 0;
        for (const auto& local : chained) n += local.size();
        resolved.reserve(n);
        for (const auto& local : chained) {
            for (std::uint32_t p : local) {
                std::uint32_t r = nearest[p];
                for (int step = 0; step < 64 && r != kNone && nearest[r] != r; ++step) r = nearest[r];
                if (r != kNone && nearest[r] != r) r = kNone; // (no end found: left as it is made)
                resolved.emplace_back(p, r);
            }
        }
        for (const auto& m : resolved) {
            nearest[m.first] = m.second;
            if (m.second != kNone) joined[m.second].store(1, std::memory_order_relaxed);
        }
    }
    tbb::parallel_for(tbb::blocked_range<size_t>(0, np, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p < r.end(); ++p) {
            if (nearest[p] == p && !joined[p].load(std::memory_order_relaxed)) nearest[p] = kNone;
        }
    });
    joined.reset();
    SampleGroups groups;
    groups.into = std::move(nearest);
    const std::vector<WarpTargets::Apart>& exact = targets.exact;
    return weldSampleGroups(mesh, std::move(groups),
        [&](std::uint32_t, std::uint32_t, std::uint32_t p) {
            const auto it = std::lower_bound(exact.begin(), exact.end(), p,
                [](const WarpTargets::Apart& a, std::uint32_t q) { return a.point < q; });
            return it != exact.end() && it->point == p ? it->position : mesh.points[p];
        },
        trace);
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
    // The warped samples, each with its nearest violating crossing (ties: the lower point index,
    // so that the result does not depend on the threads).
    tbb::parallel_sort(violated.begin(), violated.end());
    auto firstOfSample = [&](size_t i) { return i == 0 || violated[i].sample != violated[i - 1].sample; };
    std::vector<Warped> warped = parallelCollect<Warped>(violated.size(), [&](size_t i) { return firstOfSample(i) ? 1 : 0; },
        [&](size_t i, Warped* o) {
            if (firstOfSample(i)) *o++ = {violated[i].sample, violated[i].point};
            return o;
        });
    std::vector<ViolatedSample>().swap(violated); // (= {} would keep the capacity)
    std::unique_ptr<const WarpedTable> table(new WarpedTable(warped));

    // Every crossing on an edge that ends at a warped sample moves there (the nearer, if both ends
    // are warped); a crossing exactly at its warped sample is kept apart along its edge.
    WarpTargets targets;
    resizeForWriting(targets.nearest, crossings.size());
    auto atSample = [&](std::uint64_t key) {
        const openvdb::Vec3d sample = xform.indexToWorld(samplePointIndexPosition(key));
        return openvdb::Vec3s(float(sample.x()), float(sample.y()), float(sample.z()));
    };
    auto target = [&](size_t p) -> const Warped* {
        const Warped* a = table->find(crossings[p].ends[0]);
        const Warped* b = table->find(crossings[p].ends[1]);
        const openvdb::Vec3s here = mesh.points[p];
        if (a && b && (mesh.points[b->nearest] - here).lengthSqr() < (mesh.points[a->nearest] - here).lengthSqr()) a = b;
        return a ? a : b;
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(0, crossings.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p < r.end(); ++p) {
            const Warped* w = target(p);
            targets.nearest[p] = w ? w->nearest : SampleGroups::kNone;
        }
    });
    // (The sample is found again only for a point at its nearest crossing's position.)
    auto exactAt = [&](size_t p) -> const Warped* {
        const std::uint32_t q = targets.nearest[p];
        if (q == SampleGroups::kNone || mesh.points[p] != mesh.points[q]) return nullptr;
        const Warped* w = target(p);
        return mesh.points[p] == atSample(w->sample) ? w : nullptr;
    };
    targets.exact = parallelCollect<WarpTargets::Apart>(crossings.size(), [&](size_t p) { return exactAt(p) ? 1 : 0; },
        [&](size_t p, WarpTargets::Apart* o) {
            const Warped* w = exactAt(p);
            if (!w) return o;
            const std::uint64_t other = crossings[p].ends[0] == w->sample ? crossings[p].ends[1] : crossings[p].ends[0];
            *o++ = {std::uint32_t(p), apartFromSample(xform.indexToWorld(samplePointIndexPosition(w->sample)),
                                          xform.indexToWorld(samplePointIndexPosition(other)))};
            return o;
        });
    table.reset();
    std::vector<Warped>().swap(warped);
    records = SnapRecords();
    return weldWarpedPoints(mesh, std::move(targets), trace);
}

} // namespace detail
} // namespace bccvdb

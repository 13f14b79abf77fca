// SampleWeld.cc: one point per sample where the surface passes through samples (SampleWeld.h).
#include "SampleWeld.h"

#include "HugePages.h"
#include "ParallelCollect.h"

#include <bccvdb/core/MemoryBudget.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <limits>
#include <memory>
#include <string>

namespace bccvdb {
namespace detail {

namespace {

/// A triangle's corners in ascending order, its orientation's parity and its index: sorting
/// these puts the triangles on the same three points together.
struct CornerSet {
    std::array<std::uint32_t, 3> corners;
    bool odd = false; ///< the sorting took an odd permutation
    std::uint32_t triangle = 0;
    bool operator<(const CornerSet& o) const
    {
        if (corners[0] != o.corners[0]) return corners[0] < o.corners[0];
        if (corners[1] != o.corners[1]) return corners[1] < o.corners[1];
        if (corners[2] != o.corners[2]) return corners[2] < o.corners[2];
        return triangle < o.triangle;
    }
};

CornerSet cornerSet(const openvdb::Vec3I& t, std::uint32_t index)
{
    CornerSet c{{t[0], t[1], t[2]}, false, index};
    auto order = [&](int i, int j) {
        if (c.corners[size_t(i)] > c.corners[size_t(j)]) {
            std::swap(c.corners[size_t(i)], c.corners[size_t(j)]);
            c.odd = !c.odd;
        }
    };
    order(0, 1);
    order(1, 2);
    order(0, 1);
    return c;
}

/// A triangle around a point, as its two other corners in the triangle's order.
using FarEdge = std::pair<std::uint32_t, std::uint32_t>;

/// What the triangles around a point make of it, from their far edges.
enum class FanShape {
    Cycle, ///< one closed fan: an interior point of a 2-manifold
    Chain, ///< one open fan: a point on the boundary of a 2-manifold
    Other  ///< anything else: several fans, or an edge used twice the same way
};

/// The shape of the fan whose far edges are [@a first, @a last) (sorted here, in place): a
/// single cycle, each neighbour once as a start and once as an end (then every edge at the point
/// has two triangles, traversed once each way), or a single chain (the same, but for the two
/// ends of the chain, which are boundary edges).
FanShape fanShape(FarEdge* first, FarEdge* last)
{
    const size_t n = size_t(last - first);
    if (n == 0) return FanShape::Other;
    std::sort(first, last);
    for (const FarEdge* e = first + 1; e != last; ++e) {
        if (e->first == (e - 1)->first) return FanShape::Other; // a neighbour starts two far edges
    }
    auto next = [&](std::uint32_t a) -> const FarEdge* {
        const FarEdge* it = std::lower_bound(first, last, FarEdge(a, 0));
        return it != last && it->first == a ? it : nullptr;
    };
    // A chain starts at the one neighbour that ends no far edge.
    std::uint32_t begin = first->first;
    size_t ends = 0;
    {
        // On the stack for the usual fans (a dozen triangles), so that checking millions of them
        // allocates nothing.
        constexpr size_t kOnStack = 64;
        std::array<std::uint32_t, kOnStack> stack;
        std::vector<std::uint32_t> heap;
        std::uint32_t* seconds = stack.data();
        if (n > kOnStack) {
            heap.resize(n);
            seconds = heap.data();
        }
        for (size_t i = 0; i < n; ++i) seconds[i] = first[i].second;
        std::sort(seconds, seconds + n);
        if (std::adjacent_find(seconds, seconds + n) != seconds + n) return FanShape::Other;
        for (const FarEdge* e = first; e != last; ++e) {
            if (!std::binary_search(seconds, seconds + n, e->first)) {
                begin = e->first;
                ++ends;
            }
        }
    }
    if (ends > 1) return FanShape::Other;
    size_t steps = 0;
    std::uint32_t a = begin;
    do {
        const FarEdge* e = next(a);
        if (!e) break;
        a = e->second;
        ++steps;
    } while (a != begin && steps <= n);
    if (steps != n) return FanShape::Other;
    if (ends == 0) return a == begin && n >= 3 ? FanShape::Cycle : FanShape::Other;
    return FanShape::Chain;
}

} // namespace

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

/// The far edges of the triangles around each of a set of points (the fan centres), gathered
/// in parallel: centre i's far edges are far[start[i], start[i + 1]), in no particular order
/// (fanShape() sorts them, so nothing downstream depends on it).
class Fans
{
public:
    /// @param what  what the memory is for, in the messages of the checks against the bound
    Fans(size_t points, const std::string& what) : mSlot(new std::atomic<std::uint32_t>[points]), mWhat(what)
    {
        adviseHugePages(mSlot.get(), points * sizeof(std::atomic<std::uint32_t>));
        tbb::parallel_for(size_t(0), points, [&](size_t p) { mSlot[p].store(kNone, std::memory_order_relaxed); });
        mPoints = points;
    }

    /// Gather the fans of the points that @a forCentres names, over every triangle that
    /// @a forAll visits. @a forCentres takes a function of a point and calls it on each centre
    /// (repeats allowed), @a forAll a function of a triangle and calls it on each; both may call
    /// in parallel.
    template<typename CentresFn, typename AllFn>
    void gather(const CentresFn& forCentres, const AllFn& forAll)
    {
        constexpr std::uint32_t kMarked = kNone - 1;
        forCentres([&](std::uint32_t p) { mSlot[p].store(kMarked, std::memory_order_relaxed); });
        centres = parallelPack(mPoints, [&](size_t p) { return mSlot[p].load(std::memory_order_relaxed) == kMarked; });
        tbb::parallel_for(size_t(0), centres.size(), [&](size_t i) {
            mSlot[centres[i]].store(std::uint32_t(i), std::memory_order_relaxed);
        });
        checkAllocation(saturatingMul(centres.size() + 1, sizeof(std::atomic<std::uint32_t>) + sizeof(std::uint32_t)), mWhat);
        std::unique_ptr<std::atomic<std::uint32_t>[]> count(new std::atomic<std::uint32_t>[centres.size() + 1]);
        adviseHugePages(count.get(), (centres.size() + 1) * sizeof(std::atomic<std::uint32_t>));
        tbb::parallel_for(size_t(0), centres.size() + 1, [&](size_t i) { count[i].store(0, std::memory_order_relaxed); });
        forAll([&](const openvdb::Vec3I& tri) {
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t s = mSlot[tri[k]].load(std::memory_order_relaxed);
                if (s != kNone) count[s + 1].fetch_add(1, std::memory_order_relaxed);
            }
        });
        reserveHuge(start, centres.size() + 1);
        start.resize(centres.size() + 1);
        start[0] = 0;
        for (size_t i = 0; i < centres.size(); ++i) {
            start[i + 1] = start[i] + count[i + 1].load(std::memory_order_relaxed);
            count[i].store(start[i], std::memory_order_relaxed); // now each centre's fill cursor
        }
        if (far.capacity() < start.back()) checkAllocation(saturatingMul(start.back(), sizeof(FarEdge)), mWhat);
        reserveHuge(far, start.back());
        far.resize(start.back());
        forAll([&](const openvdb::Vec3I& tri) {
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t s = mSlot[tri[k]].load(std::memory_order_relaxed);
                if (s != kNone) far[count[s].fetch_add(1, std::memory_order_relaxed)] = {tri[(k + 1) % 3], tri[(k + 2) % 3]};
            }
        });
        tbb::parallel_for(size_t(0), centres.size(), [&](size_t i) {
            mSlot[centres[i]].store(kNone, std::memory_order_relaxed);
        });
    }

    std::vector<std::uint32_t> centres; ///< ascending
    std::vector<std::uint32_t> start;   ///< centres.size() + 1 offsets into far
    std::vector<FarEdge> far;

private:
    std::unique_ptr<std::atomic<std::uint32_t>[]> mSlot; ///< each point's place among the centres
    size_t mPoints = 0;
    std::string mWhat;
};

} // namespace

SampleWeldStats weldPointsAtSamples(PolygonMesh& mesh, std::vector<SamplePoint>& atSamples, SampleWeldTrace* trace)
{
    SampleWeldStats st;
    if (trace) *trace = SampleWeldTrace();
    if (atSamples.empty()) return st;
    const size_t np = mesh.points.size(), nt = mesh.triangles.size();
    tbb::parallel_sort(atSamples.begin(), atSamples.end());

    // The samples with several points: [begin, end) of atSamples; the first point stays.
    struct Group {
        size_t begin, end;
    };
    std::vector<Group> groups;
    for (size_t i = 0; i < atSamples.size();) {
        size_t j = i + 1;
        while (j < atSamples.size() && atSamples[j].sample == atSamples[i].sample) ++j;
        if (j - i > 1) groups.push_back({i, j});
        i = j;
    }
    if (groups.empty()) return st; // every sample's point was alone: nothing coincides
    // The weld's tables are checked against the bound as their sizes become known: first those
    // per point (its group, its place among the fans' centres, whether it lay on the surface's
    // boundary, its new index) and per triangle (whether a merge can change it, whether it stays).
    const std::string what = "welding the points that lie on samples (" + std::to_string(np) + " points)";
    checkAllocation(saturatingAdd(saturatingMul(np, 3 * sizeof(std::uint32_t) + 1), saturatingMul(nt, 2)), what);
    std::vector<std::uint32_t> groupOfPoint = hugeVector<std::uint32_t>(np, kNone);
    tbb::parallel_for(size_t(0), groups.size(), [&](size_t g) {
        for (size_t k = groups[g].begin; k < groups[g].end; ++k) groupOfPoint[atSamples[k].point] = std::uint32_t(g);
    });
    std::vector<std::uint8_t> active(groups.size(), 1);
    auto target = [&](std::uint32_t p) {
        const std::uint32_t g = groupOfPoint[p];
        return g != kNone && active[g] ? atSamples[groups[g].begin].point : p;
    };

    // The triangles a merge can change (a corner in a group), with their corners as made.
    std::vector<std::uint8_t> isAffected = hugeVector<std::uint8_t>(nt);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nt, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t t = r.begin(); t < r.end(); ++t) {
            const openvdb::Vec3I& tri = mesh.triangles[t];
            isAffected[t] = groupOfPoint[tri[0]] != kNone || groupOfPoint[tri[1]] != kNone || groupOfPoint[tri[2]] != kNone;
        }
    });
    const std::vector<std::uint32_t> affected = parallelPack(nt, [&](size_t t) { return isAffected[t] != 0; });
    // Then per triangle that a merge can change: its corners as made and as merged, a keep flag
    // and a corner set (the fans are checked when they are gathered, Fans::gather).
    checkAllocation(saturatingMul(affected.size(), 2 * sizeof(openvdb::Vec3I) + 1 + sizeof(CornerSet)), what);
    std::vector<openvdb::Vec3I> original = hugeVector<openvdb::Vec3I>(affected.size());
    std::vector<openvdb::Vec3I> merged = hugeVector<openvdb::Vec3I>(affected.size());
    tbb::parallel_for(size_t(0), affected.size(), [&](size_t i) { original[i] = mesh.triangles[affected[i]]; });
    std::vector<std::uint8_t> keep = hugeVector<std::uint8_t>(affected.size());

    // Visitors over triangles for Fans::gather, in parallel.
    auto forEach = [](size_t n, auto&& fn) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) fn(i);
        });
    };
    auto unaffected = [&](auto&& fn) {
        forEach(nt, [&](size_t t) {
            if (!isAffected[t]) fn(mesh.triangles[t]);
        });
    };
    auto asMade = [&](auto&& fn) {
        unaffected(fn);
        forEach(affected.size(), [&](size_t i) { fn(original[i]); });
    };
    auto asMerged = [&](auto&& fn) {
        unaffected(fn);
        forEach(affected.size(), [&](size_t i) {
            if (keep[i]) fn(merged[i]);
        });
    };
    // The corners of the affected triangles as merged: the points whose fans a merge can change.
    auto mergedCorners = [&](auto&& mark) {
        forEach(affected.size(), [&](size_t i) {
            for (int k = 0; k < 3; ++k) mark(merged[i][k]);
        });
    };

    // Where the extractor's surface has a boundary (it meets the edge of the data), a point on it
    // has an open fan, and a merge there may keep one. Whether a point lay on the boundary before
    // any merge (its fan as made was open), and whether a group holds such a point, is asked only
    // of the points whose merged fans are open, and worked out then: on a closed surface that
    // is none, and the fans as made are never gathered.
    enum : std::uint8_t { kUnknown = 0, kInterior = 1, kBoundary = 2 };
    std::vector<std::uint8_t> onBoundary = hugeVector<std::uint8_t>(np, kUnknown);
    std::vector<std::uint8_t> groupOnBoundary(groups.size(), kUnknown);
    Fans fans(np, what);
    std::unique_ptr<Fans> madeFans; // the fans as made, of the points asked about
    std::vector<FanShape> shapes;

    // Merge every group, check the surface stays a closed 2-manifold around every point the
    // merge touched, undo the groups where it does not, and repeat until nothing fails (at
    // worst every merge is undone, giving back the extractor's manifold mesh). Each round
    // decides from the groups as they were at its start, so the result does not depend on the
    // order in which the fans are checked.
    std::vector<CornerSet> sets;
    tbb::enumerable_thread_specific<std::vector<std::uint32_t>> undone;
    for (;;) {
        // Corners to their targets; a repeated corner collapses the triangle.
        tbb::parallel_for(size_t(0), affected.size(), [&](size_t i) {
            openvdb::Vec3I& tri = merged[i];
            for (int k = 0; k < 3; ++k) tri[k] = target(original[i][k]);
            keep[i] = !(tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]);
        });
        // Opposite pairs on the same three points. Before the merge no two triangles shared
        // their three points (distinct edges), so such pairs are among the affected ones.
        const std::vector<std::uint32_t> kept = parallelPack(affected.size(), [&](size_t i) { return keep[i] != 0; });
        reserveHuge(sets, kept.size());
        sets.resize(kept.size());
        tbb::parallel_for(size_t(0), kept.size(), [&](size_t i) { sets[i] = cornerSet(merged[kept[i]], kept[i]); });
        tbb::parallel_sort(sets.begin(), sets.end());
        for (size_t i = 0; i < sets.size();) {
            size_t j = i + 1;
            while (j < sets.size() && sets[j].corners == sets[i].corners) ++j;
            // Pair the k-th of one orientation with the k-th of the other (in triangle order).
            for (size_t a = i, b = i; j - i > 1;) {
                while (a < j && sets[a].odd) ++a;
                while (b < j && !sets[b].odd) ++b;
                if (a == j || b == j) break;
                keep[sets[a++].triangle] = keep[sets[b++].triangle] = 0;
            }
            i = j;
        }
        fans.gather(mergedCorners, asMerged);
        shapes.resize(fans.centres.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, fans.centres.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                FarEdge* const first = fans.far.data() + fans.start[i];
                FarEdge* const last = fans.far.data() + fans.start[i + 1];
                shapes[i] = first == last ? FanShape::Cycle : fanShape(first, last); // (no fan: nothing to check)
            }
        });
        // Open fans: first learn whether their points (and their groups) lay on the boundary.
        std::vector<std::uint32_t> ask;
        for (size_t i = 0; i < fans.centres.size(); ++i) {
            if (shapes[i] != FanShape::Chain) continue;
            const std::uint32_t v = fans.centres[i];
            if (onBoundary[v] == kUnknown) ask.push_back(v);
            const std::uint32_t g = groupOfPoint[v];
            if (g != kNone && active[g] && groupOnBoundary[g] == kUnknown) {
                for (size_t k = groups[g].begin; k < groups[g].end; ++k) {
                    if (onBoundary[atSamples[k].point] == kUnknown) ask.push_back(atSamples[k].point);
                }
            }
        }
        if (!ask.empty()) {
            if (!madeFans) {
                checkAllocation(saturatingMul(np, sizeof(std::atomic<std::uint32_t>)), what);
                madeFans.reset(new Fans(np, what));
            }
            madeFans->gather([&](auto&& mark) {
                tbb::parallel_for(size_t(0), ask.size(), [&](size_t i) { mark(ask[i]); });
            }, asMade);
            tbb::parallel_for(size_t(0), madeFans->centres.size(), [&](size_t i) {
                FarEdge* const first = madeFans->far.data() + madeFans->start[i];
                FarEdge* const last = madeFans->far.data() + madeFans->start[i + 1];
                onBoundary[madeFans->centres[i]] =
                    first != last && fanShape(first, last) == FanShape::Chain ? kBoundary : kInterior;
            });
            for (std::uint32_t v : ask) {
                if (onBoundary[v] == kUnknown) onBoundary[v] = kInterior; // no triangle uses it
            }
            for (std::uint32_t v : ask) {
                const std::uint32_t g = groupOfPoint[v];
                // (Only an active group's members were all asked; an inactive one's state is
                // never read again, as groups are never merged again.)
                if (g == kNone || !active[g] || groupOnBoundary[g] != kUnknown) continue;
                bool any = false;
                for (size_t k = groups[g].begin; k < groups[g].end; ++k) {
                    any = any || onBoundary[atSamples[k].point] == kBoundary;
                }
                groupOnBoundary[g] = any ? kBoundary : kInterior;
            }
        }
        for (auto& local : undone) local.clear();
        tbb::parallel_for(tbb::blocked_range<size_t>(0, fans.centres.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
            auto& out = undone.local();
            for (size_t i = r.begin(); i < r.end(); ++i) {
                const FanShape shape = shapes[i];
                if (shape == FanShape::Cycle) continue;
                FarEdge* const first = fans.far.data() + fans.start[i];
                FarEdge* const last = fans.far.data() + fans.start[i + 1];
                const std::uint32_t v = fans.centres[i];
                if (shape == FanShape::Chain) {
                    // Open: fine where the surface had a boundary there already.
                    const std::uint32_t g = groupOfPoint[v];
                    if (onBoundary[v] == kBoundary || (g != kNone && active[g] && groupOnBoundary[g] == kBoundary)) continue;
                }
                // Undo the groups of the points merged into this one and of its fan's corners.
                auto undo = [&](std::uint32_t p) {
                    const std::uint32_t g = groupOfPoint[p];
                    if (g != kNone && active[g]) out.push_back(g);
                };
                undo(v);
                for (const FarEdge* e = first; e != last; ++e) {
                    undo(e->first);
                    undo(e->second);
                }
            }
        });
        bool failed = false;
        for (const auto& local : undone) {
            for (std::uint32_t g : local) {
                failed = failed || active[g];
                active[g] = 0;
            }
        }
        if (!failed) break;
    }

    for (size_t g = 0; g < groups.size(); ++g) {
        if (active[g]) {
            st.mergedPoints += groups[g].end - groups[g].begin - 1;
            continue;
        }
        // Kept apart, each at its own position (SamplePoint::apart).
        for (size_t k = groups[g].begin; k < groups[g].end; ++k) mesh.points[atSamples[k].point] = atSamples[k].apart;
        st.keptApart += groups[g].end - groups[g].begin - 1;
        if (trace) trace->undone.emplace_back(atSamples[groups[g].begin].point, std::uint32_t(groups[g].end - groups[g].begin - 1));
    }
    std::vector<std::uint8_t> keepAll = hugeVector<std::uint8_t>(nt, 1);
    for (size_t i = 0; i < affected.size(); ++i) {
        mesh.triangles[affected[i]] = merged[i];
        keepAll[affected[i]] = keep[i];
        if (!keep[i]) ++st.removedTriangles;
    }

    // Compact the triangles, then the points, keeping their order.
    size_t out = 0;
    if (trace) {
        checkAllocation(saturatingMul(saturatingAdd(np, nt), sizeof(std::uint32_t)), what + " (what it keeps)");
        trace->compacted = true;
        trace->keptTriangles.reserve(nt);
        trace->keptPoints.reserve(np);
    }
    for (size_t t = 0; t < nt; ++t) {
        if (!keepAll[t]) continue;
        if (trace) trace->keptTriangles.push_back(std::uint32_t(t));
        mesh.triangles[out++] = mesh.triangles[t];
    }
    mesh.triangles.resize(out);
    // 1 for a used point, then its new index + 1.
    std::vector<std::uint32_t> index = hugeVector<std::uint32_t>(np);
    for (const openvdb::Vec3I& tri : mesh.triangles) {
        for (int k = 0; k < 3; ++k) index[tri[k]] = 1;
    }
    std::uint32_t next = 0;
    for (size_t i = 0; i < np; ++i) {
        if (!index[i]) continue;
        index[i] = ++next;
        mesh.points[next - 1] = mesh.points[i];
        if (trace) trace->keptPoints.push_back(std::uint32_t(i));
    }
    st.unusedPoints = np - next;
    mesh.points.resize(next);
    tbb::parallel_for(size_t(0), mesh.triangles.size(), [&](size_t t) {
        openvdb::Vec3I& tri = mesh.triangles[t];
        for (int k = 0; k < 3; ++k) tri[k] = index[tri[k]] - 1;
    });
    return st;
}

} // namespace detail
} // namespace bccvdb

// SampleWeld.cc: one point per sample where the surface passes through samples (SampleWeld.h).
#include "SampleWeld.h"

#include "HugePages.h"
#include "ParallelCollect.h"

#include <bccvdb/core/MemoryBudget.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cstring>
#include <type_traits>
#include <array>
#include <atomic>
#include <limits>
#include <memory>
#include <string>
#include <unordered_map>

namespace bccvdb {
namespace detail {

namespace {

/// A triangle around a point, as its two other corners in the triangle's order.
using FarEdge = std::pair<std::uint32_t, std::uint32_t>;

/// What the triangles around a point make of it, from their far edges.
enum class FanShape {
    Cycle, ///< one closed fan: an interior point of a 2-manifold
    Chain, ///< one open fan: a point on the boundary of a 2-manifold
    Other  ///< anything else: several fans, or an edge used twice the same way
};

/// Fans up to this size are judged by smallFanShape().
constexpr size_t kSmallFan = 16;

/// fanShape() for a fan of @a n <= kSmallFan far edges, by comparing every pair rather than
/// sorting (a dozen triangles is the usual fan; the same verdicts, the order left as it is): the
/// far edges make one cycle or chain exactly when no neighbour starts or ends two of them, at
/// most one starts none, and the walk from it (or from any, if none) takes every edge.
FanShape smallFanShape(const FarEdge* e, size_t n)
{
    for (size_t i = 1; i < n; ++i) {
        for (size_t j = 0; j < i; ++j) {
            if (e[i].first == e[j].first || e[i].second == e[j].second) return FanShape::Other;
        }
    }
    std::uint32_t begin = e[0].first;
    size_t ends = 0;
    for (size_t i = 0; i < n; ++i) {
        bool ended = false;
        for (size_t j = 0; j < n && !ended; ++j) ended = e[j].second == e[i].first;
        if (!ended) {
            begin = e[i].first;
            ++ends;
        }
    }
    if (ends > 1) return FanShape::Other;
    size_t steps = 0;
    std::uint32_t a = begin;
    do {
        size_t j = 0;
        while (j < n && e[j].first != a) ++j;
        if (j == n) break;
        a = e[j].second;
        ++steps;
    } while (a != begin && steps <= n);
    if (steps != n) return FanShape::Other;
    if (ends == 0) return a == begin && n >= 3 ? FanShape::Cycle : FanShape::Other;
    return FanShape::Chain;
}

/// The shape of the fan whose far edges are [@a first, @a last): a single cycle, each neighbour
/// once as a start and once as an end (then every edge at the point has two triangles, traversed
/// once each way), or a single chain (the same, but for the two ends of the chain, which are
/// boundary edges). (Fans longer than kSmallFan are sorted in place to be judged.)
FanShape fanShape(FarEdge* first, FarEdge* last)
{
    const size_t n = size_t(last - first);
    if (n == 0) return FanShape::Other;
    if (n <= kSmallFan) return smallFanShape(first, n);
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

constexpr std::uint32_t kNone = SampleGroups::kNone;

/// A triangle around a fan's centre: its far edge (a, b) and the triangle. (Plain members, so
/// that an array of them is not zero-filled when it is made.)
struct FanTriangle {
    std::uint32_t a, b, triangle;
};

/// The triangles around each of a set of points (the fan centres), gathered in parallel: centre
/// i's are around[start[i], start[i + 1]), in no particular order (fanShape()'s verdict does not
/// depend on it, and the opposite pairs are paired in triangle order).
class Fans
{
public:
    /// @param what  what the memory is for, in the messages of the checks against the bound
    Fans(size_t points, const std::string& what) : mSlot(new std::atomic<std::uint32_t>[points]), mWhat(what)
    {
        adviseHugePages(mSlot.get(), points * sizeof(std::atomic<std::uint32_t>));
        tbb::parallel_for(tbb::blocked_range<size_t>(0, points, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t p = r.begin(); p < r.end(); ++p) mSlot[p].store(kNone, std::memory_order_relaxed);
        });
        mPoints = points;
    }

    /// Gather the fans of the points that @a forCentres names, over every triangle that
    /// @a forAll visits. @a forCentres takes a function of a point and calls it on each centre
    /// (repeats allowed), @a forAll a function of a triangle's corners and its index and calls it
    /// on each; both may call in parallel.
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
        forAll([&](const openvdb::Vec3I& tri, std::uint32_t) {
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
        if (around.size() < start.back()) {
            // (Not zero-filled: the threads first touch what they write. Kept from round to round
            // while it is large enough.)
            checkAllocation(saturatingMul(start.back(), sizeof(FanTriangle)), mWhat);
            around = Buffer<FanTriangle>();
            around.allocate(start.back());
        }
        forAll([&](const openvdb::Vec3I& tri, std::uint32_t t) {
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t s = mSlot[tri[k]].load(std::memory_order_relaxed);
                if (s != kNone) {
                    around[count[s].fetch_add(1, std::memory_order_relaxed)] = {tri[(k + 1) % 3], tri[(k + 2) % 3], t};
                }
            }
        });
        tbb::parallel_for(size_t(0), centres.size(), [&](size_t i) {
            mSlot[centres[i]].store(kNone, std::memory_order_relaxed);
        });
    }

    /// The far edges of centre @a i's triangles that @a keep keeps, in @a out (cleared first).
    template<typename KeepFn>
    void farEdges(size_t i, const KeepFn& keep, std::vector<FarEdge>& out) const
    {
        out.clear();
        for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
            if (keep(around[k].triangle)) out.emplace_back(around[k].a, around[k].b);
        }
    }

    std::vector<std::uint32_t> centres; ///< ascending
    std::vector<std::uint32_t> start;   ///< centres.size() + 1 offsets into around
    Buffer<FanTriangle> around;         ///< (possibly longer than start.back())

private:
    std::unique_ptr<std::atomic<std::uint32_t>[]> mSlot; ///< each point's place among the centres
    size_t mPoints = 0;
    std::string mWhat;
};

/// Over [0, n) in parallel, in ranges of a few thousand.
template<typename Fn>
void forEachIndex(size_t n, const Fn& fn)
{
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) fn(i);
    });
}

/// Keep the elements i of @a v with keep(i), in order, as make(i, j) makes them (j: the place
/// it goes), in place and in parallel: each chunk moves what it keeps to its own start, then the
/// chunks move down to their places, one after another. @return the elements kept
template<typename T, typename KeepFn, typename MakeFn>
size_t compactInPlace(std::vector<T>& v, const KeepFn& keep, const MakeFn& make)
{
    static_assert(std::is_trivially_copyable<T>::value, "chunks are moved with memmove");
    constexpr size_t kChunk = 1 << 16;
    const size_t n = v.size(), chunks = (n + kChunk - 1) / kChunk;
    std::vector<size_t> offset(chunks + 1, 0);
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
        size_t k = 0;
        for (size_t i = c * kChunk, e = std::min(n, i + kChunk); i < e; ++i) k += keep(i) ? 1 : 0;
        offset[c + 1] = k;
    });
    for (size_t c = 0; c < chunks; ++c) offset[c + 1] += offset[c];
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
        size_t j = c * kChunk;
        for (size_t i = c * kChunk, e = std::min(n, i + kChunk); i < e; ++i) {
            if (!keep(i)) continue;
            const T kept = make(i, offset[c] + (j - c * kChunk)); // (make() may read v[i])
            v[j++] = kept;
        }
    });
    for (size_t c = 1; c < chunks; ++c) {
        std::memmove(static_cast<void*>(v.data() + offset[c]), v.data() + c * kChunk, (offset[c + 1] - offset[c]) * sizeof(T));
    }
    v.resize(offset.back());
    return offset.back();
}

} // namespace

SampleWeldStats weldSampleGroups(
    PolygonMesh& mesh, const SampleGroups& groups, const KeptApartFn& apart, SampleWeldTrace* trace)
{
    SampleWeldStats st;
    if (trace) *trace = SampleWeldTrace();
    const size_t ng = groups.first.size();
    if (ng == 0) return st; // every sample's point was alone: nothing coincides
    const size_t np = mesh.points.size(), nt = mesh.triangles.size();
    const std::vector<std::uint32_t>& groupOfPoint = groups.groupOfPoint;
    // The weld's tables are checked against the bound as their sizes become known: first those
    // per point (its target, its place among the fans' centres, whether it lay on the surface's
    // boundary, whether it is used, its new index, the trace's kept list) and per triangle
    // (whether it stays, the trace's kept list); the fans' triangles are checked when they are
    // counted.
    const std::string what = "welding the points that lie on samples (" + std::to_string(np) + " points)";
    checkAllocation(saturatingAdd(saturatingMul(np, 4 * sizeof(std::uint32_t) + 2),
                        saturatingMul(nt, 1 + sizeof(std::uint32_t))),
        what);
    std::vector<std::uint8_t> active(ng, 1);
    // Each point's target, the point its group's merge makes it (itself when it has none or the
    // merge is undone): worked out once a round, in point order, so that the passes over the
    // triangles read one array near their corners rather than the groups' tables.
    Buffer<std::uint32_t> targets;
    targets.allocate(np);
    auto retarget = [&] {
        forEachIndex(np, [&](size_t p) {
            const std::uint32_t g = groupOfPoint[p];
            targets[p] = g != kNone && active[g] ? groups.first[g] : std::uint32_t(p);
        });
    };
    auto target = [&](std::uint32_t p) { return targets[p]; };
    auto grouped = [&](const openvdb::Vec3I& tri) {
        return groupOfPoint[tri[0]] != kNone || groupOfPoint[tri[1]] != kNone || groupOfPoint[tri[2]] != kNone;
    };
    auto mergedTriangle = [&](const openvdb::Vec3I& tri) {
        return openvdb::Vec3I(target(tri[0]), target(tri[1]), target(tri[2]));
    };

    // Which triangles stay: those no merge changes, and the merged ones that keep three corners
    // and are not one of an opposite pair on the same three points (found below, from the fans).
    Buffer<std::uint8_t> keep; // (every round writes all of it)
    keep.allocate(nt);
    auto kept = [&](std::uint32_t t) { return keep[t] != 0; };
    // Visitors over triangles for Fans::gather, in parallel.
    auto asMade = [&](auto&& fn) {
        forEachIndex(nt, [&](size_t t) { fn(mesh.triangles[t], std::uint32_t(t)); });
    };
    // The fans of the merged mesh include the opposite pairs, which their centres then find.
    auto asMerged = [&](auto&& fn) {
        forEachIndex(nt, [&](size_t t) {
            if (keep[t]) fn(mergedTriangle(mesh.triangles[t]), std::uint32_t(t));
        });
    };
    // Where the extractor's surface has a boundary (it meets the edge of the data), a point on it
    // has an open fan, and a merge there may keep one. Whether a point lay on the boundary before
    // any merge (its fan as made was open), and whether a group holds such a point, is asked only
    // of the points whose merged fans are open, and worked out then: on a closed surface that
    // is none, and the fans as made are never gathered.
    enum : std::uint8_t { kUnknown = 0, kInterior = 1, kBoundary = 2 };
    std::vector<std::uint8_t> onBoundary = hugeVector<std::uint8_t>(np, kUnknown);
    std::vector<std::uint8_t> groupOnBoundary(ng, kUnknown);
    Fans fans(np, what);
    std::unique_ptr<Fans> madeFans; // the fans as made, of the points asked about
    std::vector<FanShape> shapes;
    tbb::enumerable_thread_specific<std::vector<FarEdge>> buffers;
    // A group's points, for the boundary question: found the first time it is asked.
    std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> membersOf;

    // Merge every group, check the surface stays a closed 2-manifold around every point the
    // merge touched, undo the groups where it does not, and repeat until nothing fails (at
    // worst every merge is undone, giving back the extractor's manifold mesh). Each round
    // decides from the groups as they were at its start, so the result does not depend on the
    // order in which the fans are checked.
    tbb::enumerable_thread_specific<std::vector<std::uint32_t>> undone, pairs;

    for (;;) {
        retarget();
        // Corners to their targets; a repeated corner collapses the triangle. The corners of the
        // triangles a merge can change, as merged, are the points whose fans a merge can change,
        // the centres of the fans gathered.
        fans.gather([&](auto&& mark) {
            forEachIndex(nt, [&](size_t t) {
                const openvdb::Vec3I& made = mesh.triangles[t];
                if (!grouped(made)) {
                    keep[t] = 1;
                    return;
                }
                const openvdb::Vec3I tri = mergedTriangle(made);
                keep[t] = !(tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]);
                for (int k = 0; k < 3; ++k) mark(tri[k]);
            });
        }, asMerged);
        const size_t nc = fans.centres.size();
        shapes.resize(nc);
        auto judge = [&](size_t i, std::vector<FarEdge>& far) {
            fans.farEdges(i, kept, far);
            shapes[i] = far.empty() ? FanShape::Cycle : fanShape(far.data(), far.data() + far.size()); // (no fan: nothing to check)
        };
        // Opposite pairs on the same three points: a face of the lattice at the isovalue with
        // samples below on both sides. Before the merge no two triangles shared their three points,
        // so such pairs are among the merged ones; each pair makes a fan of two triangles in the
        // fans of its corners, which are then not one cycle or chain. The pairs are found at their
        // lowest corner, among the triangles on the same three points: the k-th of one orientation
        // is paired with the k-th of the other, in triangle order.
        for (auto& local : pairs) local.clear();
        tbb::parallel_for(tbb::blocked_range<size_t>(0, nc, 256), [&](const tbb::blocked_range<size_t>& r) {
            std::vector<FarEdge>& far = buffers.local();
            auto& out = pairs.local();
            struct Side {
                std::uint32_t lo, hi, triangle;
                bool odd;
                bool operator<(const Side& o) const
                {
                    if (lo != o.lo) return lo < o.lo;
                    if (hi != o.hi) return hi < o.hi;
                    return triangle < o.triangle;
                }
            };
            std::vector<Side> sides;
            for (size_t i = r.begin(); i < r.end(); ++i) {
                judge(i, far);
                if (shapes[i] != FanShape::Other) continue;
                const std::uint32_t v = fans.centres[i];
                sides.clear();
                for (std::uint32_t k = fans.start[i]; k < fans.start[i + 1]; ++k) {
                    const FanTriangle& f = fans.around[k];
                    if (!keep[f.triangle] || f.a < v || f.b < v) continue;
                    // (v, a, b) is a rotation of the triangle as stored; sorting its corners takes an
                    // odd permutation when a > b.
                    sides.push_back({std::min(f.a, f.b), std::max(f.a, f.b), f.triangle, f.a > f.b});
                }
                std::sort(sides.begin(), sides.end());
                for (size_t a0 = 0; a0 < sides.size();) {
                    size_t b0 = a0 + 1;
                    while (b0 < sides.size() && sides[b0].lo == sides[a0].lo && sides[b0].hi == sides[a0].hi) ++b0;
                    for (size_t a = a0, b = a0; b0 - a0 > 1;) {
                        while (a < b0 && sides[a].odd) ++a;
                        while (b < b0 && !sides[b].odd) ++b;
                        if (a == b0 || b == b0) break;
                        out.push_back(sides[a++].triangle);
                        out.push_back(sides[b++].triangle);
                    }
                    a0 = b0;
                }
            }
        });
        bool anyPair = false;
        for (const auto& local : pairs) {
            for (std::uint32_t t : local) keep[t] = 0;
            anyPair = anyPair || !local.empty();
        }
        if (anyPair) {
            // Only a fan that held a pair changes, and such a fan was not one cycle or chain.
            tbb::parallel_for(tbb::blocked_range<size_t>(0, nc, 256), [&](const tbb::blocked_range<size_t>& r) {
                std::vector<FarEdge>& far = buffers.local();
                for (size_t i = r.begin(); i < r.end(); ++i) {
                    if (shapes[i] == FanShape::Other) judge(i, far);
                }
            });
        }
        // Open fans: first learn whether their points (and their groups) lay on the boundary.
        std::vector<std::uint32_t> ask;
        std::vector<std::uint32_t> askGroups;
        for (size_t i = 0; i < nc; ++i) {
            if (shapes[i] != FanShape::Chain) continue;
            const std::uint32_t v = fans.centres[i];
            if (onBoundary[v] == kUnknown) ask.push_back(v);
            const std::uint32_t g = groupOfPoint[v];
            if (g != kNone && active[g] && groupOnBoundary[g] == kUnknown) askGroups.push_back(g);
        }
        if (!askGroups.empty()) {
            // Their points, found by one scan of the points.
            std::sort(askGroups.begin(), askGroups.end());
            askGroups.erase(std::unique(askGroups.begin(), askGroups.end()), askGroups.end());
            std::vector<std::uint8_t> wanted(ng, 0);
            for (std::uint32_t g : askGroups) wanted[g] = membersOf.count(g) == 0;
            for (size_t p = 0; p < np; ++p) {
                const std::uint32_t g = groupOfPoint[p];
                if (g != kNone && wanted[g]) membersOf[g].push_back(std::uint32_t(p));
            }
            for (std::uint32_t g : askGroups) {
                for (std::uint32_t p : membersOf[g]) {
                    if (onBoundary[p] == kUnknown) ask.push_back(p);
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
                std::vector<FarEdge>& far = buffers.local();
                madeFans->farEdges(i, [](std::uint32_t) { return true; }, far);
                onBoundary[madeFans->centres[i]] =
                    !far.empty() && fanShape(far.data(), far.data() + far.size()) == FanShape::Chain ? kBoundary : kInterior;
            });
            for (std::uint32_t v : ask) {
                if (onBoundary[v] == kUnknown) onBoundary[v] = kInterior; // no triangle uses it
            }
            for (std::uint32_t g : askGroups) {
                if (groupOnBoundary[g] != kUnknown) continue;
                bool any = false;
                for (std::uint32_t p : membersOf[g]) any = any || onBoundary[p] == kBoundary;
                groupOnBoundary[g] = any ? kBoundary : kInterior;
            }
        }
        for (auto& local : undone) local.clear();
        tbb::parallel_for(tbb::blocked_range<size_t>(0, nc, 256), [&](const tbb::blocked_range<size_t>& r) {
            auto& out = undone.local();
            std::vector<FarEdge>& far = buffers.local();
            for (size_t i = r.begin(); i < r.end(); ++i) {
                const FanShape shape = shapes[i];
                if (shape == FanShape::Cycle) continue;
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
                fans.farEdges(i, kept, far);
                for (const FarEdge& e : far) {
                    undo(e.first);
                    undo(e.second);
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
    fans = Fans(0, what);
    madeFans.reset();

    // The points of the merges that stand go where the merge puts them; those of the undone ones
    // to where apart() says (found by one scan of the points, in point order).
    bool anyUndone = false;
    for (size_t g = 0; g < ng; ++g) {
        if (active[g]) {
            st.mergedPoints += groups.size[g] - 1;
            if (!groups.position.empty()) mesh.points[groups.first[g]] = groups.position[g];
        } else {
            anyUndone = true;
            st.keptApart += groups.size[g] - 1;
            if (trace) trace->undone.emplace_back(groups.first[g], groups.size[g] - 1);
        }
    }
    if (anyUndone) {
        std::vector<std::uint32_t> rank(ng, 0);
        for (size_t p = 0; p < np; ++p) {
            const std::uint32_t g = groupOfPoint[p];
            if (g != kNone && !active[g]) mesh.points[p] = apart(g, rank[g]++, std::uint32_t(p));
        }
    }

    // Compact the points, then the triangles, keeping their order: first which points the kept
    // triangles use and their new indices.
    std::unique_ptr<std::atomic<std::uint8_t>[]> used(new std::atomic<std::uint8_t>[np]);
    adviseHugePages(used.get(), np);
    forEachIndex(np, [&](size_t p) { used[p].store(0, std::memory_order_relaxed); });
    forEachIndex(nt, [&](size_t t) {
        if (!keep[t]) return;
        const openvdb::Vec3I tri = mergedTriangle(mesh.triangles[t]);
        for (int k = 0; k < 3; ++k) used[tri[k]].store(1, std::memory_order_relaxed);
    });
    auto isUsed = [&](size_t p) { return used[p].load(std::memory_order_relaxed) != 0; };
    if (trace) {
        trace->compacted = true;
        trace->keptTriangles = parallelPack(nt, kept);
        trace->keptPoints = parallelPack(np, isUsed);
    }
    Buffer<std::uint32_t> index; // the new index of each used point
    index.allocate(np);
    const size_t keptPoints = compactInPlace(mesh.points, isUsed, [&](size_t p, size_t to) {
        index[p] = std::uint32_t(to);
        return mesh.points[p];
    });
    used.reset();
    st.unusedPoints = np - keptPoints;
    const size_t keptTriangles = compactInPlace(mesh.triangles, kept, [&](size_t t, size_t) {
        const openvdb::Vec3I tri = mergedTriangle(mesh.triangles[t]);
        return openvdb::Vec3I(index[tri[0]], index[tri[1]], index[tri[2]]);
    });
    st.removedTriangles = nt - keptTriangles;
    return st;
}

SampleWeldStats weldPointsAtSamples(PolygonMesh& mesh, std::vector<SamplePoint>& atSamples, SampleWeldTrace* trace)
{
    if (trace) *trace = SampleWeldTrace();
    if (atSamples.empty()) return SampleWeldStats();
    tbb::parallel_sort(atSamples.begin(), atSamples.end());
    // The samples with several points: each a group, of atSamples[begin[g], begin[g] + size[g]).
    SampleGroups groups;
    std::vector<size_t> begin;
    for (size_t i = 0; i < atSamples.size();) {
        size_t j = i + 1;
        while (j < atSamples.size() && atSamples[j].sample == atSamples[i].sample) ++j;
        if (j - i > 1) {
            begin.push_back(i);
            groups.first.push_back(atSamples[i].point);
            groups.size.push_back(std::uint32_t(j - i));
        }
        i = j;
    }
    if (groups.first.empty()) return SampleWeldStats();
    const size_t np = mesh.points.size();
    checkAllocation(saturatingMul(np, sizeof(std::uint32_t)),
        "welding the points that lie on samples (" + std::to_string(np) + " points)");
    groups.groupOfPoint = hugeVector<std::uint32_t>(np, kNone);
    tbb::parallel_for(size_t(0), groups.first.size(), [&](size_t g) {
        for (size_t k = begin[g]; k < begin[g] + groups.size[g]; ++k) groups.groupOfPoint[atSamples[k].point] = std::uint32_t(g);
    });
    // A group's points in ascending order are its records in order (sorted by sample, then point).
    return weldSampleGroups(mesh, groups,
        [&](std::uint32_t g, std::uint32_t rank, std::uint32_t) { return atSamples[begin[g] + rank].apart; }, trace);
}

} // namespace detail
} // namespace bccvdb

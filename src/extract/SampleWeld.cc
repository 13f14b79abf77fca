// SampleWeld.cc: one point per sample where the surface passes through samples (SampleWeld.h).
#include "SampleWeld.h"

#include "HugePages.h"
#include "ParallelCollect.h"

#include <bccvdb/core/MemoryBudget.h>

#include <openvdb/Exceptions.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <stdexcept>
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

/// A triangle around a point, as its two other corners in the triangle's order. (Plain members,
/// so that an array of them is not zero-filled when it is made.)
struct FarEdge {
    std::uint32_t first, second;
};
inline bool operator<(const FarEdge& x, const FarEdge& y)
{
    return x.first != y.first ? x.first < y.first : x.second < y.second;
}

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
        const FarEdge* it = std::lower_bound(first, last, FarEdge{a, 0});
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

/// A triangle around a fan's centre: its far edge (a, b) and the triangle, for the fans whose
/// triangles must be known (the opposite pairs). (Plain members, as FarEdge's.)
struct FanTriangle {
    std::uint32_t a, b, triangle;
};

/// The fans' offsets are 32-bit: refuse a mesh whose fans have more triangle corners.
[[noreturn]] inline void tooManyCorners(std::uint64_t corners)
{
    OPENVDB_THROW(openvdb::ValueError, "cannot weld the points that lie on samples: their fans have " +
        std::to_string(corners) + " triangle corners, more than 32-bit offsets address");
}

/// The fan entry of triangle @a t, @a tri, at its corner @a k.
template<typename Entry>
Entry fanEntry(const openvdb::Vec3I& tri, int k, std::uint32_t t);
template<>
inline FarEdge fanEntry<FarEdge>(const openvdb::Vec3I& tri, int k, std::uint32_t)
{
    return {tri[(k + 1) % 3], tri[(k + 2) % 3]};
}
template<>
inline FanTriangle fanEntry<FanTriangle>(const openvdb::Vec3I& tri, int k, std::uint32_t t)
{
    return {tri[(k + 1) % 3], tri[(k + 2) % 3], t};
}

/// The triangles around a set of points (the fans' centres), gathered in parallel, as @a Entry
/// (FarEdge or FanTriangle): fan i's are [first(i), last(i)), in no particular order
/// (fanShape()'s verdict does not depend on it, and the opposite pairs are paired in triangle
/// order). The centres are either named (gather()) or every point of the mesh (gatherEvery():
/// for a merged mesh whose points nearly all lie where a merge changed something, as when
/// snapping, gathering every point's fan costs less than finding those points first).
template<typename Entry>
class Fans
{
public:
    /// @param what        what the memory is for, in the messages of the checks against the bound
    /// @param everyPoint  whether the fans are gathered by gatherEvery() (no table of centres)
    Fans(size_t points, const std::string& what, bool everyPoint = false)
        : mPoints(points), mEvery(everyPoint), mWhat(what)
    {
        if (mEvery) return;
        mSlot.reset(new std::atomic<std::uint32_t>[points]);
        adviseHugePages(mSlot.get(), points * sizeof(std::atomic<std::uint32_t>));
        tbb::parallel_for(tbb::blocked_range<size_t>(0, points, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t p = r.begin(); p < r.end(); ++p) mSlot[p].store(kNone, std::memory_order_relaxed);
        });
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
        build(centres.size(), [&](std::uint32_t p) { return mSlot[p].load(std::memory_order_relaxed); }, forAll);
        tbb::parallel_for(size_t(0), centres.size(), [&](size_t i) {
            mSlot[centres[i]].store(kNone, std::memory_order_relaxed);
        });
    }

    /// Gather every point's fan (fan i is point i's) over the triangles that @a forAll visits,
    /// as gather() takes it; it is called twice and must visit the same triangles both times.
    template<typename AllFn>
    void gatherEvery(const AllFn& forAll)
    {
        build(mPoints, [](std::uint32_t p) { return p; }, forAll);
    }

    size_t size() const { return mFans; }
    std::uint32_t point(size_t i) const { return mEvery ? std::uint32_t(i) : centres[i]; }
    std::uint32_t begin(size_t i) const { return i == 0 ? 0 : mEnd[i - 1].load(std::memory_order_relaxed); }
    std::uint32_t end(size_t i) const { return mEnd[i].load(std::memory_order_relaxed); }
    Entry* first(size_t i) { return around.data() + begin(i); }
    Entry* last(size_t i) { return around.data() + end(i); }

    /// The per-point table, for a caller to reuse its memory (the Fans can gather no more): with
    /// named centres, every entry kNone; with every point's fans, the ends of the fans.
    std::unique_ptr<std::atomic<std::uint32_t>[]> releasePointTable()
    {
        mPoints = 0;
        return std::move(mEvery ? mEnd : mSlot);
    }

    std::vector<std::uint32_t> centres; ///< ascending (named centres only)
    Buffer<Entry> around;               ///< (possibly longer than the fans)

private:
    /// The fans of @a fans centres, point p being centre slotOf(p) (kNone: none), over forAll's
    /// triangles: each centre's count, then (a prefix over fixed chunks, in parallel) its fill
    /// cursor, which the fill moves to the end of its triangles. The ends' table and the fans'
    /// entries are kept from round to round while they are large enough.
    template<typename SlotFn, typename AllFn>
    void build(size_t fans, const SlotFn& slotOf, const AllFn& forAll)
    {
        if (mEndCapacity < fans) {
            checkAllocation(saturatingMul(fans, sizeof(std::atomic<std::uint32_t>)), mWhat);
            mEnd.reset(new std::atomic<std::uint32_t>[fans]);
            adviseHugePages(mEnd.get(), fans * sizeof(std::atomic<std::uint32_t>));
            mEndCapacity = fans;
        }
        constexpr size_t kChunk = 1 << 14;
        const size_t chunks = (fans + kChunk - 1) / kChunk;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, fans, kChunk), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) mEnd[i].store(0, std::memory_order_relaxed);
        });
        forAll([&](const openvdb::Vec3I& tri, std::uint32_t) {
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t s = slotOf(tri[k]);
                if (s != kNone) mEnd[s].fetch_add(1, std::memory_order_relaxed);
            }
        });
        std::vector<std::uint64_t> offset(chunks + 1, 0);
        tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
            std::uint64_t n = 0;
            for (size_t i = c * kChunk, e = std::min(fans, i + kChunk); i < e; ++i) n += mEnd[i].load(std::memory_order_relaxed);
            offset[c + 1] = n;
        });
        for (size_t c = 0; c < chunks; ++c) offset[c + 1] += offset[c];
        const std::uint64_t total = offset.back();
        if (total >= kNone) tooManyCorners(total);
        tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
            std::uint64_t at = offset[c];
            for (size_t i = c * kChunk, e = std::min(fans, i + kChunk); i < e; ++i) {
                const std::uint32_t n = mEnd[i].load(std::memory_order_relaxed);
                mEnd[i].store(std::uint32_t(at), std::memory_order_relaxed);
                at += n;
            }
        });
        if (around.size() < total) {
            // (Not zero-filled: the threads first touch what they write.)
            checkAllocation(saturatingMul(total, sizeof(Entry)), mWhat);
            around = Buffer<Entry>();
            around.allocate(size_t(total));
        }
        forAll([&](const openvdb::Vec3I& tri, std::uint32_t t) {
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t s = slotOf(tri[k]);
                if (s != kNone) around[mEnd[s].fetch_add(1, std::memory_order_relaxed)] = fanEntry<Entry>(tri, k, t);
            }
        });
        mFans = fans;
    }

    std::unique_ptr<std::atomic<std::uint32_t>[]> mSlot; ///< each point's place among named centres
    std::unique_ptr<std::atomic<std::uint32_t>[]> mEnd;  ///< by fan
    size_t mPoints = 0, mEndCapacity = 0, mFans = 0;
    bool mEvery = false;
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
    PolygonMesh& mesh, SampleGroups&& groups, const KeptApartFn& apart, SampleWeldTrace* trace)
{
    SampleWeldStats st;
    if (trace) *trace = SampleWeldTrace();
    std::vector<std::uint32_t>& into = groups.into;
    const size_t np = mesh.points.size(), nt = mesh.triangles.size();
    if (into.size() != np) throw std::logic_error("weldSampleGroups: the groups are not the mesh's");
    const size_t groupedPoints = tbb::parallel_reduce(tbb::blocked_range<size_t>(0, np, 1 << 14), size_t(0),
        [&](const tbb::blocked_range<size_t>& r, size_t n) {
            for (size_t p = r.begin(); p < r.end(); ++p) n += into[p] != kNone ? 1 : 0;
            return n;
        },
        std::plus<size_t>());
    if (groupedPoints == 0) return st; // every sample's point was alone: nothing coincides
    // The weld's tables are checked against the bound as their sizes become known: first those
    // per point (the end of its fan, then its new index; the trace's kept list; whether it is
    // used; whether it lay on the surface's boundary and whether its merge is being undone, when
    // asked) and per triangle (whether it stays, the trace's kept list); the fans' triangles are
    // checked when they are counted.
    const std::string what = "welding the points that lie on samples (" + std::to_string(np) + " points)";
    checkAllocation(saturatingAdd(saturatingMul(np, 2 * sizeof(std::uint32_t) + 3),
                        saturatingMul(nt, 1 + sizeof(std::uint32_t))),
        what);
    // A point's target is the point its group's merge makes it: its representative, or itself
    // when it has no group. An undone merge's points leave their group (into = kNone): from then
    // on they are as the extractor made them, as are the triangles around them.
    auto target = [&](std::uint32_t p) {
        const std::uint32_t r = into[p];
        return r == kNone ? p : r;
    };
    auto grouped = [&](const openvdb::Vec3I& tri) {
        return into[tri[0]] != kNone || into[tri[1]] != kNone || into[tri[2]] != kNone;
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
    // is none, and neither the fans as made nor the table are made.
    enum : std::uint8_t { kUnknown = 0, kInterior = 1, kBoundary = 2 };
    std::vector<std::uint8_t> onBoundary;                     // by point, once asked
    std::unordered_map<std::uint32_t, bool> groupOnBoundary; // by representative, once asked
    // The fans of the merged mesh, as far edges: where most points are in groups (snapping), of
    // every point (fan i is point i's); where few are (samples exactly at the isovalue, integer
    // data), of the points a merge can change only, the corners of the triangles it changes
    // (fan i is centre i's), marked first. Those that are not one cycle or chain are gathered
    // again with their triangles (to find the opposite pairs among them).
    const bool dense = groupedPoints >= np / 4;
    std::unique_ptr<Fans<FarEdge>> fans(new Fans<FarEdge>(np, what, dense));
    std::unique_ptr<Fans<FanTriangle>> others;
    std::unique_ptr<Fans<FarEdge>> madeFans; // the fans as made, of the points asked about
    tbb::enumerable_thread_specific<std::vector<FarEdge>> buffers;
    // A group's points, for the boundary question: found the first time it is asked.
    std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> membersOf;
    // The points of the merges undone, with their representatives.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> undonePoints;
    std::vector<std::uint8_t> undoing; // by point: whether it represents a merge undone this round
    // The fans that are one chain, and the points whose fans are neither one cycle nor one chain
    // (ascending), and what those are once their pairs are gone.
    std::vector<std::uint32_t> chainFans, otherPoints;
    std::vector<FanShape> otherShapes; // by otherPoints, once their pairs are gone
    auto shapeOf = [](FarEdge* first, FarEdge* last) {
        return first == last ? FanShape::Cycle : fanShape(first, last); // (no fan: nothing to check)
    };
    // The far edges of the triangles that stay around otherPoints[j] (cleared first).
    auto otherFarEdges = [&](size_t j, std::vector<FarEdge>& out) {
        out.clear();
        for (const FanTriangle* f = others->first(j); f != others->last(j); ++f) {
            if (keep[f->triangle]) out.push_back({f->a, f->b});
        }
    };

    // Merge every group, check the surface stays a closed 2-manifold around every point the
    // merge touched, undo the groups where it does not, and repeat until nothing fails (at
    // worst every merge is undone, giving back the extractor's manifold mesh). Each round
    // decides from the groups as they were at its start, so the result does not depend on the
    // order in which the fans are checked.
    tbb::enumerable_thread_specific<std::vector<std::uint32_t>> undone, pairs, chains, bad;

    for (;;) {
        // Corners to their targets; a repeated corner collapses the triangle.
        auto decide = [&](size_t t, auto&& keptFn, auto&& groupedFn) {
            const openvdb::Vec3I& made = mesh.triangles[t];
            if (!grouped(made)) {
                keep[t] = 1;
                keptFn(made, std::uint32_t(t));
                return;
            }
            const openvdb::Vec3I tri = mergedTriangle(made);
            keep[t] = !(tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]);
            if (keep[t]) keptFn(tri, std::uint32_t(t));
            groupedFn(tri);
        };
        if (dense) {
            fans->gatherEvery([&](auto&& fn) {
                forEachIndex(nt, [&](size_t t) { decide(t, fn, [](const openvdb::Vec3I&) {}); });
            });
        } else {
            fans->gather([&](auto&& mark) {
                forEachIndex(nt, [&](size_t t) {
                    decide(t, [](const openvdb::Vec3I&, std::uint32_t) {}, [&](const openvdb::Vec3I& tri) {
                        for (int k = 0; k < 3; ++k) mark(tri[k]);
                    });
                });
            }, asMerged);
        }
        // Judge every fan, but count as failing only those a merge touched: the point or one of
        // its fan's corners is in a group. Where neither is, the fan is the extractor's less any
        // triangles that collapsed, and undoing "its" groups would undo nothing (there are none
        // among its point and corners), so its verdict changes nothing. (Every fan that did
        // change and kept a triangle is touched: a kept triangle a merge changed, or one beside a
        // collapsed one, holds a group's point.)
        auto touched = [&](size_t i) {
            if (into[fans->point(i)] != kNone) return true;
            for (const FarEdge* e = fans->first(i); e != fans->last(i); ++e) {
                if (into[e->first] != kNone || into[e->second] != kNone) return true;
            }
            return false;
        };
        for (auto& local : chains) local.clear();
        for (auto& local : bad) local.clear();
        // (Chains by fan, the others by point.)
        tbb::parallel_for(tbb::blocked_range<size_t>(0, fans->size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                const FanShape shape = shapeOf(fans->first(i), fans->last(i));
                if (shape == FanShape::Cycle || !touched(i)) continue;
                if (shape == FanShape::Chain) chains.local().push_back(std::uint32_t(i));
                else bad.local().push_back(fans->point(i));
            }
        });
        auto gatherSorted = [](tbb::enumerable_thread_specific<std::vector<std::uint32_t>>& lists) {
            std::vector<std::uint32_t> all;
            for (const auto& local : lists) all.insert(all.end(), local.begin(), local.end());
            std::sort(all.begin(), all.end());
            return all;
        };
        chainFans = gatherSorted(chains);
        otherPoints = gatherSorted(bad);
        otherShapes.assign(otherPoints.size(), FanShape::Other);
        if (!otherPoints.empty()) {
            if (!others) {
                checkAllocation(saturatingMul(np, sizeof(std::atomic<std::uint32_t>)), what);
                others.reset(new Fans<FanTriangle>(np, what));
            }
            // (Marked, they are the centres, in the same order.)
            others->gather([&](auto&& mark) {
                tbb::parallel_for(size_t(0), otherPoints.size(), [&](size_t j) { mark(otherPoints[j]); });
            }, asMerged);
            // Opposite pairs on the same three points: a face of the lattice at the isovalue with
            // samples below on both sides. Before the merge no two triangles shared their three
            // points, so such pairs are among the merged ones; each pair makes a fan of two
            // triangles in the fans of its corners, which are then not one cycle or chain. The
            // pairs are found at their lowest corner, among the triangles on the same three points:
            // the k-th of one orientation is paired with the k-th of the other, in triangle order.
            for (auto& local : pairs) local.clear();
            tbb::parallel_for(tbb::blocked_range<size_t>(0, otherPoints.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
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
                for (size_t j = r.begin(); j < r.end(); ++j) {
                    const std::uint32_t v = otherPoints[j];
                    sides.clear();
                    for (const FanTriangle* f = others->first(j); f != others->last(j); ++f) {
                        if (f->a < v || f->b < v) continue;
                        // (v, a, b) is a rotation of the triangle as stored; sorting its corners takes
                        // an odd permutation when a > b.
                        sides.push_back({std::min(f->a, f->b), std::max(f->a, f->b), f->triangle, f->a > f->b});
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
                tbb::parallel_for(tbb::blocked_range<size_t>(0, otherPoints.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
                    std::vector<FarEdge>& far = buffers.local();
                    for (size_t j = r.begin(); j < r.end(); ++j) {
                        otherFarEdges(j, far);
                        otherShapes[j] = shapeOf(far.data(), far.data() + far.size());
                    }
                });
            }
        }
        // Open fans: first learn whether their points (and their groups) lay on the boundary.
        std::vector<std::uint32_t> ask;
        std::vector<std::uint32_t> askGroups;
        auto boundaryOf = [&](std::uint32_t p) -> std::uint8_t { return onBoundary.empty() ? std::uint8_t(kUnknown) : onBoundary[p]; };
        auto askAbout = [&](std::uint32_t v) {
            if (boundaryOf(v) == kUnknown) ask.push_back(v);
            const std::uint32_t g = into[v];
            if (g != kNone && groupOnBoundary.count(g) == 0) askGroups.push_back(g);
        };
        for (std::uint32_t i : chainFans) askAbout(fans->point(i));
        for (size_t j = 0; j < otherPoints.size(); ++j) {
            if (otherShapes[j] == FanShape::Chain) askAbout(otherPoints[j]);
        }
        if (!askGroups.empty()) {
            // Their points, found by one scan of the points.
            std::sort(askGroups.begin(), askGroups.end());
            askGroups.erase(std::unique(askGroups.begin(), askGroups.end()), askGroups.end());
            std::vector<std::uint32_t> wanted;
            for (std::uint32_t g : askGroups) {
                if (membersOf.count(g) == 0) wanted.push_back(g);
            }
            if (!wanted.empty()) {
                for (size_t p = 0; p < np; ++p) {
                    const std::uint32_t g = into[p];
                    if (g != kNone && std::binary_search(wanted.begin(), wanted.end(), g)) membersOf[g].push_back(std::uint32_t(p));
                }
            }
            for (std::uint32_t g : askGroups) {
                for (std::uint32_t p : membersOf[g]) {
                    if (boundaryOf(p) == kUnknown) ask.push_back(p);
                }
            }
        }
        if (!ask.empty()) {
            if (!madeFans) {
                checkAllocation(saturatingMul(np, sizeof(std::atomic<std::uint32_t>) + 1), what);
                madeFans.reset(new Fans<FarEdge>(np, what));
                onBoundary = hugeVector<std::uint8_t>(np, kUnknown);
            }
            madeFans->gather([&](auto&& mark) {
                tbb::parallel_for(size_t(0), ask.size(), [&](size_t i) { mark(ask[i]); });
            }, asMade);
            tbb::parallel_for(size_t(0), madeFans->size(), [&](size_t i) {
                FarEdge* first = madeFans->first(i);
                FarEdge* last = madeFans->last(i);
                onBoundary[madeFans->point(i)] = first != last && fanShape(first, last) == FanShape::Chain ? kBoundary : kInterior;
            });
            for (std::uint32_t v : ask) {
                if (onBoundary[v] == kUnknown) onBoundary[v] = kInterior; // no triangle uses it
            }
            for (std::uint32_t g : askGroups) {
                if (groupOnBoundary.count(g) != 0) continue;
                bool any = false;
                for (std::uint32_t p : membersOf[g]) any = any || onBoundary[p] == kBoundary;
                groupOnBoundary[g] = any;
            }
        }
        // Undo the groups of the points merged into a failing point and of its fan's corners.
        for (auto& local : undone) local.clear();
        auto fails = [&](std::uint32_t v, FanShape shape) {
            if (shape == FanShape::Cycle) return false;
            if (shape == FanShape::Chain) {
                // Open: fine where the surface had a boundary there already.
                const std::uint32_t g = into[v];
                if (boundaryOf(v) == kBoundary || (g != kNone && groupOnBoundary.at(g))) return false;
            }
            return true;
        };
        auto undoAround = [&](std::uint32_t v, const FarEdge* first, const FarEdge* last, std::vector<std::uint32_t>& out) {
            auto undo = [&](std::uint32_t p) {
                const std::uint32_t g = into[p];
                if (g != kNone) out.push_back(g);
            };
            undo(v);
            for (const FarEdge* e = first; e != last; ++e) {
                undo(e->first);
                undo(e->second);
            }
        };
        tbb::parallel_for(tbb::blocked_range<size_t>(0, chainFans.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t c = r.begin(); c < r.end(); ++c) {
                const size_t i = chainFans[c];
                const std::uint32_t v = fans->point(i);
                if (fails(v, FanShape::Chain)) undoAround(v, fans->first(i), fans->last(i), undone.local());
            }
        });
        tbb::parallel_for(tbb::blocked_range<size_t>(0, otherPoints.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
            std::vector<FarEdge>& far = buffers.local();
            for (size_t j = r.begin(); j < r.end(); ++j) {
                if (!fails(otherPoints[j], otherShapes[j])) continue;
                otherFarEdges(j, far);
                undoAround(otherPoints[j], far.data(), far.data() + far.size(), undone.local());
            }
        });
        // The undone groups' points leave them, all at once, after every fan was judged.
        bool failed = false;
        for (const auto& local : undone) failed = failed || !local.empty();
        if (!failed) break;
        if (undoing.empty()) undoing = hugeVector<std::uint8_t>(np, 0);
        for (const auto& local : undone) {
            for (std::uint32_t g : local) undoing[g] = 1;
        }
        auto leaving = [&](size_t p) { return into[p] != kNone && undoing[into[p]] != 0; };
        const std::vector<std::uint32_t> leave = parallelPack(np, leaving);
        for (std::uint32_t p : leave) undonePoints.emplace_back(into[p], p);
        for (std::uint32_t p : leave) undoing[into[p]] = 0;
        for (std::uint32_t p : leave) into[p] = kNone;
    }
    madeFans.reset();

    // The points of the undone merges go where apart() says, in each group's point order.
    if (!undonePoints.empty()) {
        std::sort(undonePoints.begin(), undonePoints.end());
        for (size_t i = 0; i < undonePoints.size();) {
            size_t j = i + 1;
            while (j < undonePoints.size() && undonePoints[j].first == undonePoints[i].first) ++j;
            const std::uint32_t g = undonePoints[i].first;
            for (size_t k = i; k < j; ++k) mesh.points[undonePoints[k].second] = apart(g, std::uint32_t(k - i), undonePoints[k].second);
            st.keptApart += j - i - 1;
            if (trace) trace->undone.emplace_back(g, std::uint32_t(j - i - 1));
            i = j;
        }
    }

    // Compact the points, then the triangles, keeping their order. The points left are those
    // with a triangle that stays: with every point's fans, what the last round's fans say
    // (without the opposite pairs), and the fans' table of ends becomes the points' new indices;
    // with the centres' fans, the kept triangles' corners are marked in the centres' table
    // (kNone until then).
    Buffer<std::uint8_t> used;
    if (dense) {
        used.allocate(np);
        std::vector<FarEdge> far;
        forEachIndex(np, [&](size_t p) { used[p] = fans->end(p) > fans->begin(p) ? 1 : 0; });
        for (size_t j = 0; j < otherPoints.size(); ++j) {
            otherFarEdges(j, far);
            used[otherPoints[j]] = far.empty() ? 0 : 1;
        }
    }
    const std::unique_ptr<std::atomic<std::uint32_t>[]> index = fans->releasePointTable();
    if (!dense) {
        forEachIndex(nt, [&](size_t t) {
            if (!keep[t]) return;
            const openvdb::Vec3I tri = mergedTriangle(mesh.triangles[t]);
            for (int k = 0; k < 3; ++k) index[tri[k]].store(0, std::memory_order_relaxed);
        });
    }
    others.reset();
    fans.reset();
    st.mergedPoints = tbb::parallel_reduce(tbb::blocked_range<size_t>(0, np, 4096), std::uint64_t(0),
        [&](const tbb::blocked_range<size_t>& r, std::uint64_t n) {
            for (size_t p = r.begin(); p < r.end(); ++p) n += into[p] != kNone && into[p] != p ? 1 : 0;
            return n;
        },
        std::plus<std::uint64_t>());
    auto isUsed = [&](size_t p) { return dense ? used[p] != 0 : index[p].load(std::memory_order_relaxed) != kNone; };
    if (trace) {
        trace->compacted = true;
        trace->keptTriangles = parallelPack(nt, kept);
        trace->keptPoints = parallelPack(np, isUsed);
    }
    const size_t keptPoints = compactInPlace(mesh.points, isUsed, [&](size_t p, size_t to) {
        index[p].store(std::uint32_t(to), std::memory_order_relaxed);
        return mesh.points[p];
    });
    st.unusedPoints = np - keptPoints;
    auto newIndex = [&](std::uint32_t p) { return index[p].load(std::memory_order_relaxed); };
    const size_t keptTriangles = compactInPlace(mesh.triangles, kept, [&](size_t t, size_t) {
        const openvdb::Vec3I tri = mergedTriangle(mesh.triangles[t]);
        return openvdb::Vec3I(newIndex(tri[0]), newIndex(tri[1]), newIndex(tri[2]));
    });
    st.removedTriangles = nt - keptTriangles;
    return st;
}

SampleWeldStats weldPointsAtSamples(PolygonMesh& mesh, std::vector<SamplePoint>& atSamples, SampleWeldTrace* trace)
{
    if (trace) *trace = SampleWeldTrace();
    if (atSamples.empty()) return SampleWeldStats();
    tbb::parallel_sort(atSamples.begin(), atSamples.end());
    // The samples with several points, each a group of atSamples[begin[g], begin[g + 1]),
    // represented by its lowest point.
    std::vector<size_t> begin;
    for (size_t i = 0; i < atSamples.size();) {
        size_t j = i + 1;
        while (j < atSamples.size() && atSamples[j].sample == atSamples[i].sample) ++j;
        if (j - i > 1) {
            begin.push_back(i);
            begin.push_back(j);
        }
        i = j;
    }
    if (begin.empty()) return SampleWeldStats();
    const size_t np = mesh.points.size();
    checkAllocation(saturatingMul(np, sizeof(std::uint32_t)),
        "welding the points that lie on samples (" + std::to_string(np) + " points)");
    SampleGroups groups;
    groups.into = hugeVector<std::uint32_t>(np, kNone);
    tbb::parallel_for(size_t(0), begin.size() / 2, [&](size_t g) {
        const std::uint32_t representative = atSamples[begin[2 * g]].point;
        for (size_t k = begin[2 * g]; k < begin[2 * g + 1]; ++k) groups.into[atSamples[k].point] = representative;
    });
    // A group's points in ascending order are its records in order (sorted by sample, then point);
    // its records are found from its representative when its merge is undone.
    std::unordered_map<std::uint32_t, size_t> firstRecord;
    return weldSampleGroups(mesh, std::move(groups),
        [&](std::uint32_t representative, std::uint32_t rank, std::uint32_t) {
            if (firstRecord.empty()) {
                for (size_t g = 0; g < begin.size(); g += 2) firstRecord.emplace(atSamples[begin[g]].point, begin[g]);
            }
            return atSamples[firstRecord.at(representative) + rank].apart;
        },
        trace);
}

} // namespace detail
} // namespace bccvdb

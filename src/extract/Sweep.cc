// Sweep.cc: one pass over the cells yields the counts at every isovalue (difference arrays).
#include "CellBlocks.h"

#include <bccvdb/extract/Sweep.h>

#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

namespace bccvdb {

namespace {

using namespace detail;

struct Histogram {
    std::vector<std::int64_t> cells, triangles; // difference arrays, size K + 1
    std::uint64_t visited = 0, blocksVisited = 0;
    explicit Histogram(size_t k) : cells(k + 1, 0), triangles(k + 1, 0) {}
    void join(const Histogram& o)
    {
        for (size_t i = 0; i < cells.size(); ++i) {
            cells[i] += o.cells[i];
            triangles[i] += o.triangles[i];
        }
        visited += o.visited;
        blocksVisited += o.blocksVisited;
    }
};

/// The steps of one sweep over the candidate blocks of a volume.
template<typename TreeT>
struct IsovalueSweep {
    using Accessor = typename BlockScan<TreeT>::Accessor;
    const TreeT& primaryTree;
    const TreeT* secondaryTree;
    const std::vector<double>& isos;
    const std::vector<PreparedCell>& cells;
    Boundary boundary;

    /// First isovalue index strictly above @a v: the isovalues for which a vertex of value v is
    /// "above" (value >= iso) end there.
    size_t firstAbove(double v) const
    {
        return size_t(std::upper_bound(isos.begin(), isos.end(), v) - isos.begin());
    }

    /// The blocks of @a range: each whose value range meets an isovalue is gathered into a
    /// window, and each of its cells adds its case intervals (addCell).
    Histogram sweepBlocks(const BlockScan<TreeT>& scan, const tbb::blocked_range<size_t>& range, Histogram h) const
    {
        std::vector<float> values(2 * kWinVoxels);
        std::vector<std::uint8_t> active(2 * kWinVoxels);
        std::vector<std::uint32_t> bins(2 * kWinVoxels);
        Accessor acc[2] = {Accessor(primaryTree), Accessor(secondaryTree ? *secondaryTree : primaryTree)};
        for (size_t b = range.begin(); b < range.end(); ++b) {
            const ValueRange vr = scan.neighbourhoodRange(b, acc);
            // The block can only matter for isovalues in (lo, hi]; skip it if there are none.
            if (firstAbove(vr.lo) >= firstAbove(vr.hi)) continue;
            ++h.blocksVisited;
            scan.gather(b, acc, values.data(), active.data());
            // A vertex of value v is below isovalue k exactly when k >= firstAbove(v): one
            // search per sample of the window instead of two per case interval of every cell.
            for (size_t w = 0; w < values.size(); ++w) bins[w] = std::uint32_t(firstAbove(values[w]));
            for (int x = 0; x < kBlock; ++x) {
                for (int y = 0; y < kBlock; ++y) {
                    for (int z = 0; z < kBlock; ++z) {
                        const int shift = windowIndex(x, y, z) - windowIndex(0, 0, 0);
                        for (const PreparedCell& cell : cells) addCell(cell, shift, values, active, bins, h);
                    }
                }
            }
        }
        return h;
    }

    /// One cell of the window at @a shift: if the boundary rule meshes it, the isovalue
    /// intervals over which its case is constant, each adding the case's cells and triangles to
    /// the difference arrays.
    void addCell(const PreparedCell& cell, int shift, const std::vector<float>& values,
        const std::vector<std::uint8_t>& active, const std::vector<std::uint32_t>& bins, Histogram& h) const
    {
        std::pair<std::uint32_t, unsigned> sorted[9];
        const int nv = int(cell.window.size());
        int anyActive = 0, allActive = 1, allPrimaryActive = 1;
        std::uint32_t binLo = std::numeric_limits<std::uint32_t>::max(), binHi = 0;
        for (int i = 0; i < nv; ++i) {
            const int w = cell.window[i] + shift;
            sorted[i] = {bins[w], 1u << i};
            binLo = std::min(binLo, bins[w]);
            binHi = std::max(binHi, bins[w]);
            anyActive |= active[w];
            allActive &= active[w];
            if (cell.vertices[i].lattice == Lattice::Primary) allPrimaryActive &= active[w];
        }
        if (!cellIsMeshed(boundary, anyActive, allActive, allPrimaryActive)) return;
        ++h.visited;
        // All vertices on one side of every isovalue: no case but 0 or full.
        // (A centre vertex, the mean, lies between them.)
        if (binLo == binHi) return;
        int n = nv;
        if (cell.centre) {
            // The same mean as the extractor computes, so both agree exactly.
            double sum = 0.0;
            for (int i = 0; i < nv; ++i) sum += values[cell.window[i] + shift];
            sorted[n++] = {std::uint32_t(firstAbove(sum / nv)), 1u << nv};
        }
        for (int i = 1; i < n; ++i) { // insertion sort: n <= 9
            const auto key = sorted[i];
            int j = i - 1;
            for (; j >= 0 && sorted[j].first > key.first; --j) sorted[j + 1] = sorted[j];
            sorted[j + 1] = key;
        }
        const unsigned fullReal = (1u << nv) - 1;
        unsigned caseIndex = 0;
        const CaseTable& table = *cell.table;
        for (int j = 0; j + 1 < n; ++j) {
            caseIndex |= sorted[j].second;
            // Case caseIndex holds for isovalue indices [k0, k1): vertices of equal bins change
            // sides together, so their order is moot.
            const size_t k0 = sorted[j].first;
            const size_t k1 = sorted[j + 1].first;
            if (k0 >= k1) continue;
            const unsigned real = caseIndex & fullReal;
            if (real == 0 || real == fullReal) continue;
            const int tris = table.triangleCount(int(caseIndex));
            h.cells[k0] += 1;
            h.cells[k1] -= 1;
            h.triangles[k0] += tris;
            h.triangles[k1] -= tris;
        }
    }
};

/// The counts at every isovalue: prefix sums of the difference arrays.
SweepCounts countsFrom(const Histogram& total, Method method, const std::vector<double>& isos, std::uint64_t blocks)
{
    const size_t K = isos.size();
    SweepCounts out;
    out.method = method;
    out.isovalues = isos;
    out.cellsIntersected.resize(K);
    out.triangles.resize(K);
    std::int64_t c = 0, t = 0;
    for (size_t k = 0; k < K; ++k) {
        c += total.cells[k];
        t += total.triangles[k];
        out.cellsIntersected[k] = std::uint64_t(c);
        out.triangles[k] = std::uint64_t(t);
    }
    out.cellsVisited = total.visited;
    out.blocks = blocks;
    out.blocksVisited = total.blocksVisited;
    return out;
}

template<typename TreeT>
SweepCounts sweepImpl(const TreeT& primaryTree, const TreeT* secondaryTree, Method method,
    const std::vector<double>& isos, const ExtractionOptions& options)
{
    for (size_t i = 0; i < isos.size(); ++i) {
        if (!std::isfinite(isos[i]) || (i > 0 && !(isos[i] > isos[i - 1]))) {
            OPENVDB_THROW(openvdb::ValueError, "sweep isovalues must be finite and strictly increasing");
        }
    }
    const std::vector<PreparedCell> cells = prepareCells(methodCells(method));
    const IsovalueSweep<TreeT> sweep{primaryTree, secondaryTree, isos, cells, options.boundary};
    const size_t K = isos.size();
    Histogram total(K);
    std::uint64_t blocks = 0;
    std::uint64_t& passes = cellPassCounter(); // the caller's, whichever thread runs the pass
    auto run = [&] {
        // Every pass, the scan's included, runs in the caller's arena.
        const std::string what = "sweeping " + std::to_string(K) + " isovalues with " + methodName(method);
        Progress progress(options.interrupter, what.c_str());
        const BlockScan<TreeT> scan(primaryTree, secondaryTree, nullptr, what, progress, 0.0, 0.1);
        blocks = scan.size();
        ++passes;
        progress.beginStage(0.1, 1.0, scan.size());
        total = tbb::parallel_reduce(tbb::blocked_range<size_t>(0, scan.size(), 4), Histogram(K),
            [&](const tbb::blocked_range<size_t>& range, Histogram h) {
                h = sweep.sweepBlocks(scan, range, std::move(h));
                progress.advance(range.size());
                return h;
            },
            [](Histogram a, const Histogram& b) {
                a.join(b);
                return a;
            });
    };
    if (options.threads > 0) {
        tbb::task_arena arena(options.threads);
        arena.execute(run);
    } else {
        run();
    }
    return countsFrom(total, method, isos, blocks);
}

} // namespace

template<typename TreeT>
SweepCounts sweepIsovalues(const BccGrid<TreeT>& grid, Method method,
    const std::vector<double>& isovalues, const ExtractionOptions& options)
{
    if (!isBccMethod(method)) {
        OPENVDB_THROW(openvdb::ValueError, "the BCC sweep takes a BCC method, not mc");
    }
    return sweepImpl(grid.primary().tree(), &grid.secondary().tree(), method, isovalues, options);
}

template<typename GridT>
SweepCounts sweepIsovaluesCartesian(const GridT& grid, const std::vector<double>& isovalues,
    const ExtractionOptions& options)
{
    return sweepImpl<typename GridT::TreeType>(grid.tree(), nullptr, Method::MC, isovalues, options);
}

std::vector<double> byteIsovalues()
{
    std::vector<double> out(255);
    for (int k = 0; k < 255; ++k) out[k] = k + 0.5;
    return out;
}

template SweepCounts sweepIsovalues(const BccGrid<openvdb::FloatTree>&, Method,
    const std::vector<double>&, const ExtractionOptions&);
template SweepCounts sweepIsovaluesCartesian(const openvdb::FloatGrid&,
    const std::vector<double>&, const ExtractionOptions&);
template SweepCounts sweepIsovalues(const BccGrid<openvdb::DoubleTree>&, Method,
    const std::vector<double>&, const ExtractionOptions&);
template SweepCounts sweepIsovaluesCartesian(const openvdb::DoubleGrid&,
    const std::vector<double>&, const ExtractionOptions&);

} // namespace bccvdb

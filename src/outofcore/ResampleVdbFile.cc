// ResampleVdbFile.cc: a .vdb file's Cartesian grid resampled to BCC slab by slab into a .vdb
// file (ResampleVdbFile.h).
#include <bccvdb/outofcore/ResampleVdbFile.h>

#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/io/BccVdbLeafWriter.h>
#include <bccvdb/io/VdbIO.h>
#include <bccvdb/resample/BccLeafResampler.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

namespace bccvdb {

namespace {

/// Output leaves made and handed to the writer at a time: their values are held only until the
/// writer has spooled them.
constexpr size_t kLeafBatch = 4096;

/// Adds the time it lives to a sum of seconds.
struct Stopwatch {
    double& sum;
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    explicit Stopwatch(double& s) : sum(s) {}
    ~Stopwatch() { sum += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
};

int floorTo(int x, int unit) { return int(std::floor(double(x) / unit)) * unit; }

/// A slab read of the file as a grid of @a TreeT's values: float and double grids as stored,
/// integer grids as float (toFloatGrid, as the tool converts them).
template <typename TreeT>
typename openvdb::Grid<TreeT>::Ptr readAs(const VdbSlabReader& file, const VdbSlabReader::CartesianGrid& g, int xmin, int xmax)
{
    const openvdb::GridBase::Ptr grid = file.readSlab(g, xmin, xmax);
    if constexpr (std::is_same_v<TreeT, openvdb::FloatTree>) {
        return toFloatGrid(grid);
    } else {
        return openvdb::gridPtrCast<openvdb::Grid<TreeT>>(grid);
    }
}

template <typename TreeT>
OutOfCoreResampleResult resample(const VdbSlabReader& file, const VdbSlabReader::CartesianGrid& g,
    const std::string& vdbPath, const OutOfCoreResampleOptions& options)
{
    using GridT = openvdb::Grid<TreeT>;
    using LeafT = typename TreeT::LeafNodeType;
    OutOfCoreResampleResult result;
    const std::string what = "Cartesian grid '" + g.name + "' of '" + file.path() + "'";
    if (g.bounds.empty()) OPENVDB_THROW(openvdb::ValueError, what << " has no active voxels to resample");
    const ResampleOptions& ro = options.resample;
    const std::uint64_t room = memoryHeadroomBytes() / 2;

    // Pass 1: the summary of the whole grid, from disjoint reads of whole lower nodes.
    typename GridT::Ptr first; // a read's grid: the background, transform and metadata
    ResampleInputSummary whole;
    {
        Stopwatch watch(result.summarySeconds);
        Progress progress(ro.interrupter, "reading the grid's values");
        int width = 4096;
        const int lo = floorTo(g.bounds.min().x(), 128), hi = g.bounds.max().x();
        while (width > 128 && file.slabBytes(g, lo, lo + width - 1) > room) width /= 2;
        progress.beginStage(0.0, 1.0, std::uint64_t((hi - lo) / width + 1));
        for (int x = lo; x <= hi; x += width) {
            const typename GridT::Ptr part = readAs<TreeT>(file, g, x, x + width - 1);
            result.mostReadBytes = std::max(result.mostReadBytes, file.slabBytes(g, x, x + width - 1));
            ++result.reads;
            whole.join(summarizeResampleInput(part->tree(), ro.threaded));
            if (!first) first = part;
            progress.advance();
        }
    }
    if (!whole.any) OPENVDB_THROW(openvdb::ValueError, what << " has no active voxels to resample");
    const BccLeafResampler<TreeT> resampler(ro, first->transform(), first->background(), whole);
    result.spacing = resampler.scale() * resampler.voxelSize();

    // Output indices along x that may get leaves: the reach of the active box, on both lattices.
    const double s = resampler.scale();
    const double reach = (ro.filter == ResampleFilter::Kaiser ? ro.kaiserRadius : 1.0) + 1.0;
    const int out0 = floorTo(int(std::floor((whole.activeBox.min().x() - reach) / s)) - 2, 8);
    const int out1 = int(std::ceil((whole.activeBox.max().x() + reach) / s)) + 2;
    auto readRange = [&](int x0, int width) {
        std::pair<int, int> r(std::numeric_limits<int>::max(), std::numeric_limits<int>::lowest());
        for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
            const auto reach = resampler.inputReach(l, x0, x0 + width - 8);
            r.first = std::min(r.first, reach.first);
            r.second = std::max(r.second, reach.second);
        }
        return r;
    };
    int width = options.slabWidth;
    if (width <= 0) {
        for (width = 1024; width > 8; width /= 2) {
            std::uint64_t most = 0;
            for (int x = out0; x <= out1; x += width) {
                const auto r = readRange(x, width);
                most = std::max(most, file.slabBytes(g, r.first, r.second));
            }
            if (most <= room) break;
        }
    } else if (width % 8 != 0) {
        OPENVDB_THROW(openvdb::ValueError, "the slab width must be a multiple of 8, got " << width);
    }
    result.slabWidth = width;

    // Pass 2: each slab's leaves from its read, to the writer.
    BccGrid<TreeT> description = resampler.emptyOutput(*first);
    first.reset();
    BccVdbLeafWriter<TreeT> writer(vdbPath, description, g.gridClass == openvdb::GRID_LEVEL_SET, options.inputs);
    {
        Stopwatch watch(result.resampleSeconds);
        Progress progress(ro.interrupter, "resampling to BCC out of core");
        progress.beginStage(0.0, 1.0, std::uint64_t((out1 - out0) / width + 1));
        std::vector<std::unique_ptr<LeafT>> leaves;
        for (int x = out0; x <= out1; x += width) {
            const auto r = readRange(x, width);
            const typename GridT::Ptr part = readAs<TreeT>(file, g, r.first, r.second);
            result.mostReadBytes = std::max(result.mostReadBytes, file.slabBytes(g, r.first, r.second));
            ++result.reads;
            ++result.slabs;
            for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
                const int li = l == Lattice::Primary ? 0 : 1;
                std::vector<openvdb::Coord> origins = resampler.candidates(part->tree(), l);
                origins.erase(std::remove_if(origins.begin(), origins.end(),
                                  [&](const openvdb::Coord& c) { return c.x() < x || c.x() > x + width - 1; }),
                    origins.end());
                for (size_t b = 0; b < origins.size(); b += kLeafBatch) {
                    const std::vector<openvdb::Coord> batch(
                        origins.begin() + std::ptrdiff_t(b), origins.begin() + std::ptrdiff_t(std::min(origins.size(), b + kLeafBatch)));
                    const std::uint64_t bytes = resampler.leavesBytes(batch);
                    std::ostringstream text;
                    text << "resampling x " << x << " to " << x + width - 1 << " of " << what << " to BCC";
                    checkAllocation(bytes, text.str());
                    result.mostLeafBytes = std::max(result.mostLeafBytes, bytes);
                    progress.check();
                    resampler.makeLeaves(part->tree(), l, batch, leaves, nullptr);
                    for (std::unique_ptr<LeafT>& leaf : leaves) {
                        if (!leaf) continue;
                        ++result.leaves[li];
                        result.samples[li] += leaf->onVoxelCount();
                        openvdb::CoordBBox box;
                        leaf->evalActiveBoundingBox(box, true);
                        result.activeBox[li].expand(box);
                        writer.add(l, std::move(leaf));
                    }
                }
            }
            progress.advance();
        }
    }
    result.topologyBytes = writer.heldBytes();
    result.spoolBytes = writer.spoolBytes();
    {
        Stopwatch watch(result.writeSeconds);
        writer.finish(ro.interrupter);
    }
    return result;
}

} // namespace

OutOfCoreResampleResult resampleVdbFileToBcc(const VdbSlabReader& file, const VdbSlabReader::CartesianGrid& g,
    const std::string& vdbPath, const OutOfCoreResampleOptions& options)
{
    std::vector<std::string> inputs = options.inputs;
    inputs.push_back(file.path());
    OutOfCoreResampleOptions opt = options;
    opt.inputs = inputs;
    if (g.valueType == "double") return resample<openvdb::DoubleTree>(file, g, vdbPath, opt);
    if (g.valueType == "float" || g.valueType == "int32" || g.valueType == "int64") {
        return resample<openvdb::FloatTree>(file, g, vdbPath, opt);
    }
    OPENVDB_THROW(openvdb::ValueError, "Cartesian grid '" << g.name << "' of '" << file.path() << "' holds "
                                                          << g.valueType
                                                          << " values; only float, double, int32 and int64 grids resample");
}

} // namespace bccvdb

// ResampleVdbFile.cc: a .vdb file's Cartesian grid resampled to BCC slab by slab into a .vdb
// file (ResampleVdbFile.h).
#include <bccvdb/outofcore/ResampleVdbFile.h>

#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/io/BccVdbLeafWriter.h>
#include <bccvdb/io/VdbIO.h>
#include <bccvdb/resample/BccLeafResampler.h>

#include "OutOfCoreSteps.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

namespace bccvdb {

namespace {

/// The lower internal nodes' width: reads of whole ones never split a node (VdbSlabReader::slabBox()).
constexpr int kLowerNodeWidth = 128;

/// Output leaves made and handed to the writer at a time: their values are held only until the
/// writer has spooled them.
constexpr size_t kLeafBatch = 1024;

using outofcore_detail::Stopwatch;
using outofcore_detail::releaseFreedMemoryUnderBound;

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
    if (g.activeBox.empty()) OPENVDB_THROW(openvdb::ValueError, what << " has no active voxels to resample");
    const ResampleOptions& ro = options.resample;
    AtomicFile::checkNotAnInput(vdbPath, options.inputs); // before any reading
    const std::uint64_t room = memoryHeadroomBytes() / 2;

    checkOutOfCoreReadWidth(options.readWidth);
    int width = options.readWidth;

    // Pass 1: the summary of the whole grid. The active box is the file check's (exact, from the
    // leaves' value masks); the values' range and integrality come from disjoint reads of whole
    // lower nodes, until the rounding is known to be off (a value that is no integer, or no
    // rounding asked for) or every read has been made.
    typename GridT::Ptr first; // a read's grid: the background, transform and metadata
    ResampleInputSummary whole;
    {
        Stopwatch watch(result.summarySeconds);
        Progress progress(ro.interrupter, "reading the grid's values");
        const int lo = floorTo(g.bounds.min().x(), kLowerNodeWidth), hi = g.bounds.max().x();
        int step = width;
        if (step == 0) {
            for (step = 4096; step > kLowerNodeWidth; step /= 2) {
                std::uint64_t most = 0;
                for (int x = lo; x <= hi; x += step) most = std::max(most, file.slabBytes(g, x, x + step - 1));
                if (most <= room) break;
            }
        }
        progress.beginStage(0.0, 1.0, std::uint64_t((hi - lo) / step + 1));
        for (int x = lo; x <= hi; x += step) {
            {
                const typename GridT::Ptr part = readAs<TreeT>(file, g, x, x + step - 1);
                result.mostReadBytes = std::max(result.mostReadBytes, file.slabBytes(g, x, x + step - 1));
                ++result.reads;
                whole.join(summarizeResampleInput(part->tree(), ro.threaded));
                if (!first) {
                    first = part;
                    first->clear(); // only its background, transform and metadata are kept
                }
            }
            releaseFreedMemoryUnderBound();
            progress.advance();
            const bool roundingOff = ro.integerValues == IntegerValues::No ||
                                     (ro.integerValues == IntegerValues::Detect && whole.any && !whole.allInteger);
            if (roundingOff) break;
        }
    }
    whole.any = true;
    whole.activeBox = g.activeBox;
    const BccLeafResampler<TreeT> resampler(ro, first->transform(), first->background(), whole);
    result.spacing = resampler.scale() * resampler.voxelSize();
    result.inputActiveBox = whole.activeBox;

    // Output leaf columns along x that may get leaves: the reach of the active box, both lattices.
    const double s = resampler.scale();
    const double reach = (ro.filter == ResampleFilter::Kaiser ? ro.kaiserRadius : 1.0) + 1.0;
    const int out0 = floorTo(int(std::floor((whole.activeBox.min().x() - reach) / s)) - 2, 8);
    const int out1 = int(std::ceil((whole.activeBox.max().x() + reach) / s)) + 2;
    // The input a column of leaves (origin x) reads, on either lattice.
    auto columnReach = [&](int x) {
        const auto p = resampler.inputReach(Lattice::Primary, x, x), q = resampler.inputReach(Lattice::Secondary, x, x);
        return std::make_pair(std::min(p.first, q.first), std::max(p.second, q.second));
    };
    const int first0 = floorTo(columnReach(out0).first, kLowerNodeWidth);
    // Windows start at first0 and step by (width - one lower node), so that every column's reach
    // lies in one of them.
    auto windowBytes = [&](int w) {
        std::uint64_t most = 0;
        for (int a = first0; a <= columnReach(out1).second; a += w - kLowerNodeWidth) {
            most = std::max(most, file.slabBytes(g, a, a + w - 1));
        }
        return most;
    };
    if (width == 0) {
        for (width = 4096; width > 2 * kLowerNodeWidth && windowBytes(width) > room; width /= 2) {}
    }
    result.readWidth = width;

    // Pass 2: each window's columns of leaves, to the writer.
    BccGrid<TreeT> description = resampler.emptyOutput(*first);
    if (!options.volumeName.empty()) description.setName(options.volumeName);
    first.reset();
    BccVdbLeafWriter<TreeT> writer(vdbPath, description, g.gridClass == openvdb::GRID_LEVEL_SET, options.inputs);
    {
        Stopwatch watch(result.resampleSeconds);
        Progress progress(ro.interrupter, "resampling to BCC out of core");
        progress.beginStage(0.0, 1.0, std::uint64_t((out1 - out0) / 8 + 1));
        std::vector<std::unique_ptr<LeafT>> leaves;
        int x = out0;
        for (int a = first0; x <= out1; a += width - kLowerNodeWidth) {
            const int b = a + width - 1;
            int xEnd = x;
            while (xEnd <= out1 && columnReach(xEnd).second <= b) xEnd += 8;
            if (xEnd == x) continue;
            if (columnReach(x).first < a) {
                OPENVDB_THROW(openvdb::ValueError, "resampling out of core: a column's reach is wider than a lower node");
            }
            typename GridT::Ptr part = readAs<TreeT>(file, g, a, b);
            result.mostReadBytes = std::max(result.mostReadBytes, file.slabBytes(g, a, b));
            ++result.reads;
            ++result.slabs;
            for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
                const int li = l == Lattice::Primary ? 0 : 1;
                std::vector<openvdb::Coord> origins = resampler.candidates(part->tree(), l);
                origins.erase(std::remove_if(origins.begin(), origins.end(),
                                  [&](const openvdb::Coord& c) { return c.x() < x || c.x() >= xEnd; }),
                    origins.end());
                for (size_t i = 0; i < origins.size(); i += kLeafBatch) {
                    const std::vector<openvdb::Coord> batch(origins.begin() + std::ptrdiff_t(i),
                        origins.begin() + std::ptrdiff_t(std::min(origins.size(), i + kLeafBatch)));
                    const std::uint64_t bytes = resampler.leavesBytes(batch);
                    std::ostringstream text;
                    text << "resampling x " << x << " to " << xEnd - 1 << " of " << what << " to BCC";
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
            part.reset();
            leaves.clear();
            releaseFreedMemoryUnderBound();
            progress.advance(std::uint64_t((xEnd - x) / 8));
            x = xEnd;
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

bool resamplesOutOfCore(const std::string& valueType)
{
    return valueType == "float" || valueType == "double" || valueType == "int32" || valueType == "int64";
}

void checkOutOfCoreReadWidth(int width)
{
    if (width != 0 && (width % kLowerNodeWidth != 0 || width < 2 * kLowerNodeWidth)) {
        OPENVDB_THROW(openvdb::ValueError, "the read width must be 0 (picked from the memory) or a multiple of 128 "
                                           "input indices, at least 256; got " << width);
    }
}

OutOfCoreResampleResult resampleVdbFileToBcc(const VdbSlabReader& file, const VdbSlabReader::CartesianGrid& g,
    const std::string& vdbPath, const OutOfCoreResampleOptions& options)
{
    std::vector<std::string> inputs = options.inputs;
    inputs.push_back(file.path());
    OutOfCoreResampleOptions opt = options;
    opt.inputs = inputs;
    if (resamplesOutOfCore(g.valueType)) {
        const OutOfCoreResampleResult r = g.valueType == "double" ? resample<openvdb::DoubleTree>(file, g, vdbPath, opt)
                                                                  : resample<openvdb::FloatTree>(file, g, vdbPath, opt);
        releaseFreedMemoryUnderBound(); // the writer's topology, for what runs next under the bound
        return r;
    }
    OPENVDB_THROW(openvdb::ValueError, "Cartesian grid '" << g.name << "' of '" << file.path() << "' holds "
                                                          << g.valueType
                                                          << " values; only float, double, int32 and int64 grids resample");
}

} // namespace bccvdb

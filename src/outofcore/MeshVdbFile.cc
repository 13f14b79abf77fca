// MeshVdbFile.cc: a .vdb file's BCC volume meshed slab by slab into a PLY file (MeshVdbFile.h).
#include <bccvdb/outofcore/MeshVdbFile.h>

#include <bccvdb/core/ErrorMessage.h>
#include <bccvdb/core/Gradient.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/core/TreeMemory.h>
#include <bccvdb/extract/Region.h>
#include <bccvdb/extract/RegionStream.h>
#include <bccvdb/io/PlyStreamWriter.h>

#include "OutOfCoreSteps.h"

#include <algorithm>
#include <deque>
#include <limits>
#include <memory>
#include <sstream>

namespace bccvdb {

namespace {

/// What a slab's region reads beyond it (Region.h).
constexpr int kSlabHalo = kRegionReadHalo;

/// A planning figure for a slab's region mesh, per leaf of the slab (both lattices): measured
/// 3.7 KiB for MMH on a level-set sphere (RegionMeshStream::heldBytes()); MT makes 2.2 times the
/// triangles.
constexpr std::uint64_t kMeshBytesPerLeaf = 8 << 10;

using outofcore_detail::Stopwatch;

/// Leaves (both lattices) in the columns of leaves that x in [x0, x1] meets.
std::uint64_t leavesInColumns(const VdbSlabReader::Volume& v, int x0, int x1)
{
    return VdbSlabReader::leavesInColumns(v, 0, x0, x1) + VdbSlabReader::leavesInColumns(v, 1, x0, x1);
}

std::vector<openvdb::CoordBBox> slabsOf(const openvdb::CoordBBox& domain, int width)
{
    // Slabs start at multiples of 8 (then pieces can end at the slabs' seams), the first at
    // the domain's block.
    openvdb::CoordBBox d = domain;
    d.min().setX(d.min().x() & ~7);
    return partitionRegion(d, openvdb::Coord(width, d.dim().y(), d.dim().z()));
}

/// Reads span at least this many indices along x (they are widened to whole lower nodes,
/// VdbSlabReader::slabBox(), so narrow slabs share them anyway).
constexpr int kMinReadSpan = 128;

/// How the volume is cut: slabs of @a width anchors along x, and reads of the file that span at
/// least @a readSpan indices (a read builds the trees' whole topology and unpacks every leaf,
/// VdbSlabReader, so slabs share reads as wide as the memory allows).
struct SlabPlan {
    int width = 0;
    int readSpan = 0;
    /// What is read for the slab of anchors [x0, x1] when a new read is needed: its samples and
    /// halo, and on to the read span.
    std::pair<int, int> read(int x0, int x1) const
    {
        return {x0 - kSlabHalo, std::max(x1 + kSlabHalo, x0 - kSlabHalo + readSpan - 1)};
    }
};

/// What meshing the slab @a s is expected to hold at most under @a plan: the read in progress
/// (the topology while it reads, then its own leaves; the read before it goes first) and the
/// meshes of the slabs the merge holds (about 56 indices and one at each end, RegionStream.h),
/// each as large as this one's, and half again while a piece is merged (the trimmed copies and
/// the merged piece).
std::uint64_t expectedPeak(const VdbSlabReader& file, const VdbSlabReader::Volume& v, const openvdb::CoordBBox& s,
    const SlabPlan& plan)
{
    const auto [x0, x1] = plan.read(s.min().x(), s.max().x());
    const std::uint64_t slabs = (56 + std::uint64_t(plan.width) - 1) / std::uint64_t(plan.width) + 2;
    const std::uint64_t meshes =
        saturatingMul(saturatingMul(leavesInColumns(v, s.min().x(), s.max().x()), saturatingMul(kMeshBytesPerLeaf, slabs)), 3) / 2;
    return saturatingAdd(file.slabBytes(v, x0, x1), meshes);
}

/// The widest slabs (of 1024, 512, ..., 8 anchors, or @a width when given) and then the widest
/// reads whose expected peak fits in half the memory that may be used (MemoryBudget.h).
SlabPlan planSlabs(const VdbSlabReader& file, const VdbSlabReader::Volume& v, const openvdb::CoordBBox& domain, int width)
{
    const std::uint64_t room = memoryHeadroomBytes() / 2;
    auto worst = [&](const SlabPlan& plan) {
        std::uint64_t w = 0;
        for (const openvdb::CoordBBox& s : slabsOf(domain, plan.width)) w = std::max(w, expectedPeak(file, v, s, plan));
        return w;
    };
    std::vector<int> widths = {width};
    if (width == 0) widths = {1024, 512, 256, 128, 64, 32, 16, 8};
    SlabPlan plan;
    for (int w : widths) {
        plan = {w, std::max(w + 2 * kSlabHalo, kMinReadSpan)};
        if (worst(plan) <= room) break;
    }
    const int all = domain.dim().x() + 2 * kSlabHalo;
    for (int span : {all, 4096, 2048, 1024, 512, 384, 256, 192}) {
        if (span <= plan.readSpan) break;
        const SlabPlan wider{plan.width, span};
        if (worst(wider) <= room) return wider;
    }
    return plan;
}

} // namespace

OutOfCoreResult meshVdbFileToPly(const VdbSlabReader& file, const VdbSlabReader::Volume& v, double iso,
    Method method, const std::string& plyPath, const OutOfCoreOptions& options)
{
    if (method == Method::MC) {
        OPENVDB_THROW(openvdb::ValueError, "meshing '" << v.name << "' out of core: Marching Cubes meshes Cartesian "
                                                       "grids, and this is a BCC volume (use a BCC method)");
    }
    if (options.slabWidth < 0 || options.slabWidth > (1 << 24)) {
        OPENVDB_THROW(openvdb::ValueError, "a slab width must be 1 to 2^24 anchors (or 0 to choose one), not "
                                               << options.slabWidth);
    }
    OutOfCoreResult result;
    const openvdb::CoordBBox domain = regionDomain(v.bounds[0], v.bounds[1], method);
    if (domain.empty()) OPENVDB_THROW(openvdb::ValueError, "'" << v.name << "' is empty");
    const SlabPlan plan = planSlabs(file, v, domain, options.slabWidth);
    result.slabWidth = plan.width;
    result.readSpan = plan.readSpan;
    const std::vector<openvdb::CoordBBox> slabs = slabsOf(domain, result.slabWidth);
    result.slabs = slabs.size();

    ExtractionOptions regionOpt = options.extraction;
    regionOpt.gradientNormals = false; // the merged points get them, from their slab's samples
    regionOpt.interrupter = nullptr;   // one progress for the whole, below
    const bool normals = options.extraction.gradientNormals;
    std::vector<std::string> inputs = options.inputs;
    inputs.push_back(file.path()); // never written over, whatever the caller says
    PlyStreamWriter ply(plyPath, normals, options.binary, inputs, options.extraction.interrupter);

    // The slabs' samples, while their points may still come (for the normals). Slabs share
    // reads (SlabPlan).
    struct HeldSlab {
        int x0, x1;
        std::shared_ptr<const BccFloatGrid> grid;
    };
    std::shared_ptr<const BccFloatGrid> lastRead;
    openvdb::CoordBBox lastBox;
    std::deque<HeldSlab> held;
    bool anyValue = false;
    float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
    double tRead = 0, tExtract = 0, tPush = 0, tSink = 0;
    RegionMeshStream stream(
        [&](StreamedMeshPiece& piece) {
            const Stopwatch timing(tSink); // normals and writing
            std::vector<openvdb::Vec3s> n;
            if (normals) {
                // Runs of points by slab (keys ascend, and so do their samples' x).
                n.reserve(piece.points.size());
                size_t i = 0, h = 0;
                while (i < piece.points.size()) {
                    const int x = regionKeySample(piece.pointKeys[i]).x();
                    while (h < held.size() && held[h].x1 < x) ++h;
                    if (h == held.size() || held[h].x0 > x) throw std::logic_error("meshVdbFileToPly: a point's slab is gone");
                    PolygonMesh run;
                    while (i < piece.points.size() && regionKeySample(piece.pointKeys[i]).x() <= held[h].x1) {
                        run.points.push_back(piece.points[i++]);
                    }
                    const std::vector<openvdb::Vec3s> rn = gradientNormals(*held[h].grid, run);
                    n.insert(n.end(), rn.begin(), rn.end());
                }
            }
            ply.add(piece.points, n, piece.triangles);
            // Points whose edge's sample lies below committedTo have all come.
            while (!held.empty() && std::int64_t(held.front().x1) < piece.committedTo) held.pop_front();
        },
        options.extraction.threads);

    Progress progress(options.extraction.interrupter, ("meshing '" + v.name + "' slab by slab").c_str());
    progress.beginStage(0.0, 1.0, slabs.size());
    for (size_t k = 0; k < slabs.size(); ++k) {
        const openvdb::CoordBBox& s = slabs[k];
        try {
            // Held before the merge runs: the pieces it hands on may hold this slab's points.
            const openvdb::CoordBBox needed =
                VdbSlabReader::slabBox(s.min().x() - kSlabHalo, s.max().x() + kSlabHalo);
            if (!lastRead || !lastBox.isInside(needed)) {
                auto [x0, x1] = plan.read(s.min().x(), s.max().x());
                // Started early enough for the points still waiting for their normals (those of
                // the held slabs whose edges' samples lie at or beyond committedTo, within a
                // few indices of which the gradient reads), so that the read before can go now.
                // (At most one lower node further back than the read would start anyway, which
                // costs less than keeping the whole read before; further, that read stays until
                // its points are done.)
                bool covers = !normals || held.empty();
                if (!covers) {
                    const std::int64_t from = std::max<std::int64_t>(stream.committedTo(), held.front().x0) - 8;
                    if (from >= std::int64_t(VdbSlabReader::slabBox(x0, x1).min().x()) - 128) {
                        x0 = int(std::min<std::int64_t>(from, x0));
                        covers = true;
                    }
                }
                if (covers) {
                    for (HeldSlab& h : held) h.grid.reset();
                }
                lastRead.reset(); // before the next read, whose memory check counts what is held
                result.mostSlabBytes = std::max(result.mostSlabBytes, file.slabBytes(v, x0, x1));
                {
                    const Stopwatch timing(tRead);
                    lastRead = std::make_shared<const BccFloatGrid>(file.readSlab(v, x0, x1));
                }
                lastBox = VdbSlabReader::slabBox(x0, x1);
                if (covers) {
                    for (HeldSlab& h : held) h.grid = lastRead;
                }
                ++result.reads;
                if (lastRead->activeSampleCount() > 0) {
                    const std::pair<float, float> r = lastRead->valueRange();
                    lo = std::min(lo, r.first);
                    hi = std::max(hi, r.second);
                    anyValue = true;
                }
            }
            held.push_back({s.min().x(), s.max().x(), lastRead});
            const BccFloatGrid& grid = *lastRead;
            RegionMesh part;
            {
                const Stopwatch timing(tExtract);
                part = extractRegion(grid, s, iso, method, regionOpt);
            }
            if (!normals) held.pop_back();
            {
                const Stopwatch timing(tPush); // the merges, and the sink's normals and writing
                stream.push(std::move(part));
            }
        } catch (const NotEnoughMemoryError& e) {
            // The merge normally holds about 56 indices of slabs and one at each end
            // (RegionStream.h); more means it is waiting for a free plane: say so.
            if (std::uint64_t(stream.heldSlabs()) * std::uint64_t(result.slabWidth) <= 96 + 2 * std::uint64_t(result.slabWidth)) throw;
            std::ostringstream os;
            os << errorMessage(e) << " (meshing '" << v.name << "' out of core, the merge was holding " << stream.heldSlabs()
               << " slabs, " << formatBytes(stream.heldBytes())
               << ", waiting for an x-plane with no point on, or snapped onto, a sample near it; snapping, or "
                  "many samples at the isovalue, hold every slab: docs/regions.md)";
            throw NotEnoughMemoryError(os.str());
        }
        outofcore_detail::releaseFreedMemoryUnderBound();
        result.mostSlabsHeld = std::max(result.mostSlabsHeld, stream.heldSlabs());
        result.mostHeldBytes = std::max(result.mostHeldBytes, stream.heldBytes());
        progress.advance();
    }
    lastRead.reset();
    {
        const Stopwatch timing(tPush);
        result.stats = stream.finish();
    }
    result.readSeconds = tRead;
    result.extractSeconds = tExtract;
    result.writeSeconds = tSink;
    result.mergeSeconds = std::max(0.0, tPush - tSink);
    progress.finish();
    if (anyValue) {
        result.valueMin = lo;
        result.valueMax = hi;
    } else {
        OPENVDB_THROW(openvdb::ValueError, "'" << v.name << "' is empty");
    }
    if (result.stats.triangles == 0 && (iso <= lo || iso > hi)) {
        std::ostringstream os;
        os << "isovalue " << iso << " lies outside the values [" << lo << ", " << hi << "] of '" << v.name
           << "': there is no surface";
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    {
        const Stopwatch timing(result.writeSeconds); // the header and the records into place
        ply.commit();
    }
    return result;
}

} // namespace bccvdb

// MeshVdbFile.cc: a .vdb file's BCC volume meshed slab by slab into a PLY file (MeshVdbFile.h).
#include <bccvdb/outofcore/MeshVdbFile.h>

#include <bccvdb/core/ErrorMessage.h>
#include <bccvdb/core/Gradient.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/core/TreeMemory.h>
#include <bccvdb/extract/Region.h>
#include <bccvdb/extract/RegionStream.h>
#include <bccvdb/io/PlyStreamWriter.h>

#include <algorithm>
#include <deque>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <limits>
#include <memory>
#include <sstream>

namespace bccvdb {

namespace {

/// A slab's region cells read one sample beyond it, and its blocks' scan the leaves within two
/// blocks of its blocks (docs/regions.md, "How far the cells reach"): 8 for the block
/// alignment, 16 for the two blocks.
constexpr int kSlabHalo = 24;

/// A planning figure for a slab's region mesh, per leaf of the slab (both lattices): a level
/// set's band puts about 300 MMH and 700 MT triangles in a leaf's worth of samples, at about
/// 32 bytes a triangle with its points, keys and records.
constexpr std::uint64_t kMeshBytesPerLeaf = 24 << 10;

std::uint64_t leavesInSlab(const VdbSlabReader::Volume& v, int x0, int x1)
{
    const openvdb::CoordBBox box = VdbSlabReader::slabBox(x0, x1);
    std::uint64_t n = 0;
    for (int l = 0; l < 2; ++l) {
        for (const auto& c : v.leafColumns[l]) n += (c.first >= (box.min().x() >> 3) && c.first <= (box.max().x() >> 3)) ? c.second : 0;
    }
    return n;
}

std::vector<openvdb::CoordBBox> slabsOf(const openvdb::CoordBBox& domain, int width)
{
    // Slabs start at multiples of 8 (then pieces can end at the slabs' seams), the first at
    // the domain's block.
    openvdb::CoordBBox d = domain;
    d.min().setX(d.min().x() & ~7);
    return partitionRegion(d, openvdb::Coord(width, d.dim().y(), d.dim().z()));
}

/// The widest slab whose read and mesh, a few at a time, are expected to fit in half the memory.
int chooseSlabWidth(const VdbSlabReader& file, const VdbSlabReader::Volume& v, const openvdb::CoordBBox& domain)
{
    const std::uint64_t room = memoryHeadroomBytes() / 2;
    for (int w = 1024; w > 8; w /= 2) {
        std::uint64_t worst = 0;
        for (const openvdb::CoordBBox& s : slabsOf(domain, w)) {
            const int x0 = s.min().x() - kSlabHalo, x1 = s.max().x() + kSlabHalo;
            const std::uint64_t held = saturatingAdd(saturatingMul(3, file.slabBytes(v, x0, x1)),
                saturatingMul(leavesInSlab(v, x0, x1), saturatingMul(kMeshBytesPerLeaf, 56 / std::uint64_t(w) + 3)));
            worst = std::max(worst, held);
        }
        if (worst <= room) return w;
    }
    return 8;
}

} // namespace

OutOfCoreResult meshVdbFileToPly(const VdbSlabReader& file, const VdbSlabReader::Volume& v, double iso,
    Method method, const std::string& plyPath, const OutOfCoreOptions& options)
{
    if (method == Method::MC) {
        OPENVDB_THROW(openvdb::ValueError, "meshing '" << v.name << "' out of core: Marching Cubes meshes Cartesian "
                                                       "grids, and this is a BCC volume (use a BCC method)");
    }
    if (options.slabWidth < 0) {
        OPENVDB_THROW(openvdb::ValueError, "a slab width must be at least 1 anchor (or 0 to choose one), not " << options.slabWidth);
    }
    OutOfCoreResult result;
    const openvdb::CoordBBox domain = regionDomain(v.bounds[0], v.bounds[1], method);
    if (domain.empty()) OPENVDB_THROW(openvdb::ValueError, "'" << v.name << "' is empty");
    result.slabWidth = options.slabWidth > 0 ? options.slabWidth : chooseSlabWidth(file, v, domain);
    const std::vector<openvdb::CoordBBox> slabs = slabsOf(domain, result.slabWidth);
    result.slabs = slabs.size();

    ExtractionOptions regionOpt = options.extraction;
    regionOpt.gradientNormals = false; // the merged points get them, from their slab's samples
    regionOpt.interrupter = nullptr;   // one progress for the whole, below
    const bool normals = options.extraction.gradientNormals;
    std::vector<std::string> inputs = options.inputs;
    inputs.push_back(file.path()); // never written over, whatever the caller says
    PlyStreamWriter ply(plyPath, normals, options.binary, inputs, options.extraction.interrupter);

    // The slabs' samples, while their points may still come (for the normals). Reads are whole
    // lower nodes along x (VdbSlabReader::slabBox()), so narrow slabs share one.
    struct HeldSlab {
        int x0, x1;
        std::shared_ptr<const BccFloatGrid> grid;
    };
    std::shared_ptr<const BccFloatGrid> lastRead;
    openvdb::CoordBBox lastBox;
    std::deque<HeldSlab> held;
    bool anyValue = false;
    float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
    RegionMeshStream stream(
        [&](StreamedMeshPiece& piece) {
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
        const int x0 = s.min().x() - kSlabHalo, x1 = s.max().x() + kSlabHalo;
        result.mostSlabBytes = std::max(result.mostSlabBytes, file.slabBytes(v, x0, x1));
        try {
            // Held before the merge runs: the pieces it hands on may hold this slab's points.
            const openvdb::CoordBBox box = VdbSlabReader::slabBox(x0, x1);
            if (!lastRead || !lastBox.isInside(box)) {
                lastRead.reset(); // before the next read, whose memory check counts what is held
                lastRead = std::make_shared<const BccFloatGrid>(file.readSlab(v, x0, x1));
                lastBox = box;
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
            RegionMesh part = extractRegion(grid, s, iso, method, regionOpt);
            if (!normals) held.pop_back();
            stream.push(std::move(part));
        } catch (const NotEnoughMemoryError& e) {
            // The merge normally holds the slabs of about 80 indices (RegionStream.h); more
            // means it is waiting for a free plane, and that is what to say.
            if (std::uint64_t(stream.heldSlabs()) * std::uint64_t(result.slabWidth) <= 96 + 2 * std::uint64_t(result.slabWidth)) throw;
            std::ostringstream os;
            os << errorMessage(e) << " (meshing '" << v.name << "' out of core, the merge was holding " << stream.heldSlabs()
               << " slabs, " << formatBytes(stream.heldBytes())
               << ", waiting for an x-plane with no point on, or snapped onto, a sample near it; snapping, or "
                  "many samples at the isovalue, hold every slab: docs/regions.md)";
            throw NotEnoughMemoryError(os.str());
        }
#if defined(__GLIBC__)
        // The memory bound is checked against what the process holds (its resident set), and
        // glibc keeps what a slab freed unless asked to give it back.
        malloc_trim(0);
#endif
        result.mostSlabsHeld = std::max(result.mostSlabsHeld, stream.heldSlabs());
        result.mostHeldBytes = std::max(result.mostHeldBytes, stream.heldBytes());
        progress.advance();
    }
    lastRead.reset();
    result.stats = stream.finish();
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
    ply.commit();
    return result;
}

} // namespace bccvdb

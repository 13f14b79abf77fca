// vdb_bcc_mesh.cc: the -mesh action (extract an isosurface of the current volume).
#include "vdb_bcc_actions.h"

#include <bccvdb/analysis/MeshError.h>
#include <bccvdb/core/Gradient.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/extract/Region.h>

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

double meshIsovalue(const Action& a, const std::string& volumeName, openvdb::GridClass cls)
{
    // Like vdb_tool's -ls2mesh and -fog2mesh.
    if (!a.has("iso") && cls != openvdb::GRID_LEVEL_SET && cls != openvdb::GRID_FOG_VOLUME) {
        throw UsageError("-mesh: give the isovalue, iso=VALUE ('" + volumeName +
                         "' is neither a level set, meshed at 0 by default, nor a fog volume, at 0.5)");
    }
    return a.getDouble("iso", cls == openvdb::GRID_LEVEL_SET ? 0.0 : 0.5);
}

ExtractionOptions meshExtractionOptions(const Action& a, const ToolState& state)
{
    ExtractionOptions opt;
    opt.boundary = boundaryOption(a);
    opt.threads = a.getInt("threads", 0);
    opt.countVisitedCells = true; // reported
    opt.interrupter = state.interrupter;
    opt.gradientNormals = a.get("normals", "gradient") == "gradient";
    opt.weldSamplePoints = a.get("weld", "on") == "on";
    opt.snap = parseSnap(a.get("snap", "0"), false).front();
    return opt;
}

void printMeshStats(const std::string& meshName, const ExtractionStats& st, double snap, double secondsTaken)
{
    std::ostringstream os;
    os << "mesh " << meshName << ": " << st.cellsVisited << " cells visited, " << st.cellsIntersected
       << " intersected, " << st.triangles << " triangles, " << st.points << " points, " << std::fixed
       << std::setprecision(3) << st.trianglesPerCell() << " triangles/cell, " << secondsTaken << " s\n";
    if (st.weldedPoints > 0 || st.pointsKeptApart > 0) {
        os << (snap > 0.0 ? "  samples at the isovalue or snapped onto: " : "  samples at the isovalue: ")
           << st.weldedPoints << " points merged into the samples' own, " << st.weldedTriangles
           << " degenerate triangles removed";
        if (st.pointsKeptApart > 0) os << ", " << st.pointsKeptApart << " points kept apart where merging would pinch the surface";
        os << "\n";
    }
    std::cout << os.str();
}

namespace {

/// With chunk=N: the volume meshed region by region, in boxes of N³ anchors that tile its
/// domain (regionDomain()), merged into the mesh the whole extraction makes, the same bit for bit
/// (docs/regions.md). @a extract meshes one box; normals come from @a grid for the merged mesh.
template<typename GridT, typename Extract>
ExtractionResult meshByRegions(const GridT& grid, const openvdb::CoordBBox& domain, int chunk,
    const ExtractionOptions& opt, Extract&& extract)
{
    ExtractionOptions regionOpt = opt;
    regionOpt.gradientNormals = false; // the merged mesh's points get them, below
    std::vector<RegionMesh> parts;
    for (const openvdb::CoordBBox& box : partitionRegion(domain, openvdb::Coord(chunk))) {
        parts.push_back(extract(box, regionOpt));
    }
    ExtractionResult r = mergeRegionMeshes(std::move(parts), opt.threads);
    if (opt.gradientNormals) r.normals = gradientNormals(grid, r.mesh);
    return r;
}

/// -mesh of an out-of-core volume: what -write FILE.ply will make, slab by slab.
void deferMesh(const Action& a, ToolState& state, const ToolVolume& v, int chunk)
{
    const VdbSlabReader::Volume& o = v.outOfCore->volume(v.name);
    const Method m = methodOption(a, Method::MMH);
    if (m == Method::MC) {
        throw UsageError("-mesh: '" + v.name + "' is a BCC volume read out of core; method=mc meshes Cartesian grids");
    }
    if (a.get("normals", "gradient") == "mesh") {
        throw UsageError("-mesh: normals=mesh needs the whole mesh in memory, and '" + v.name +
                         "' is meshed out of core (use normals=gradient or none)");
    }
    DeferredMesh d;
    d.file = v.outOfCore;
    d.volume = v.name;
    d.isovalue = meshIsovalue(a, v.name, o.gridClass);
    d.method = m;
    d.options.extraction = meshExtractionOptions(a, state);
    d.options.slabWidth = chunk;
    d.options.inputs = state.inputs;
    std::ostringstream isoText;
    isoText << d.isovalue;
    state.mesh.reset();
    state.normals.clear();
    state.meshName = v.name + " " + methodName(m) + " iso=" + isoText.str();
    state.deferredMesh = std::move(d);
    std::cout << "mesh " << state.meshName << ": out of core, made slab by slab when -write names a .ply file\n";
}

void actionMesh(const Action& a, ToolState& state)
{
    ToolVolume& v = state.current("mesh", /*outOfCoreToo=*/true);
    const int chunk = a.getInt("chunk", 0);
    if (chunk < 0) {
        throw UsageError("-mesh: chunk=" + std::to_string(chunk) +
                         " must be 0 (the whole volume at once) or a region size of at least 1 anchor");
    }
    if (v.outOfCore) return deferMesh(a, state, v, chunk);
    if (v.cartesianFile) {
        throw UsageError("-mesh: '" + v.name + "' is a Cartesian grid read out of core: resample it to a file first "
                         "(-tobcc ... -write FILE.vdb), then -mesh ... -write FILE.ply meshes that file");
    }
    state.deferredMesh.reset();
    const Method m = methodOption(a, v.bcc ? Method::MMH : Method::MC);
    const bool meshesCartesian = m == Method::MC ? v.cartesian != nullptr : !v.bcc;
    const openvdb::GridClass cls =
        meshesCartesian ? v.cartesian->getGridClass() : v.bcc->primary().getGridClass();
    const double iso = meshIsovalue(a, v.name, cls);
    const ExtractionOptions opt = meshExtractionOptions(a, state);
    const std::string normals = a.get("normals", "gradient");
    const ProgressLabel label(state, v.name);
    ExtractionResult result;
    const auto t0 = std::chrono::steady_clock::now();
    float lo = 0, hi = 0;
    if (m == Method::MC) {
        if (!v.cartesian) {
            throw UsageError("-mesh: method=mc meshes a Cartesian grid, but '" + v.name +
                             "' is a BCC volume (use a BCC method, or -tocart first)");
        }
        if (v.cartesian->activeVoxelCount() == 0) throw openvdb::ValueError("'" + v.name + "' is empty");
        std::tie(lo, hi) = activeRange(*v.cartesian);
        if (chunk > 0) {
            const openvdb::FloatGrid& g = *v.cartesian;
            result = meshByRegions(g, regionDomain(g), chunk, opt,
                [&](const openvdb::CoordBBox& box, const ExtractionOptions& o) {
                    return marchingCubesRegion(g, box, iso, o);
                });
        } else {
            result = marchingCubes(*v.cartesian, iso, opt);
        }
    } else {
        if (!v.bcc) {
            throw UsageError(std::string("-mesh: method=") + methodName(m) + " meshes a BCC volume, but '" +
                             v.name + "' is Cartesian (use method=mc, or -tobcc first)");
        }
        if (v.bcc->activeSampleCount() == 0) throw openvdb::ValueError("'" + v.name + "' is empty");
        std::tie(lo, hi) = v.bcc->valueRange();
        if (chunk > 0) {
            const BccFloatGrid& g = *v.bcc;
            result = meshByRegions(g, regionDomain(g, m), chunk, opt,
                [&](const openvdb::CoordBBox& box, const ExtractionOptions& o) {
                    return extractRegion(g, box, iso, m, o);
                });
        } else {
            result = extractIsosurface(*v.bcc, iso, m, opt);
        }
    }
    state.mesh = std::move(result.mesh);
    // Gradient normals from the volume (ExtractionOptions::gradientNormals), the mesh's own
    // area-weighted ones, or none; -write stores them, -render shades with them.
    state.normals = normals == "mesh" ? meshVertexNormals(*state.mesh) : std::move(result.normals);
    const ExtractionStats& st = result.stats;
    std::ostringstream isoText;
    isoText << iso;
    state.meshName = v.name + " " + methodName(m) + " iso=" + isoText.str();
    if ((iso <= lo || iso > hi) && state.mesh->empty()) {
        // Almost always a mistyped isovalue or the wrong volume: say so rather than hand on an
        // empty mesh. (Beyond the active values a surface can still exist, against the
        // background, under the default boundary rule; then the mesh is kept.)
        std::ostringstream os;
        os << "-mesh: isovalue " << iso << " lies outside the values [" << lo << ", " << hi << "] of '"
           << v.name << "': there is no surface";
        state.mesh.reset();
        state.normals.clear();
        state.meshName.clear();
        throw openvdb::ValueError(os.str());
    }
    printMeshStats(state.meshName, st, opt.snap, seconds(t0));
}

const ActionRegistration registration{80,
    {"mesh", "extract an isosurface of the current volume",
        {choiceOption("method", alternatives(methodNames()) + " (mmh for BCC, mc for Cartesian)", methodNames()),
            numberOption("iso", "isovalue (default: 0 for a level set, 0.5 for a fog volume; others need it)"),
            choiceOption("boundary", alternatives(boundaryNames()) + " (active)", boundaryNames()),
            integerOption("threads", "worker threads, 0 = all (0)"),
            choiceOption("normals",
                "per-point normals that -write stores and -render shades with: gradient (of the volume; "
                "the default), mesh (area-weighted face normals) or none",
                {"gradient", "mesh", "none"}),
            choiceOption("weld",
                "on | off: one point per sample where samples lie exactly at the isovalue, the "
                "degenerate triangles removed (on); off gives the case tables' mesh as it is",
                {"on", "off"}),
            snapSpec(false),
            integerOption("chunk",
                "mesh region by region in boxes of N×N×N anchors and merge them into the same mesh, "
                "bit for bit (docs/regions.md); 0 = the whole volume at once (0); for a volume read out "
                "of core, slabs of N anchors along x (0 = chosen from the memory)")},
        false},
    actionMesh};

} // namespace

} // namespace tool
} // namespace bccvdb

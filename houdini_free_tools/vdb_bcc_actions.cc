// vdb_bcc_actions.cc: what each vdb_bcc action does. The heavy lifting is in the library; this
// file turns options into calls and results into short reports.
#include "vdb_bcc_actions.h"

#include "TerminalProgress.h"

#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/core/CaseTables.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/io/MeshIO.h>
#include <bccvdb/analysis/MeshTopology.h>
#include <bccvdb/experiment/PaperExperiment.h>
#include <bccvdb/io/RawIO.h>
#include <bccvdb/resample/Resample.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/extract/Sweep.h>
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/io/VdbIO.h>
#include <bccvdb/core/Vocabulary.h>

#include <openvdb/tools/Count.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace fs = std::filesystem;

namespace bccvdb {
namespace tool {

namespace {

double seconds(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// While it lives, the progress line of @a state's interrupter names @a label before the
/// library's operation ("neghip (open): sweeping 255 isovalues with mt  42% ...").
struct ProgressLabel {
    Interrupter* interrupter;
    ProgressLabel(const ToolState& state, const std::string& label) : interrupter(state.interrupter)
    {
        if (auto* t = dynamic_cast<TerminalProgress*>(interrupter)) t->setLabel(label);
    }
    ~ProgressLabel()
    {
        if (auto* t = dynamic_cast<TerminalProgress*>(interrupter)) t->setLabel({});
    }
};

std::string lowerExtension(const std::string& path)
{
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

std::string dimsText(const openvdb::CoordBBox& box)
{
    if (box.empty()) return "empty";
    const openvdb::Coord d = box.dim();
    return std::to_string(d.x()) + "x" + std::to_string(d.y()) + "x" + std::to_string(d.z());
}

std::string bccDimsText(const BccFloatGrid& g)
{
    const InterleavedExtent e = interleavedExtent(g);
    if (e.empty()) return "empty";
    return std::to_string(e.nx) + "x" + std::to_string(e.ny) + "x" + std::to_string(e.nz);
}

/// Minimum and maximum of the active values ({0,0} when there are none).
std::pair<float, float> activeRange(const openvdb::FloatGrid& grid)
{
    if (grid.activeVoxelCount() == 0) return {0.0f, 0.0f};
    const auto mm = openvdb::tools::minMax(grid.tree());
    return {mm.min(), mm.max()};
}

bool allIntegers(const openvdb::FloatGrid& grid)
{
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        if (*it != std::round(*it)) return false;
    }
    return true;
}

// The option values were checked against the library's names when the command line was parsed
// (actionSpecs); these turn them into values.

Method methodOption(const Action& a, Method fallback)
{
    Method m = fallback;
    if (a.has("method") && !parseMethod(a.get("method"), m)) {
        throw UsageError("-" + a.name + ": method=" + a.get("method") + " is not a method");
    }
    return m;
}

} // namespace

ResampleFilter filterOption(const Action& a)
{
    ResampleFilter f = ResampleFilter::Kaiser;
    if (a.has("filter") && !parseResampleFilter(a.get("filter"), f)) {
        throw UsageError("-" + a.name + ": filter=" + a.get("filter") + " is not a filter");
    }
    return f;
}

namespace {

/// @brief The folders the default job reads real volumes from, in order: data=DIR alone when it
/// is given (and must exist); otherwise $BCCVDB_DATA, the project's own data/ (what
/// scripts/setup.sh obtains) and the shared data beside a development checkout, each both where
/// the binary is (build/bin/../../) and where the tool runs. @a missing gets the folders looked
/// for and not found, by the name a user knows them by.
std::vector<fs::path> findDataFolders(const Action& a, std::vector<std::string>& missing)
{
    if (a.has("data")) {
        const fs::path d = a.get("data");
        if (!fs::is_directory(d)) throw UsageError("-" + a.name + ": data=" + d.string() + " is not a folder");
        return {d};
    }
    std::error_code ec;
    const fs::path exeDir = fs::read_symlink("/proc/self/exe", ec).parent_path();
    struct Place {
        std::string label;
        std::vector<fs::path> where;
    };
    std::vector<Place> places;
    if (const char* env = std::getenv("BCCVDB_DATA")) places.push_back({"$BCCVDB_DATA", {env}});
    places.push_back({"data/", {"data"}});
    places.push_back({"../shared/data", {"../shared/data"}});
    if (!ec) {
        places[places.size() - 2].where.push_back(exeDir / "../../data");
        places.back().where.push_back(exeDir / "../../../shared/data");
    }
    std::vector<fs::path> found;
    for (const Place& p : places) {
        bool any = false;
        for (const fs::path& w : p.where) {
            if (!fs::is_directory(w, ec)) continue;
            const fs::path c = fs::weakly_canonical(w, ec);
            if (std::find(found.begin(), found.end(), c) == found.end()) found.push_back(c);
            any = true;
        }
        if (!any) missing.push_back(p.label);
    }
    return found;
}

// ---------------------------------------------------------------------------------------------

/// The Cartesian grid of @a v: its float copy for the actions, and the grid itself kept for
/// -write when its values are of another type.
void setCartesian(ToolVolume& v, const openvdb::GridBase::Ptr& grid)
{
    v.cartesian = toFloatGrid(grid);
    v.cartesianStored = v.cartesian == grid ? nullptr : grid;
}

} // namespace

void resampleVolumeToBcc(ToolVolume& v, ResampleOptions options)
{
    options.integerValues = v.integerValued ? IntegerValues::Yes : IntegerValues::Detect;
    // A double grid is resampled in double and stays double; int grids resample as float.
    v.bccDouble.reset();
    if (auto d = openvdb::gridPtrCast<openvdb::DoubleGrid>(v.cartesianStored)) {
        v.bccDouble = resampleToBcc(*d, options);
        v.bccDouble->setName(v.name);
        v.bcc = toFloatBcc(*v.bccDouble);
    } else {
        v.bcc = resampleToBcc(*v.cartesian, options);
        v.bcc->setName(v.name);
    }
    v.bccSource = std::string(resampleFilterName(options.filter)) + " resampling";
}

void resampleVolumeToCartesian(ToolVolume& v, ResampleOptions options)
{
    options.integerValues = v.integerValued ? IntegerValues::Yes : IntegerValues::Detect;
    const openvdb::GridBase::Ptr grid = v.bccDouble
        ? openvdb::GridBase::Ptr(resampleToCartesian(*v.bccDouble, options))
        : openvdb::GridBase::Ptr(resampleToCartesian(*v.bcc, options));
    grid->setName(v.name);
    setCartesian(v, grid);
}

namespace {

void actionRead(const Action& a, ToolState& state)
{
    if (a.files.size() != 1) throw UsageError("-read takes exactly one file");
    const std::string path = a.files[0];
    if (!fs::exists(path)) throw openvdb::IoError("cannot read " + path + ": no such file");
    state.inputs.push_back(path);
    const std::string ext = lowerExtension(path);
    const std::string stem = fs::path(path).stem().string();
    if (ext == ".vdb") {
        const VdbContents contents = readVdb(path);
        const std::string want = a.get("grid");
        // A BCC volume and a Cartesian grid of the same name are one volume with both lattices,
        // as -tobcc or -tocart made it before -write: BCC methods take the one, mc the other.
        std::vector<bool> joined(contents.cartesian.size(), false);
        size_t added = 0;
        for (size_t b = 0; b < contents.bcc.size(); ++b) {
            const BccFloatGrid& g = contents.bcc[b];
            if (!want.empty() && g.name() != want) continue;
            ToolVolume v;
            v.name = g.name();
            v.bcc = g;
            v.bccDouble = contents.bccDouble[b];
            v.bccSource = "read from " + path;
            for (size_t i = 0; i < contents.cartesian.size(); ++i) {
                if (!joined[i] && contents.cartesian[i]->getName() == g.name()) {
                    setCartesian(v, contents.cartesian[i]);
                    joined[i] = true;
                    break;
                }
            }
            v.integerValued = (!v.cartesian || allIntegers(*v.cartesian)) && allIntegers(v.bcc->primary()) &&
                              allIntegers(v.bcc->secondary());
            state.volumes.push_back(std::move(v));
            ++added;
        }
        for (size_t i = 0; i < contents.cartesian.size(); ++i) {
            const auto& base = contents.cartesian[i];
            if (joined[i] || (!want.empty() && base->getName() != want)) continue;
            ToolVolume v;
            v.name = base->getName().empty() ? stem : base->getName();
            setCartesian(v, base);
            v.integerValued = allIntegers(*v.cartesian);
            state.volumes.push_back(std::move(v));
            ++added;
        }
        if (added == 0) {
            if (!want.empty()) throw openvdb::LookupError(path + " has no volume named '" + want + "'");
            throw openvdb::ValueError(path + " holds no scalar grid");
        }
        return;
    }
    if (ext != ".raw") {
        throw UsageError("-read: cannot tell the format of '" + path + "' (use .vdb or .raw)");
    }
    RawFormat fmt;
    if (auto fromName = rawFormatFromFileName(path)) fmt = *fromName;
    if (a.has("dims")) fmt.dims = parseRawDims(a.get("dims"));
    if (a.has("type")) fmt.type = parseRawType(a.get("type"));
    if (fmt.dims == openvdb::Coord(0)) {
        throw UsageError("-read: give dims=X,Y,Z for " + path + " (its name does not say them)");
    }
    const std::string lattice = a.get("lattice", "cartesian");
    const double spacing = a.getDouble("spacing", 1.0);
    ToolVolume v;
    v.name = stem.substr(0, stem.find('_'));
    v.integerValued = fmt.type != RawType::Float32;
    if (lattice == "cartesian") {
        v.cartesian = readRawCartesian(path, fmt.dims, fmt.type, spacing);
        v.cartesian->setName(v.name);
    } else if (lattice == "bcc") {
        v.bcc = readRawBcc(path, fmt.dims, fmt.type, spacing);
        v.bcc->setName(v.name);
        v.bccSource = "read (Eq. 7 layout)";
    } else {
        throw UsageError("-read: lattice=" + lattice + " is not cartesian or bcc");
    }
    state.volumes.push_back(std::move(v));
}

void actionWrite(const Action& a, ToolState& state)
{
    if (a.files.size() != 1) throw UsageError("-write takes exactly one file");
    const std::string path = a.files[0];
    const std::string ext = lowerExtension(path);
    if (ext == ".ply" || ext == ".obj" || ext == ".stl") {
        if (!state.mesh) throw UsageError("-write " + path + ": there is no mesh yet (use -mesh first)");
        MeshFormat format = meshFormatFromPath(path);
        if (format == MeshFormat::PlyBinary && a.get("format", "binary") == "ascii") format = MeshFormat::PlyAscii;
        writeMesh(path, *state.mesh, format, {}, state.inputs, state.interrupter);
        std::cout << "wrote " << path << ": " << state.mesh->points.size() << " points, "
                  << state.mesh->triangleCount() << " triangles\n";
        return;
    }
    if (state.volumes.empty()) throw UsageError("-write " + path + ": there is no volume yet");
    if (ext == ".vdb") {
        const std::string lattice = a.get("lattice", "both");
        // Every grid in its own value type: double BCC pairs as double, Cartesian grids as read.
        VdbOutput out;
        for (const ToolVolume& v : state.volumes) {
            if (v.bcc && lattice != "cartesian") {
                if (v.bccDouble) out.bccDouble.push_back(*v.bccDouble);
                else out.bcc.push_back(*v.bcc);
            }
            if (v.cartesian && lattice != "bcc") {
                if (v.cartesianStored) out.cartesian.push_back(v.cartesianStored);
                else out.cartesian.push_back(v.cartesian);
            }
        }
        const size_t bccCount = out.bcc.size() + out.bccDouble.size();
        if (bccCount == 0 && out.cartesian.empty()) {
            throw UsageError("-write " + path + ": no volume has a " + lattice + " lattice to write");
        }
        writeVdb(path, out, state.inputs);
        std::cout << "wrote " << path << ": " << bccCount << " BCC volume(s), " << out.cartesian.size()
                  << " Cartesian grid(s)\n";
        return;
    }
    if (ext == ".raw") {
        const ToolVolume& v = state.volumes.back();
        const RawType type = parseRawType(a.get("type", v.integerValued ? "uint8" : "float32"));
        const std::string lattice = a.get("lattice", v.bcc ? "bcc" : "cartesian");
        if (lattice == "both") {
            throw UsageError("-write " + path + ": a .raw file holds one lattice (lattice=bcc or cartesian)");
        }
        if (lattice == "bcc") {
            if (!v.bcc) throw UsageError("-write: the current volume has no BCC samples (use -tobcc)");
            const InterleavedExtent e = writeRawBcc(path, *v.bcc, type, InterleavedExtent(), state.inputs);
            std::cout << "wrote " << path << ": " << e.nx << "x" << e.ny << "x" << e.nz << " "
                      << rawTypeName(type) << " (Eq. 7 layout)\n";
        } else {
            if (!v.cartesian) throw UsageError("-write: the current volume has no Cartesian grid (use -tocart)");
            const openvdb::CoordBBox box = writeRawCartesian(path, *v.cartesian, type, state.inputs);
            std::cout << "wrote " << path << ": " << dimsText(box) << " " << rawTypeName(type) << "\n";
        }
        return;
    }
    throw UsageError("-write: cannot tell the format of '" + path + "' (.vdb, .raw, .ply, .obj, .stl)");
}

void actionMarschnerLobb(const Action& a, ToolState& state)
{
    const std::string lattice = a.get("lattice", "both");
    const bool eightBit = a.getInt("bits", 32) == 8;
    ToolVolume v;
    v.name = "mlobb";
    v.integerValued = eightBit;
    if (lattice == "cartesian" || lattice == "both") {
        const int n = a.getInt("dim", lattice == "both" ? 40 : 40);
        if (n < 2) throw UsageError("-ml: dim must be at least 2");
        v.cartesian = createCartesianMarschnerLobb(n, eightBit);
        v.cartesian->setName("mlobb");
    }
    if (lattice == "bcc" || lattice == "both") {
        const int m = lattice == "both" ? a.getInt("bccdim", 28) : a.getInt("dim", 28);
        if (m < 2) throw UsageError("-ml: dim must be at least 2");
        v.bcc = createBccMarschnerLobb(m, eightBit);
        v.bcc->setName("mlobb");
        v.bccSource = "sampled independently";
    }
    state.volumes.push_back(std::move(v));
}

void actionSphere(const Action& a, ToolState& state)
{
    const double radius = a.getDouble("radius", 20.0);
    const double voxel = a.getDouble("voxel", 1.0);
    const double halfWidth = a.getDouble("halfwidth", 3.0);
    if (!(radius > 0) || !(voxel > 0) || !(halfWidth > 0)) {
        throw UsageError("-sphere: radius, voxel and halfwidth must be positive");
    }
    const std::string lattice = a.get("lattice", "both");
    ToolVolume v;
    v.name = "sphere";
    if (lattice == "cartesian" || lattice == "both") {
        v.cartesian = createCartesianLevelSetSphere(float(radius), openvdb::Vec3f(0.0f), float(voxel),
            float(halfWidth));
        v.cartesian->setName("sphere");
    }
    if (lattice == "bcc" || lattice == "both") {
        // The BCC equivalent: T = √2·h, and the same band width in world units.
        const double T = std::sqrt(2.0) * voxel;
        v.bcc = createBccLevelSetSphereWorldBand(radius, openvdb::Vec3d(0.0), T, halfWidth * voxel);
        v.bcc->setName("sphere");
        v.bccSource = "sampled independently";
    }
    state.volumes.push_back(std::move(v));
}

void actionToBcc(const Action& a, ToolState& state)
{
    ToolVolume& v = state.current("tobcc");
    if (!v.cartesian) throw UsageError("-tobcc: the current volume has no Cartesian grid");
    const ProgressLabel label(state, v.name);
    const auto t0 = std::chrono::steady_clock::now();
    ResampleOptions opt;
    opt.filter = filterOption(a);
    opt.interrupter = state.interrupter;
    resampleVolumeToBcc(v, opt);
    std::cout << "tobcc " << v.name << ": " << dimsText(v.cartesian->evalActiveVoxelBoundingBox())
              << " -> " << bccDimsText(*v.bcc) << " (" << v.bccSource << ", " << std::fixed
              << std::setprecision(2) << seconds(t0) << " s)\n";
}

void actionToCart(const Action& a, ToolState& state)
{
    ToolVolume& v = state.current("tocart");
    if (!v.bcc) throw UsageError("-tocart: the current volume has no BCC samples");
    const ProgressLabel label(state, v.name);
    const auto t0 = std::chrono::steady_clock::now();
    ResampleOptions opt;
    opt.filter = filterOption(a);
    opt.interrupter = state.interrupter;
    resampleVolumeToCartesian(v, opt);
    std::cout << "tocart " << v.name << ": " << bccDimsText(*v.bcc) << " -> "
              << dimsText(v.cartesian->evalActiveVoxelBoundingBox()) << " (" << std::fixed
              << std::setprecision(2) << seconds(t0) << " s)\n";
}

void printInfo(const ToolVolume& v)
{
    std::cout << "volume '" << v.name << "'\n";
    if (v.cartesian) {
        const auto& g = *v.cartesian;
        const openvdb::CoordBBox box = g.evalActiveVoxelBoundingBox();
        const auto [lo, hi] = activeRange(g);
        std::cout << "  cartesian: " << dimsText(box) << " voxels " << box << ", spacing "
                  << g.voxelSize()[0] << ", class " << openvdb::GridBase::gridClassToString(g.getGridClass())
                  << "\n    active " << g.activeVoxelCount() << ", values [" << lo << ", " << hi
                  << "], memory " << g.memUsage() << " bytes\n";
    }
    if (v.bcc) {
        const auto& g = *v.bcc;
        const auto range = g.valueRange();
        std::cout << "  bcc: " << bccDimsText(g) << " (Eq. 7), spacing T " << g.spacing() << ", origin "
                  << g.origin() << (v.bccSource.empty() ? "" : ", " + v.bccSource) << "\n    active "
                  << g.activeSampleCount(Lattice::Primary) << " primary + "
                  << g.activeSampleCount(Lattice::Secondary) << " secondary, values [" << range.first
                  << ", " << range.second << "], memory " << g.memUsage() << " bytes\n";
    }
}

void actionInfo(const Action&, ToolState& state)
{
    if (state.volumes.empty()) std::cout << "no volumes\n";
    for (const ToolVolume& v : state.volumes) printInfo(v);
    if (state.mesh) {
        std::cout << "mesh '" << state.meshName << "': " << analyseMeshTopology(*state.mesh).report() << "\n";
    }
}

Boundary boundaryOption(const Action& a)
{
    Boundary b = Boundary::Active;
    if (a.has("boundary") && !parseBoundary(a.get("boundary"), b)) {
        throw UsageError("-" + a.name + ": boundary=" + a.get("boundary") + " is not a boundary rule");
    }
    return b;
}

void actionMesh(const Action& a, ToolState& state)
{
    ToolVolume& v = state.current("mesh");
    const Method m = methodOption(a, v.bcc ? Method::MMH : Method::MC);
    // Like vdb_tool's -ls2mesh and -fog2mesh: a level set's surface is at 0, a fog volume's at
    // 0.5; any other grid needs the isovalue said.
    const bool meshesCartesian = m == Method::MC ? v.cartesian != nullptr : !v.bcc;
    const openvdb::GridClass cls =
        meshesCartesian ? v.cartesian->getGridClass() : v.bcc->primary().getGridClass();
    if (!a.has("iso") && cls != openvdb::GRID_LEVEL_SET && cls != openvdb::GRID_FOG_VOLUME) {
        throw UsageError("-mesh: give the isovalue, iso=VALUE ('" + v.name +
                         "' is neither a level set, meshed at 0 by default, nor a fog volume, at 0.5)");
    }
    const double iso = a.getDouble("iso", cls == openvdb::GRID_LEVEL_SET ? 0.0 : 0.5);
    ExtractionOptions opt;
    opt.boundary = boundaryOption(a);
    opt.threads = a.getInt("threads", 0);
    opt.countVisitedCells = true; // reported below
    opt.interrupter = state.interrupter;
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
        result = marchingCubes(*v.cartesian, iso, opt);
    } else {
        if (!v.bcc) {
            throw UsageError(std::string("-mesh: method=") + methodName(m) + " meshes a BCC volume, but '" +
                             v.name + "' is Cartesian (use method=mc, or -tobcc first)");
        }
        if (v.bcc->activeSampleCount() == 0) throw openvdb::ValueError("'" + v.name + "' is empty");
        std::tie(lo, hi) = v.bcc->valueRange();
        result = extractIsosurface(*v.bcc, iso, m, opt);
    }
    state.mesh = std::move(result.mesh);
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
        state.meshName.clear();
        throw openvdb::ValueError(os.str());
    }
    std::cout << "mesh " << state.meshName << ": " << st.cellsVisited << " cells visited, "
              << st.cellsIntersected << " intersected, " << st.triangles << " triangles, "
              << st.points << " points, " << std::fixed << std::setprecision(3)
              << st.trianglesPerCell() << " triangles/cell, " << seconds(t0) << " s\n";
    std::cout.unsetf(std::ios::fixed);
}

void actionTheory(const Action&, ToolState&)
{
    std::cout << formatTheoryReport();
}

std::vector<double> sweepIsovaluesFor(const ExperimentVolume& v)
{
    const auto [lo, hi] = activeRange(*v.cartesian);
    if (lo >= 0.0f && hi <= 255.0f) return byteIsovalues();
    std::vector<double> out;
    for (int k = 1; k < 256; ++k) out.push_back(lo + (hi - lo) * k / 256.0);
    return out;
}

void plot(const std::string& folder, const std::string& name)
{
    // Plots come from matplotlib (Debian's python3-matplotlib) via our script; a missing
    // Python only costs the pictures, never the tables.
    std::error_code ec;
    fs::path script = fs::read_symlink("/proc/self/exe", ec).parent_path() / "../../scripts/plot_sweep.py";
    if (ec || !fs::exists(script)) script = "scripts/plot_sweep.py";
    if (!fs::exists(script)) {
        std::cerr << "vdb_bcc: note: scripts/plot_sweep.py not found; no plots for " << name << "\n";
        return;
    }
    const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + folder + "' '" + name + "' 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return;
    char buf[512];
    std::string out;
    while (fgets(buf, sizeof buf, p)) out += buf;
    if (pclose(p) != 0) std::cerr << "vdb_bcc: note: plotting " << name << " failed: " << out;
}

ExperimentVolume toExperiment(ToolVolume& v, ResampleFilter filter, Interrupter* interrupter)
{
    ExperimentVolume e;
    e.name = v.name;
    if (!v.cartesian) {
        throw UsageError("-sweep: '" + v.name + "' has no Cartesian grid to compare with (use -tocart)");
    }
    if (!v.bcc) {
        ResampleOptions opt;
        opt.filter = filter;
        opt.interrupter = interrupter;
        resampleVolumeToBcc(v, opt);
    }
    e.cartesian = v.cartesian;
    e.bcc = *v.bcc;
    e.cartesianDims = dimsText(v.cartesian->evalActiveVoxelBoundingBox());
    e.bccDims = bccDimsText(*v.bcc);
    e.bccSource = v.bccSource;
    return e;
}

std::vector<BoundaryConvention> conventionsOption(const Action& a)
{
    const std::string b = a.get("boundary", "all");
    if (b == "all") return {BoundaryConvention::Open, BoundaryConvention::Closed, BoundaryConvention::Paper};
    BoundaryConvention c;
    if (!parseConvention(b, c)) throw UsageError("-" + a.name + ": boundary=" + b + " is not open, closed, paper or all");
    return {c};
}

void runSweeps(const ToolState& state, const std::vector<ExperimentVolume>& vols,
    const std::vector<BoundaryConvention>& convs, const std::string& out, std::vector<VolumeSweep>& all)
{
    for (const ExperimentVolume& e : vols) {
        std::vector<VolumeSweep> sweeps;
        for (BoundaryConvention c : convs) {
            const ProgressLabel label(state, e.name + " (" + conventionName(c) + ")");
            sweeps.push_back(sweepVolume(e, c, sweepIsovaluesFor(e), state.interrupter));
        }
        writeVolumeReport(out, e, sweeps);
        plot(out, e.name);
        for (auto& s : sweeps) all.push_back(std::move(s));
    }
}

void actionSweep(const Action& a, ToolState& state)
{
    ToolVolume& v = state.current("sweep");
    const std::string out = a.get("out", "results");
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<ExperimentVolume> vols = {toExperiment(v, filterOption(a), state.interrupter)};
    std::vector<VolumeSweep> all;
    const auto convs = conventionsOption(a);
    runSweeps(state, vols, convs, out, all);
    std::ostringstream md;
    for (BoundaryConvention c : convs) md << formatTables(vols, all, c) << "\n";
    writeFileAtomically(out + "/" + v.name + "_tables.md", [&](AtomicFile& f) { f.write(md.str()); });
    std::cout << md.str() << "sweep of " << v.name << " written to " << out << "/ in " << std::fixed
              << std::setprecision(2) << seconds(t0) << " s\n";
}

/// A ball of radius 1 at the origin as an 8-bit ramp, 255 at the centre and 0 from the unit sphere
/// on: every isovalue's surface is a sphere, and nothing here is special to one lattice.
double radialRamp(const openvdb::Vec3d& p)
{
    return std::round(255.0 * std::max(0.0, 1.0 - p.length()));
}

void actionPaper(const Action& a, ToolState& state)
{
    const auto t0 = std::chrono::steady_clock::now();
    const std::string out = a.get("out", "results");
    std::vector<std::string> missing;
    const std::vector<fs::path> folders = findDataFolders(a, missing);
    // Marschner–Lobb and the sphere, sampled independently on both lattices over [−1,1]³ at the
    // paper's sizes (40³ and 28×28×56) and quantised to 8 bits (Table 1).
    ToolState local;
    auto generatedVolume = [](const std::string& name, openvdb::FloatGrid::Ptr cart, BccFloatGrid bcc) {
        ToolVolume v;
        v.name = name;
        v.cartesian = std::move(cart);
        v.bcc = std::move(bcc);
        v.integerValued = true;
        v.bccSource = "sampled independently";
        return v;
    };
    local.volumes.push_back(generatedVolume("mlobb", createCartesianMarschnerLobb(40, true), createBccMarschnerLobb(28, true)));
    {
        auto cart = sampleCartesian(radialRamp, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(39)),
            2.0 / 39, openvdb::Vec3d(-1.0));
        const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(27));
        BccFloatGrid bcc = sampleBcc(radialRamp, BccBox{box, box}, 2.0 / 27, openvdb::Vec3d(-1.0));
        cart->setName("sphere");
        bcc.setName("sphere");
        local.volumes.push_back(generatedVolume("sphere", cart, bcc));
    }
    const size_t generated = local.volumes.size();
    std::ostringstream used;
    used << "paper: volumes mlobb, sphere (generated)";
    for (const fs::path& folder : folders) {
        std::vector<fs::path> files;
        for (const auto& entry : fs::directory_iterator(folder)) {
            if (entry.path().extension() == ".raw" && rawFormatFromFileName(entry.path().string())) {
                files.push_back(entry.path());
            }
        }
        std::sort(files.begin(), files.end());
        std::vector<std::string> names;
        for (const fs::path& file : files) {
            const std::string stem = file.stem().string();
            const std::string name = stem.substr(0, stem.find('_'));
            // The same volume in two folders (data/ and the shared data) is read once.
            if (std::any_of(local.volumes.begin(), local.volumes.end(),
                    [&](const ToolVolume& v) { return v.name == name; })) continue;
            const auto fmt = rawFormatFromFileName(file.string());
            ToolVolume v;
            v.name = name;
            v.cartesian = readRawCartesian(file.string(), fmt->dims, fmt->type);
            v.integerValued = true;
            local.volumes.push_back(std::move(v));
            names.push_back(name);
        }
        if (names.empty()) continue;
        used << ";";
        for (size_t i = 0; i < names.size(); ++i) used << (i ? ", " : " ") << names[i];
        used << " (" << folder.string() << ")";
    }
    if (!missing.empty()) {
        used << "; not found:";
        for (size_t i = 0; i < missing.size(); ++i) used << (i ? ", " : " ") << missing[i];
        if (std::find(missing.begin(), missing.end(), "data/") != missing.end()) {
            used << " (bash scripts/setup.sh obtains the MRI head into data/)";
        }
    }
    std::cout << used.str() << "\n";
    std::sort(local.volumes.begin() + std::ptrdiff_t(generated), local.volumes.end(),
        [](const ToolVolume& x, const ToolVolume& y) { return x.name < y.name; });
    std::vector<ExperimentVolume> vols;
    for (ToolVolume& v : local.volumes) {
        const ProgressLabel label(state, v.name);
        vols.push_back(toExperiment(v, ResampleFilter::Kaiser, state.interrupter));
    }
    std::vector<VolumeSweep> all;
    const auto convs = conventionsOption(a);
    runSweeps(state, vols, convs, out, all);
    std::ostringstream md;
    md << "# The paper's experiment (Section 9) on every shipped volume\n\n"
       << "Isovalues 0.5, 1.5, ..., 254.5; an isovalue counts where both lattices have a surface.\n\n";
    for (BoundaryConvention c : convs) md << "## Boundary " << conventionName(c) << "\n\n" << formatTables(vols, all, c) << "\n";
    md << "## Section 8 model from our case tables\n\n```\n" << formatTheoryReport() << "```\n";
    writeFileAtomically(out + "/paper.md", [&](AtomicFile& f) { f.write(md.str()); });
    std::cout << md.str() << "\nthe paper's experiment written to " << out << "/ in " << std::fixed
              << std::setprecision(2) << seconds(t0) << " s\n";
    state.volumes.insert(state.volumes.end(), local.volumes.begin(), local.volumes.end());
}

void actionLimit(const Action& a, ToolState&)
{
    if (!a.has("max_memory")) throw UsageError("-limit: give max_memory=SIZE (e.g. 512M, 8G, or auto)");
    std::uint64_t bytes = 0;
    try {
        bytes = parseMemorySize(a.get("max_memory"));
    } catch (const openvdb::ValueError&) {
        throw UsageError("-limit: max_memory=" + a.get("max_memory") +
                         " is not a size (e.g. 512M, 8G, 1.5G, bytes, or auto)");
    }
    setMaxMemory(bytes);
    if (bytes == 0) {
        std::cout << "limit: max_memory=auto (what the machine has available, now "
                  << formatBytes(availableMemoryBytes()) << ")\n";
    } else {
        std::cout << "limit: max_memory=" << formatBytes(bytes) << " (this process uses "
                  << formatBytes(currentMemoryUsageBytes()) << " now)\n";
    }
}

void actionHelp(const Action&, ToolState&)
{
    std::cout << "vdb_bcc: isosurfaces on body-centred cubic lattices stored as OpenVDB grids\n\n"
                 "usage: vdb_bcc -action [key=value ...] [file] -action ...\n"
                 "  (no arguments: the paper's experiment on every shipped volume, into results/)\n\n";
    for (const ActionSpec& s : actionSpecs()) {
        std::cout << "  -" << s.name << (s.takesFile ? " FILE" : "") << "\n      " << s.help << "\n";
        for (const auto& o : s.options) std::cout << "      " << o.key << "=  " << o.help << "\n";
    }
    std::cout << "\nexample: vdb_bcc -read fuel.raw dims=64,64,64 type=uint8 -tobcc -write fuel_bcc.vdb\n"
                 "         vdb_bcc -limit max_memory=8G -read ct.raw dims=1024,1024,1024 type=uint16 -info\n";
}

} // namespace

ToolVolume& ToolState::current(const std::string& action)
{
    if (volumes.empty()) {
        throw UsageError("-" + action + ": there is no volume yet (use -read, -ml or -sphere first)");
    }
    return volumes.back();
}

namespace {

std::vector<std::string> methodNames() { return namesOf(allMethods(), methodName); }
std::vector<std::string> filterNames() { return namesOf(allResampleFilters(), resampleFilterName); }
std::vector<std::string> boundaryNames() { return namesOf(allBoundaries(), boundaryName); }
/// The conventions, and "all" of them.
std::vector<std::string> conventionNames()
{
    std::vector<std::string> out = namesOf(allConventions(), conventionName);
    out.push_back("all");
    return out;
}

const std::vector<std::string> kLattices = {"cartesian", "bcc", "both"};

/// "a | b | c", the help of an option that takes @a names.
std::string alternatives(const std::vector<std::string>& names)
{
    std::string out;
    for (const std::string& n : names) out += (out.empty() ? "" : " | ") + n;
    return out;
}

} // namespace

OptionSpec filterSpec(const std::string& help)
{
    return choiceOption("filter", help + ": " + alternatives(filterNames()) + " (kaiser)", filterNames());
}

const std::vector<ActionSpec>& actionSpecs()
{
    const auto rawType = [](const std::string& t) { parseRawType(t); };
    static const std::vector<ActionSpec> specs = {
        {"read", "read a .vdb (every BCC volume and scalar grid) or a .raw volume",
            {checkedOption("dims", "X,Y,Z of a raw file (default: from a name like neghip_64x64x64_uint8.raw)",
                 [](const std::string& t) { parseRawDims(t); }),
                checkedOption("type", "uint8 | uint16 | float32 of a raw file", rawType),
                choiceOption("lattice", "cartesian | bcc (raw in the Eq. 7 layout) (cartesian)", {"cartesian", "bcc"}),
                numberOption("spacing", "voxel size h, or BCC spacing T, in world units (1)"),
                {"grid", "read only the volume or grid of this name", {}, {}}},
            true},
        {"write", "write volumes (.vdb, .raw) or the last mesh (.ply, .obj, .stl)",
            {checkedOption("type", "raw sample type uint8 | uint16 | float32", rawType),
                choiceOption("lattice", ".vdb: both | bcc | cartesian (both); .raw: bcc | cartesian", kLattices),
                choiceOption("format", "ply: binary | ascii (binary)", {"binary", "ascii"})},
            true},
        {"ml", "Marschner–Lobb on [-1,1]^3 (paper Section 9)",
            {integerOption("dim", "samples per axis: Cartesian n, or BCC m primary and m secondary (40 / 28)"),
                integerOption("bccdim", "with lattice=both: BCC samples per axis (28)"),
                choiceOption("lattice", alternatives(kLattices) + " (both)", kLattices),
                choiceOption("bits", "8 to quantise round(255·ρ) (32)", {"8", "32"})},
            false},
        {"sphere", "narrow-band level-set sphere centred at the origin",
            {numberOption("radius", "world units (20)"),
                numberOption("voxel", "Cartesian voxel size h; BCC gets T = √2·h (1)"),
                numberOption("halfwidth", "band half-width in Cartesian voxels (3)"),
                choiceOption("lattice", alternatives(kLattices) + " (both)", kLattices)},
            false},
        {"tobcc", "resample the current Cartesian grid to BCC (T = √2·h)",
            {filterSpec("reconstruction filter")}, false},
        {"tocart", "resample the current BCC volume to a Cartesian grid (h = T/√2)",
            {filterSpec("reconstruction filter")}, false},
        {"info", "print dimensions, lattice, spacing, value range, active counts, memory", {}, false},
        {"mesh", "extract an isosurface of the current volume",
            {choiceOption("method", alternatives(methodNames()) + " (mmh for BCC, mc for Cartesian)", methodNames()),
                numberOption("iso", "isovalue (default: 0 for a level set, 0.5 for a fog volume; others need it)"),
                choiceOption("boundary", alternatives(boundaryNames()) + " (active)", boundaryNames()),
                integerOption("threads", "worker threads, 0 = all (0)")},
            false},
        {"theory", "Section 8's triangles-per-cell model from our case tables, beside the paper's", {}, false},
        {"sweep", "Tables 2–4 of the current volume over 255 isovalues, with CSV and plots",
            {{"out", "output folder (results)", {}, {}},
                choiceOption("boundary", alternatives(conventionNames()) + " (all)", conventionNames()),
                filterSpec("resampling filter if the volume has no BCC samples yet")},
            false},
        {"paper", "the paper's experiment on Marschner–Lobb, a sphere and every real volume found",
            {{"out", "output folder (results)", {}, {}},
                {"data", "the one folder of .raw volumes (default: $BCCVDB_DATA, data/, ../shared/data)", {}, {}},
                choiceOption("boundary", alternatives(conventionNames()) + " (all)", conventionNames())},
            false},
        {"compare", "mesh the current volume with OpenVDB's volumeToMesh and with BCC methods, side by side",
            compareOptions(), false},
        {"limit", "bound the memory of this process for the actions after it: a step that would need more is refused before it allocates",
            {checkedOption("max_memory", "SIZE: 512M, 8G, 1.5G, bytes; auto = what the machine has available (auto)",
                [](const std::string& t) { parseMemorySize(t); })},
            false},
        {"help", "list the actions", {}, false},
    };
    return specs;
}

std::vector<std::string> defaultArguments()
{
    return {"-paper", "out=results"};
}

void runAction(const Action& a, ToolState& state)
{
    using Fn = void (*)(const Action&, ToolState&);
    static const std::vector<std::pair<std::string, Fn>> table = {{"read", actionRead},
        {"write", actionWrite}, {"ml", actionMarschnerLobb}, {"sphere", actionSphere},
        {"tobcc", actionToBcc}, {"tocart", actionToCart}, {"info", actionInfo}, {"mesh", actionMesh},
        {"theory", actionTheory}, {"sweep", actionSweep}, {"paper", actionPaper}, {"compare", actionCompare},
        {"limit", actionLimit}, {"help", actionHelp}};
    for (const auto& e : table) {
        if (e.first == a.name) return e.second(a, state);
    }
    throw UsageError("-" + a.name + " is declared but has no implementation");
}

} // namespace tool
} // namespace bccvdb

// vdb_bcc_actions.cc: what the actions share (option conversions, the resampling of a tool
// volume, the sweeps' reports) and the action registry. Each action is in its own file,
// vdb_bcc_<action>.cc, with its spec and handler side by side.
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
#include <limits>
#include <sstream>

namespace fs = std::filesystem;

namespace bccvdb {
namespace tool {

double seconds(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}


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


ResampleFilter filterOption(const Action& a)
{
    ResampleFilter f = ResampleFilter::Kaiser;
    if (a.has("filter") && !parseResampleFilter(a.get("filter"), f)) {
        throw UsageError("-" + a.name + ": filter=" + a.get("filter") + " is not a filter");
    }
    return f;
}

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
    // Say the density when it is not the paper's T = √2·h.
    const double scale = v.bcc->spacing() / v.cartesian->voxelSize().x();
    if (std::abs(scale - kOptimalBccScale) > 1e-9) {
        std::ostringstream os;
        os << " at T = " << scale << "·h";
        v.bccSource += os.str();
    }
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

Boundary boundaryOption(const Action& a)
{
    Boundary b = Boundary::Active;
    if (a.has("boundary") && !parseBoundary(a.get("boundary"), b)) {
        throw UsageError("-" + a.name + ": boundary=" + a.get("boundary") + " is not a boundary rule");
    }
    return b;
}

std::vector<double> parseSnap(const std::string& text, bool many)
{
    // Thrown as the rest of "-mesh: snap=TEXT ...", the way the parser reports a checked option.
    std::vector<double> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        char* end = nullptr;
        const double v = std::strtod(item.c_str(), &end);
        if (item.empty() || end != item.c_str() + item.size() || !(v >= 0.0 && v < 0.5)) {
            throw UsageError(std::string(many ? "needs numbers" : "needs a number") +
                             " at least 0 and below 0.5, not '" + item + "'");
        }
        out.push_back(v);
    }
    if (out.empty()) throw UsageError("needs a number at least 0 and below 0.5");
    if (!many && out.size() > 1) throw UsageError("takes one number, not a list");
    return out;
}

OptionSpec snapSpec(bool many)
{
    return checkedOption("snap",
        many ? "comma-separated snap fractions, a row per method and fraction (0): see -mesh snap="
             : "fraction a in [0, 0.5): a crossing closer than a x edge length to a sample moves onto "
               "it and the collapsed triangles go, as isosurface stuffing snaps (0)",
        [many](const std::string& text) { parseSnap(text, many); });
}

std::vector<double> sweepIsovaluesFor(const ExperimentVolume& v)
{
    const auto [lo, hi] = activeRange(*v.cartesian);
    if (lo >= 0.0f && hi <= 255.0f) return byteIsovalues();
    std::vector<double> out;
    for (int k = 1; k < 256; ++k) out.push_back(lo + (hi - lo) * k / 256.0);
    return out;
}

#ifndef BCCVDB_BIN_TO_DATA
#define BCCVDB_BIN_TO_DATA "../share/bccvdb" // GNUInstallDirs' layout (cmake/Package.cmake sets it)
#endif

/// @brief The plotting script: beside an installed binary (bin/../share/bccvdb/), beside one in
/// the build tree (build/bin/../../scripts/), or in scripts/ where the tool runs; empty if none.
/// @a looked gets the places tried, for the note that says there will be no plots.
fs::path findPlotScript(std::string& looked)
{
    std::error_code ec;
    const fs::path exeDir = fs::read_symlink("/proc/self/exe", ec).parent_path();
    std::vector<fs::path> places;
    if (!ec) {
        places.push_back(exeDir / BCCVDB_BIN_TO_DATA / "plot_sweep.py");
        places.push_back(exeDir / "../../scripts/plot_sweep.py");
    }
    places.push_back("scripts/plot_sweep.py");
    for (const fs::path& p : places) {
        if (fs::exists(p, ec)) return p;
        looked += (looked.empty() ? "" : ", ") + p.lexically_normal().string();
    }
    return {};
}

void plot(const std::string& folder, const std::string& name)
{
    // Plots come from matplotlib (Debian's python3-matplotlib) via our script; a missing
    // Python only costs the pictures, never the tables.
    std::string looked;
    const fs::path script = findPlotScript(looked);
    if (script.empty()) {
        std::cerr << "vdb_bcc: note: plot_sweep.py not found (looked for " << looked << "); no plots for "
                  << name << "\n";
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
    e.bcc = v.bcc->shallowCopy(); // the experiment only reads it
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

ToolVolume& ToolState::current(const std::string& action, bool outOfCoreToo)
{
    if (volumes.empty()) {
        throw UsageError("-" + action + ": there is no volume yet (use -read, -ml or -sphere first)");
    }
    ToolVolume& v = volumes.back();
    if (v.outOfCore && !outOfCoreToo) {
        throw UsageError("-" + action + ": '" + v.name + "' is read out of core (it does not fit in memory, or "
                         "outofcore=on): only -mesh ... -write FILE.ply works on it");
    }
    if (v.cartesianFile && !v.outOfCore && !outOfCoreToo) {
        throw UsageError("-" + action + ": '" + v.name + "' is a Cartesian grid read out of core (it does not fit in "
                         "memory, or outofcore=on): only -tobcc ... -write FILE.vdb works on it");
    }
    return v;
}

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

const std::vector<std::string>& latticeNames()
{
    static const std::vector<std::string> names = {"cartesian", "bcc", "both"};
    return names;
}

/// "a | b | c", the help of an option that takes @a names.
std::string alternatives(const std::vector<std::string>& names)
{
    std::string out;
    for (const std::string& n : names) out += (out.empty() ? "" : " | ") + n;
    return out;
}


std::vector<OptionSpec> resampleSpecs(bool toBcc)
{
    // The whole text a number, and the number within [lo, hi].
    auto numberIn = [](const std::string& text, double lo, double hi) {
        char* end = nullptr;
        const double s = std::strtod(text.c_str(), &end);
        return end != text.c_str() && *end == '\0' && s >= lo && s <= hi;
    };
    std::ostringstream range;
    range << "[" << kMinBccScale << ", " << kMaxBccScale << "]";
    const std::string scaleRange = range.str();
    return {filterSpec("reconstruction filter"),
        checkedOption("scale",
            toBcc ? "T = scale·h: 1.41421356 (√2, the paper's density), 1 (as dense as the grid) (√2)"
                  : "h = T/scale (√2)",
            [numberIn, scaleRange](const std::string& text) {
                if (!numberIn(text, kMinBccScale, kMaxBccScale)) {
                    throw UsageError("must be a number in " + scaleRange + ", got '" + text + "'");
                }
            }),
        checkedOption("spacing",
            toBcc ? "the BCC spacing T in world units, instead of scale="
                  : "the voxel size h in world units, instead of scale=",
            [numberIn](const std::string& text) {
                if (!numberIn(text, std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max())) {
                    throw UsageError("must be a positive length, got '" + text + "'");
                }
            })};
}

ResampleOptions resampleOptions(const Action& a, const ToolState& state)
{
    ResampleOptions options;
    options.filter = filterOption(a);
    if (a.has("scale") && a.has("spacing")) throw UsageError("-" + a.name + ": give scale= or spacing=, not both");
    if (a.has("scale")) options.scale = a.getDouble("scale", options.scale);
    if (a.has("spacing")) options.spacing = a.getDouble("spacing", 0.0);
    options.interrupter = state.interrupter;
    return options;
}

OptionSpec rawTypeSpec(const std::string& help)
{
    return checkedOption("type", help, [](const std::string& t) { parseRawType(t); });
}

OptionSpec filterSpec(const std::string& help)
{
    return choiceOption("filter", help + ": " + alternatives(filterNames()) + " (kaiser)", filterNames());
}

// ---------------------------------------------------------------------------------------------
// The registry

namespace {

std::vector<ActionDefinition>& registry()
{
    static std::vector<ActionDefinition> r; // filled before main(), by the registrations
    return r;
}

} // namespace

ActionRegistration::ActionRegistration(int rank, ActionSpec spec, ActionHandler run)
{
    registry().push_back(ActionDefinition{rank, std::move(spec), run});
}

const std::vector<ActionDefinition>& actionRegistry()
{
    static const std::vector<ActionDefinition> sorted = [] {
        std::vector<ActionDefinition> r = registry();
        std::sort(r.begin(), r.end(),
            [](const ActionDefinition& a, const ActionDefinition& b) { return a.rank < b.rank; });
        return r;
    }();
    return sorted;
}

const std::vector<ActionSpec>& actionSpecs()
{
    static const std::vector<ActionSpec> specs = [] {
        std::vector<ActionSpec> s;
        for (const ActionDefinition& d : actionRegistry()) s.push_back(d.spec);
        return s;
    }();
    return specs;
}

void runAction(const Action& a, ToolState& state)
{
    // Every action starts from std::cout's default number format, whatever the one before it
    // set (an isovalue of 30.5 printed with a leftover precision of 2 reads "30").
    std::cout.flags(std::ios::fmtflags(std::ios::dec | std::ios::skipws));
    std::cout.precision(6);
    for (const ActionDefinition& d : actionRegistry()) {
        if (d.spec.name == a.name) return d.run(a, state);
    }
    // The parser accepts only registered names, so this is a caller's mistake.
    throw UsageError("-" + a.name + " is not an action");
}

std::vector<std::string> defaultArguments()
{
    return {"-paper", "out=results"};
}

} // namespace tool
} // namespace bccvdb

// vdb_bcc_actions.h: the state vdb_bcc's actions pass along the command line, the action
// registry, and what the actions share.
#pragma once

#include "TerminalProgress.h"
#include "ToolArgs.h"

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/PolygonMesh.h>
#include <bccvdb/experiment/PaperExperiment.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/io/VdbSlabReader.h>
#include <bccvdb/outofcore/MeshVdbFile.h>
#include <bccvdb/outofcore/ResampleVdbFile.h>
#include <bccvdb/resample/Resample.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include <optional>
#include <string>
#include <vector>

namespace bccvdb {
namespace tool {

/// @brief One volume on the tool's stack: Cartesian, BCC, or both (after a conversion).
struct ToolVolume {
    std::string name;
    openvdb::FloatGrid::Ptr cartesian;  ///< may be null; the float copy every action works on
    std::optional<BccFloatGrid> bcc;    ///< may be empty; likewise
    bool integerValued = false;         ///< all samples integers (8/16-bit raw input)
    std::string bccSource;              ///< how the BCC volume came to be
    /// The Cartesian grid as read or made, when its values are not float (double, int32, int64):
    /// what -write writes, so that a conversion keeps the value type. Null for float grids.
    openvdb::GridBase::Ptr cartesianStored;
    /// The BCC samples in double precision, when they are (read, or resampled from a double
    /// grid): what -write writes; @c bcc is then their float copy.
    std::optional<BccDoubleGrid> bccDouble;
    /// A BCC volume too large for memory, left in its file (-read outofcore=): only -mesh,
    /// and -write of its mesh as PLY, work on it, slab by slab (MeshVdbFile.h).
    std::shared_ptr<const VdbSlabReader> outOfCore;
    /// A Cartesian grid too large for memory, left in its file: only -tobcc, and -write of the
    /// BCC volume as .vdb, work on it, slab by slab (ResampleVdbFile.h).
    std::shared_ptr<const VdbSlabReader> cartesianFile;
};

/// @brief The resampling of an out-of-core Cartesian grid, made when -write names its .vdb file
/// (the BCC volume never is in memory as a whole).
struct DeferredResample {
    std::shared_ptr<const VdbSlabReader> file;
    std::string volume; ///< the grid's name, and the tool volume's
    OutOfCoreResampleOptions options;
};

/// @brief A mesh of an out-of-core volume, made when -write names its PLY file (the mesh never
/// is in memory as a whole).
struct DeferredMesh {
    std::shared_ptr<const VdbSlabReader> file;
    std::string volume;
    double isovalue = 0.0;
    Method method = Method::MMH;
    OutOfCoreOptions options;
};

/// @brief What the actions share: volumes (the last is current), the last mesh, input files.
struct ToolState {
    std::vector<ToolVolume> volumes;
    std::optional<PolygonMesh> mesh;
    /// Instead of @c mesh, after -mesh of an out-of-core volume: what -write makes.
    std::optional<DeferredMesh> deferredMesh;
    /// After -tobcc of an out-of-core Cartesian grid: what -write FILE.vdb makes.
    std::optional<DeferredResample> deferredResample;
    /// One unit normal per point of @c mesh (-mesh normals=, -write), or empty for none.
    std::vector<openvdb::Vec3s> normals;
    std::string meshName;
    std::vector<std::string> inputs; ///< files read so far: never overwritten
    /// Given to every long library call: progress bars on a terminal, Ctrl-C (TerminalProgress.h).
    Interrupter* interrupter = nullptr;
    /// The current volume. @throw UsageError when there is none, or when it is out of core and
    /// @a action is not one that works on it (@a outOfCoreToo)
    ToolVolume& current(const std::string& action, bool outOfCoreToo = false);
};

// ---------------------------------------------------------------------------------------------
// The action registry. Each action lives in its own file, vdb_bcc_<action>.cc, which defines its
// handler and registers it with its spec at namespace scope:
//
//     const ActionRegistration registration{80, {"mesh", "extract an isosurface ...", {options...}, false},
//         actionMesh};
//
// The registration takes the handler, so an action declared without one does not compile, and
// adding an action touches that one file (the action sources are an object library, so every
// registration is linked).

using ActionHandler = void (*)(const Action&, ToolState&);

/// @brief One action: what the command line accepts and what it does.
struct ActionDefinition {
    int rank;            ///< position in the help (ascending)
    ActionSpec spec;
    ActionHandler run;
};

/// Registers one action before main() runs.
struct ActionRegistration {
    ActionRegistration(int rank, ActionSpec spec, ActionHandler run);
};

/// Every registered action, by rank.
const std::vector<ActionDefinition>& actionRegistry();
/// Their specs, for the parser and the help.
const std::vector<ActionSpec>& actionSpecs();
/// The built-in default job (no arguments): the paper's experiment on every shipped volume.
std::vector<std::string> defaultArguments();
/// Run the registered handler of @a action.
void runAction(const Action& action, ToolState& state);

/// @brief Resample @a v's Cartesian grid to BCC (or its BCC samples to Cartesian) in the stored
/// grid's precision (a double grid gives a double pair, and the other way round), with the
/// volume's integer rounding; the new lattice replaces the old one.
void resampleVolumeToBcc(ToolVolume& v, ResampleOptions options);
void resampleVolumeToCartesian(ToolVolume& v, ResampleOptions options);

// ---------------------------------------------------------------------------------------------
// What the actions share

/// The option values were checked against the library's names when the command line was
/// parsed; these turn them into values (a UsageError only for a caller that skipped the parser).
ResampleFilter filterOption(const Action& action); ///< filter= (kaiser)
Method methodOption(const Action& action, Method fallback); ///< method=
Boundary boundaryOption(const Action& action); ///< boundary= (active)
/// @brief The snap fractions in @a text, comma-separated ("0,0.2,0.3"), each in [0, 0.5)
/// (ExtractionOptions::snap); @a many false allows one.
/// @throw UsageError saying what is wrong, to follow "snap=TEXT" in the parser's message
std::vector<double> parseSnap(const std::string& text, bool many);
/// snap= (or snap=A,B,... with @a many), checked when the command line is parsed.
OptionSpec snapSpec(bool many);
std::vector<BoundaryConvention> conventionsOption(const Action& action); ///< boundary= of sweeps (all)
/// -mesh's isovalue: iso=, or a level set's 0 and a fog volume's 0.5 (as vdb_tool's -ls2mesh and
/// -fog2mesh); @throw UsageError for another grid class without iso=
double meshIsovalue(const Action& action, const std::string& volumeName, openvdb::GridClass cls);
/// -mesh's extraction options: boundary=, threads=, weld=, snap=, normals=gradient (the caller
/// reads the other normals=), visited cells counted, the state's interrupter.
ExtractionOptions meshExtractionOptions(const Action& action, const ToolState& state);
/// The lines -mesh prints for a mesh made (vdb_bcc, vdb_bcc_mpi): its figures, and the weld's
/// where it merged points.
void printMeshStats(const std::string& meshName, const ExtractionStats& stats, double snap, double seconds);

/// Option declarations with the library's names as their choices.
OptionSpec filterSpec(const std::string& help);
/// type= of a raw file, checked by the raw reader's own parser.
OptionSpec rawTypeSpec(const std::string& help);
/// filter=, scale= and spacing= of -tobcc (T = scale·h) or -tocart (h = T/scale).
std::vector<OptionSpec> resampleSpecs(bool toBcc);
/// The resampling @a action asks for (filter=, and scale= or spacing= where it takes them), with
/// @a state's interrupter.
ResampleOptions resampleOptions(const Action& action, const ToolState& state);
std::vector<std::string> methodNames();
std::vector<std::string> filterNames();
std::vector<std::string> boundaryNames();
std::vector<std::string> conventionNames();
const std::vector<std::string>& latticeNames(); ///< cartesian, bcc, both
/// "a | b | c", for option help.
std::string alternatives(const std::vector<std::string>& names);

double seconds(std::chrono::steady_clock::time_point t0); ///< since @a t0
std::string lowerExtension(const std::string& path);      ///< ".vdb", lower case
std::string dimsText(const openvdb::CoordBBox& box);      ///< "64x64x64", or "empty"
std::string bccDimsText(const BccFloatGrid& g);           ///< the Eq. 7 layout's "45x45x90"
/// Minimum and maximum of the active values ({0,0} when there are none).
std::pair<float, float> activeRange(const openvdb::FloatGrid& grid);
bool allIntegers(const openvdb::FloatGrid& grid);

/// The Cartesian grid of @a v: its float copy for the actions, and the grid itself kept for
/// -write when its values are of another type.
void setCartesian(ToolVolume& v, const openvdb::GridBase::Ptr& grid);

/// @brief The folders the default job reads real volumes from, in order: data=DIR alone when it
/// is given (and must exist); otherwise $BCCVDB_DATA, the project's own data/ (what
/// scripts/setup.sh obtains) and the shared data beside a development checkout, each both where
/// the binary is (build/bin/../../) and where the tool runs. @a missing gets the folders looked
/// for and not found, by the name a user knows them by.
std::vector<std::filesystem::path> findDataFolders(const Action& a, std::vector<std::string>& missing);

/// The paper's experiment on one tool volume: @a v resampled to BCC first if it has no BCC samples.
ExperimentVolume toExperiment(ToolVolume& v, ResampleFilter filter, Interrupter* interrupter);
/// Sweep every volume under every convention, writing each volume's report and plots into @a out.
void runSweeps(const ToolState& state, const std::vector<ExperimentVolume>& vols,
    const std::vector<BoundaryConvention>& convs, const std::string& out, std::vector<VolumeSweep>& all);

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

/// The options -compare accepts (vdb_bcc_compare.cc).
std::vector<OptionSpec> compareOptions();

} // namespace tool
} // namespace bccvdb

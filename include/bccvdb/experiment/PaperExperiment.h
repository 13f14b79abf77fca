// PaperExperiment.h: the paper's Section 9 experiment (Tables 1–4) on any pair of volumes: a
// Cartesian grid meshed with MC and its BCC counterpart meshed with the BCC methods, over many
// isovalues, under the three boundary conventions that change the answer.
//
// The sweeps run in parallel internally (Sweep.h); summarise(), paperFigures() and
// formatTables() are plain functions of their arguments (serial, thread-safe);
// writeVolumeReport() writes files.
#pragma once

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/extract/Sweep.h>

#include <functional>
#include <string>
#include <vector>

namespace bccvdb {

/// @brief How the edge of the sampled box is treated in the experiment.
enum class BoundaryConvention {
    Open,   ///< only cells whose vertices are all inside the box, on both lattices
    Closed, ///< beyond the box, both lattices read the trees' background (0 for the shipped
            ///< volumes and the generators); cells with at least one inside vertex are meshed
    Paper,  ///< BCC closed by one extra layer of secondary samples reading the background (the
            ///< paper's zeros); Cartesian left open
};
/// Every convention, in the order above; their names are "open", "closed", "paper".
const std::vector<BoundaryConvention>& allConventions();
/// "open", "closed" or "paper" ("?" for a value outside the enum).
const char* conventionName(BoundaryConvention c);
/// Parse a convention's name; false, leaving @a out alone, for an unknown one.
bool parseConvention(const std::string& name, BoundaryConvention& out);
/// The boundary rule each lattice uses under a convention: BCC Open → AllActive, Closed →
/// Active, Paper → AllPrimaryActive; Cartesian Closed → Active, otherwise AllActive.
Boundary bccBoundary(BoundaryConvention c);
Boundary cartesianBoundary(BoundaryConvention c);

/// @brief One volume of the experiment.
struct ExperimentVolume {
    std::string name;                  ///< the dataset's name, e.g. "neghip" or "neghip@T=h"
    openvdb::FloatGrid::Ptr cartesian; ///< meshed with MC; must not be null for sweepVolume
    BccFloatGrid bcc;                  ///< meshed with the BCC methods
    std::string cartesianDims; ///< e.g. "64x64x64" (Table 1)
    std::string bccDims;       ///< e.g. "45x45x90"
    std::string bccSource;     ///< "kaiser resampling" or "sampled independently"
};

/// @brief Table 2–4 figures of one method over the isovalues where both lattices have a surface.
struct MethodSummary {
    Method method = Method::MT;
    double trianglesPerCell = 0.0; ///< Table 2: mean over isovalues of triangles / cells
    double meanTriangles = 0.0;    ///< Table 3: mean triangle count
    double meanCells = 0.0;
    double ratioMean = 1.0;        ///< Table 4: mean of triangles / MC triangles
    double ratioStd = 0.0;         ///< Table 4: standard deviation of that ratio (population)
    int isovalues = 0;             ///< isovalues counted
};

/// @brief Every count and summary of one volume under one convention.
struct VolumeSweep {
    std::string volume;
    BoundaryConvention convention = BoundaryConvention::Closed;
    std::vector<SweepCounts> counts;      ///< counts[0] is MC, then the BCC methods
    std::vector<MethodSummary> summaries; ///< same order
    double seconds = 0.0;                 ///< wall time of the sweeps, in seconds
};

/// Methods of the experiment: MC first, then MT, MMO, MMH and MO (case 3A, a column the paper lacks).
const std::vector<Method>& experimentMethods();

/// @brief Sweep one volume under one convention and summarise it.
/// @details One sweep per experimentMethods() entry, one after another, each in parallel
///          internally (TBB); each reports to @a interrupter as a call of its own.
/// @param isovalues    strictly increasing, finite (e.g. byteIsovalues())
/// @param interrupter  progress and cancellation of each method's sweep (Interrupt.h), or null
/// @throw as sweepIsovalues (openvdb::ValueError for bad isovalues, non-finite samples or a
///        table that would not fit in memory; InterruptedError when @a interrupter says stop)
VolumeSweep sweepVolume(const ExperimentVolume& volume, BoundaryConvention convention,
    const std::vector<double>& isovalues, Interrupter* interrupter = nullptr);

/// @brief Summaries from per-isovalue counts (exposed for tests on hand-made counts).
/// @details An isovalue counts for a method when both it and MC have at least one triangle.
///          Only the isovalues both counts hold are compared (their common length).
MethodSummary summarise(const SweepCounts& method, const SweepCounts& mc);

/// @brief The paper's figures (Tables 2–4) where it has them: -1 where it has none.
struct PaperFigures {
    double trianglesPerCell = -1, meanTriangles = -1, ratioMean = -1, ratioStd = -1;
};
/// @param volume  the dataset's name; NAME@SUFFIX (another density of NAME) gives NAME's figures
/// @return the paper's figures for "mlobb" and "neghip" with MC, MT, MMO or MMH; all -1 otherwise
PaperFigures paperFigures(const std::string& volume, Method method);

/// @brief Write the sweep of one volume: CSV of every isovalue, Markdown tables beside the
///        paper's figures; returns the Markdown text.
/// @details Creates @a folder if needed, then writes FOLDER/NAME_CONVENTION.csv per sweep and
///          FOLDER/NAME.md, each atomically (AtomicFile). Serial.
/// @throw openvdb::IoError if a file cannot be written; std::filesystem::filesystem_error if
///        the folder cannot be created
std::string writeVolumeReport(const std::string& folder, const ExperimentVolume& volume,
    const std::vector<VolumeSweep>& sweeps);

/// @brief Markdown for Tables 1–4 of several volumes under one convention (sweeps of other
/// conventions are skipped), with the paper's figures in parentheses where it has them.
std::string formatTables(const std::vector<ExperimentVolume>& volumes,
    const std::vector<VolumeSweep>& sweeps, BoundaryConvention convention);

} // namespace bccvdb

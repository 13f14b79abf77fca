// vdb_bcc_actions.h: the actions of vdb_bcc and the state they pass along the command line.
#pragma once

#include "ToolArgs.h"

#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/PolygonMesh.h>
#include <bccvdb/resample/Resample.h>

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
};

/// @brief What the actions share: volumes (the last is current), the last mesh, input files.
struct ToolState {
    std::vector<ToolVolume> volumes;
    std::optional<PolygonMesh> mesh;
    std::string meshName;
    std::vector<std::string> inputs; ///< files read so far: never overwritten
    /// Given to every long library call: progress bars on a terminal, Ctrl-C (TerminalProgress.h).
    Interrupter* interrupter = nullptr;
    ToolVolume& current(const std::string& action);
};

const std::vector<ActionSpec>& actionSpecs();
/// The built-in default job (no arguments): the paper's experiment on every shipped volume.
std::vector<std::string> defaultArguments();
void runAction(const Action& action, ToolState& state);

/// @brief Resample @a v's Cartesian grid to BCC (or its BCC samples to Cartesian) in the stored
/// grid's precision (a double grid gives a double pair, and the other way round), with the
/// volume's integer rounding; the new lattice replaces the old one.
void resampleVolumeToBcc(ToolVolume& v, ResampleOptions options);
void resampleVolumeToCartesian(ToolVolume& v, ResampleOptions options);

/// The filter= option of @a action (kaiser by default), or a UsageError with "did you mean".
ResampleFilter filterOption(const Action& action);

/// -compare: volumeToMesh against the BCC methods on the current volume (vdb_bcc_compare.cc).
void actionCompare(const Action& action, ToolState& state);
/// The options -compare accepts, for the action table.
std::vector<OptionSpec> compareOptions();
/// The filter= option, declared with the library's filter names; @a help says what it is for.
OptionSpec filterSpec(const std::string& help);

} // namespace tool
} // namespace bccvdb

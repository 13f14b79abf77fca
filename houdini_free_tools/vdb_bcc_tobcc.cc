// vdb_bcc_tobcc.cc: the -tobcc action (resample the current Cartesian grid to BCC (T = √2·h)).
#include "vdb_bcc_actions.h"

#include <bccvdb/core/ErrorMessage.h>

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

/// -tobcc of an out-of-core Cartesian grid: what -write FILE.vdb will make, slab by slab.
void deferToBcc(const Action& a, ToolState& state, const ToolVolume& v)
{
    const VdbSlabReader::CartesianGrid& g = v.cartesianFile->cartesian(v.name);
    DeferredResample d;
    d.file = v.cartesianFile;
    d.volume = v.name;
    d.options.resample = resampleOptions(a, state);
    d.options.readWidth = a.getInt("chunk", 0);
    try {
        checkOutOfCoreReadWidth(d.options.readWidth); // refused now, not when -write comes
    } catch (const openvdb::ValueError& e) {
        throw UsageError("-tobcc: chunk=" + std::to_string(d.options.readWidth) + ": " + errorMessage(e));
    }
    d.options.inputs = state.inputs;
    state.deferredResample = std::move(d);
    std::cout << "tobcc " << v.name << ": " << dimsText(g.bounds) << " " << g.valueType
              << " voxels out of core, resampled slab by slab when -write names a .vdb file\n";
}

void actionToBcc(const Action& a, ToolState& state)
{
    ToolVolume& v = state.current("tobcc", /*outOfCoreToo=*/true);
    if (v.cartesianFile && !v.outOfCore) return deferToBcc(a, state, v);
    state.current("tobcc"); // an out-of-core BCC volume: refused, as other actions refuse it
    if (!v.cartesian) throw UsageError("-tobcc: the current volume has no Cartesian grid");
    if (a.has("chunk")) {
        throw UsageError("-tobcc: chunk= sets the reads of a grid read out of core; '" + v.name +
                         "' is in memory and is resampled whole");
    }
    const ProgressLabel label(state, v.name);
    const auto t0 = std::chrono::steady_clock::now();
    state.deferredResample.reset();
    resampleVolumeToBcc(v, resampleOptions(a, state));
    std::cout << "tobcc " << v.name << ": " << dimsText(v.cartesian->evalActiveVoxelBoundingBox())
              << " -> " << bccDimsText(*v.bcc) << " (T = " << v.bcc->spacing() << ", " << v.bccSource << ", "
              << std::fixed
              << std::setprecision(2) << seconds(t0) << " s)\n";
}

const ActionRegistration registration{50,
    {"tobcc", "resample the current Cartesian grid to BCC (T = √2·h, or scale=, spacing=)",
        [] {
            std::vector<OptionSpec> specs = resampleSpecs(true);
            specs.push_back(numberOption("chunk", "a grid read out of core: input indices per read along x, a "
                                                  "multiple of 128, at least 256 (0: picked from the memory)"));
            return specs;
        }(),
        false},
    actionToBcc};

} // namespace

} // namespace tool
} // namespace bccvdb

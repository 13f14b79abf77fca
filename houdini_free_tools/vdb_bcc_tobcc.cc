// vdb_bcc_tobcc.cc: the -tobcc action (resample the current Cartesian grid to BCC (T = √2·h)).
#include "vdb_bcc_actions.h"

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

void actionToBcc(const Action& a, ToolState& state)
{
    ToolVolume& v = state.current("tobcc");
    if (!v.cartesian) throw UsageError("-tobcc: the current volume has no Cartesian grid");
    const ProgressLabel label(state, v.name);
    const auto t0 = std::chrono::steady_clock::now();
    resampleVolumeToBcc(v, resampleOptions(a, state));
    std::cout << "tobcc " << v.name << ": " << dimsText(v.cartesian->evalActiveVoxelBoundingBox())
              << " -> " << bccDimsText(*v.bcc) << " (T = " << v.bcc->spacing() << ", " << v.bccSource << ", "
              << std::fixed
              << std::setprecision(2) << seconds(t0) << " s)\n";
}

const ActionRegistration registration{50,
    {"tobcc", "resample the current Cartesian grid to BCC (T = √2·h, or scale=, spacing=)",
        resampleSpecs(true), false},
    actionToBcc};

} // namespace

} // namespace tool
} // namespace bccvdb

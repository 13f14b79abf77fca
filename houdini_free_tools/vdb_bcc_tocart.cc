// vdb_bcc_tocart.cc: the -tocart action (resample the current BCC volume to a Cartesian grid (h = T/√2)).
#include "vdb_bcc_actions.h"

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

void actionToCart(const Action& a, ToolState& state)
{
    ToolVolume& v = state.current("tocart");
    if (!v.bcc) throw UsageError("-tocart: the current volume has no BCC samples");
    const ProgressLabel label(state, v.name);
    const auto t0 = std::chrono::steady_clock::now();
    resampleVolumeToCartesian(v, resampleOptions(a, state));
    std::cout << "tocart " << v.name << ": " << bccDimsText(*v.bcc) << " -> "
              << dimsText(v.cartesian->evalActiveVoxelBoundingBox()) << " (h = " << v.cartesian->voxelSize().x() << ", "
              << std::fixed
              << std::setprecision(2) << seconds(t0) << " s)\n";
}

const ActionRegistration registration{60,
    {"tocart", "resample the current BCC volume to a Cartesian grid (h = T/√2, or scale=, spacing=)",
        resampleSpecs(false), false},
    actionToCart};

} // namespace

} // namespace tool
} // namespace bccvdb

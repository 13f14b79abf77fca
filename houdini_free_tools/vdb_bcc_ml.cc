// vdb_bcc_ml.cc: the -ml action (Marschner–Lobb on [-1,1]^3 (paper Section 9)).
#include "vdb_bcc_actions.h"

#include <bccvdb/core/Synthetic.h>

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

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

const ActionRegistration registration{30,
    {"ml", "Marschner–Lobb on [-1,1]^3 (paper Section 9)",
        {integerOption("dim", "samples per axis: Cartesian n, or BCC m primary and m secondary (40 / 28)"),
            integerOption("bccdim", "with lattice=both: BCC samples per axis (28)"),
            choiceOption("lattice", alternatives(latticeNames()) + " (both)", latticeNames()),
            choiceOption("bits", "8 to quantise round(255·ρ) (32)", {"8", "32"})},
        false},
    actionMarschnerLobb};

} // namespace

} // namespace tool
} // namespace bccvdb

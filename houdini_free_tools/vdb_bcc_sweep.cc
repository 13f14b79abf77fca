// vdb_bcc_sweep.cc: the -sweep action (Tables 2–4 of the current volume over 255 isovalues, with CSV and plots).
#include "vdb_bcc_actions.h"

#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/experiment/PaperExperiment.h>

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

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

const ActionRegistration registration{100,
    {"sweep", "Tables 2–4 of the current volume over 255 isovalues, with CSV and plots",
        {{"out", "output folder (results)", {}, {}},
            choiceOption("boundary", alternatives(conventionNames()) + " (all)", conventionNames()),
            filterSpec("resampling filter if the volume has no BCC samples yet")},
        false},
    actionSweep};

} // namespace

} // namespace tool
} // namespace bccvdb

// vdb_bcc_help.cc: the -help action (list the actions).
#include "vdb_bcc_actions.h"

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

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

const ActionRegistration registration{140,
    {"help", "list the actions", {}, false},
    actionHelp};

} // namespace

} // namespace tool
} // namespace bccvdb

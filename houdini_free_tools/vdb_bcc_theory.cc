// vdb_bcc_theory.cc: the -theory action (Section 8's triangles-per-cell model from our case tables, beside the paper's).
#include "vdb_bcc_actions.h"

#include <bccvdb/core/CaseTables.h>

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

void actionTheory(const Action&, ToolState&)
{
    std::cout << formatTheoryReport();
}

const ActionRegistration registration{90,
    {"theory", "Section 8's triangles-per-cell model from our case tables, beside the paper's", {}, false},
    actionTheory};

} // namespace

} // namespace tool
} // namespace bccvdb

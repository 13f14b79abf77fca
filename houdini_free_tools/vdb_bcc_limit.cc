// vdb_bcc_limit.cc: the -limit action (bound the memory of this process for the actions after it: a step that would need more is refused before it allocates).
#include "vdb_bcc_actions.h"

#include <bccvdb/core/MemoryBudget.h>

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

void actionLimit(const Action& a, ToolState&)
{
    if (!a.has("max_memory")) throw UsageError("-limit: give max_memory=SIZE (e.g. 512M, 8G, or auto)");
    std::uint64_t bytes = 0;
    try {
        bytes = parseMemorySize(a.get("max_memory"));
    } catch (const openvdb::ValueError&) {
        throw UsageError("-limit: max_memory=" + a.get("max_memory") +
                         " is not a size (e.g. 512M, 8G, 1.5G, bytes, or auto)");
    }
    setMaxMemory(bytes);
    if (bytes == 0) {
        std::cout << "limit: max_memory=auto (what the machine has available, now "
                  << formatBytes(availableMemoryBytes()) << ")\n";
    } else {
        std::cout << "limit: max_memory=" << formatBytes(bytes) << " (this process uses "
                  << formatBytes(currentMemoryUsageBytes()) << " now)\n";
    }
}

const ActionRegistration registration{130,
    {"limit", "bound the memory of this process for the actions after it: a step that would need more is refused before it allocates",
        {checkedOption("max_memory", "SIZE: 512M, 8G, 1.5G, bytes; auto = what the machine has available (auto)",
            [](const std::string& t) { parseMemorySize(t); })},
        false},
    actionLimit};

} // namespace

} // namespace tool
} // namespace bccvdb

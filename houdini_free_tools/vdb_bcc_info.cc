// vdb_bcc_info.cc: the -info action (print dimensions, lattice, spacing, value range, active counts, memory).
#include "vdb_bcc_actions.h"

#include <bccvdb/analysis/MeshTopology.h>
#include <bccvdb/core/MemoryBudget.h>

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

void printInfo(const ToolVolume& v)
{
    std::cout << "volume '" << v.name << "'\n";
    if (v.cartesian) {
        const auto& g = *v.cartesian;
        const openvdb::CoordBBox box = g.evalActiveVoxelBoundingBox();
        const auto [lo, hi] = activeRange(g);
        std::cout << "  cartesian: " << dimsText(box) << " voxels " << box << ", spacing "
                  << g.voxelSize()[0] << ", class " << openvdb::GridBase::gridClassToString(g.getGridClass())
                  << "\n    active " << g.activeVoxelCount() << ", values [" << lo << ", " << hi
                  << "], memory " << g.memUsage() << " bytes\n";
    }
    if (v.outOfCore) {
        const VdbSlabReader::Volume& o = v.outOfCore->volume(v.name);
        std::cout << "  bcc, out of core in " << v.outOfCore->path() << ": leaves " << o.nodes[0].leaves << " primary + "
                  << o.nodes[1].leaves << " secondary in " << o.bounds[0] << ", class "
                  << openvdb::GridBase::gridClassToString(o.gridClass) << (o.isDouble ? ", double" : ", float")
                  << "\n    in memory it would take " << formatBytes(o.wholeBytes) << "\n";
    }
    if (v.cartesianFile) {
        const VdbSlabReader::CartesianGrid& o = v.cartesianFile->cartesian(v.name);
        std::cout << "  cartesian, out of core in " << v.cartesianFile->path() << ": leaves " << o.nodes.leaves << " in "
                  << o.bounds << ", " << o.valueType << ", class " << openvdb::GridBase::gridClassToString(o.gridClass)
                  << "\n    in memory it would take " << formatBytes(o.wholeBytes) << "\n";
    }
    if (v.bcc) {
        const auto& g = *v.bcc;
        const auto range = g.valueRange();
        std::cout << "  bcc: " << bccDimsText(g) << " (Eq. 7), spacing T " << g.spacing() << ", origin "
                  << g.origin() << (v.bccSource.empty() ? "" : ", " + v.bccSource) << "\n    active "
                  << g.activeSampleCount(Lattice::Primary) << " primary + "
                  << g.activeSampleCount(Lattice::Secondary) << " secondary, values [" << range.first
                  << ", " << range.second << "], memory " << g.memUsage() << " bytes\n";
    }
}

void actionInfo(const Action&, ToolState& state)
{
    if (state.volumes.empty()) std::cout << "no volumes\n";
    for (const ToolVolume& v : state.volumes) printInfo(v);
    if (state.mesh) {
        std::cout << "mesh '" << state.meshName << "': " << analyseMeshTopology(*state.mesh).report() << "\n";
    }
}

const ActionRegistration registration{70,
    {"info", "print dimensions, lattice, spacing, value range, active counts, memory", {}, false},
    actionInfo};

} // namespace

} // namespace tool
} // namespace bccvdb

// vdb_bcc_sphere.cc: the -sphere action (narrow-band level-set sphere centred at the origin).
#include "vdb_bcc_actions.h"

#include <bccvdb/core/Synthetic.h>

#include <iomanip>
#include <iostream>
#include <sstream>

namespace bccvdb {
namespace tool {

namespace {

void actionSphere(const Action& a, ToolState& state)
{
    const double radius = a.getDouble("radius", 20.0);
    const double voxel = a.getDouble("voxel", 1.0);
    const double halfWidth = a.getDouble("halfwidth", 3.0);
    if (!(radius > 0) || !(voxel > 0) || !(halfWidth > 0)) {
        throw UsageError("-sphere: radius, voxel and halfwidth must be positive");
    }
    const std::string lattice = a.get("lattice", "both");
    ToolVolume v;
    v.name = "sphere";
    if (lattice == "cartesian" || lattice == "both") {
        v.cartesian = createCartesianLevelSetSphere(float(radius), openvdb::Vec3f(0.0f), float(voxel),
            float(halfWidth));
        v.cartesian->setName("sphere");
    }
    if (lattice == "bcc" || lattice == "both") {
        // The BCC equivalent: T = √2·h, and the same band width in world units.
        const double T = std::sqrt(2.0) * voxel;
        v.bcc = createBccLevelSetSphereWorldBand(radius, openvdb::Vec3d(0.0), T, halfWidth * voxel);
        v.bcc->setName("sphere");
        v.bccSource = "sampled independently";
    }
    state.volumes.push_back(std::move(v));
}

const ActionRegistration registration{40,
    {"sphere", "narrow-band level-set sphere centred at the origin",
        {numberOption("radius", "world units (20)"),
            numberOption("voxel", "Cartesian voxel size h; BCC gets T = √2·h (1)"),
            numberOption("halfwidth", "band half-width in Cartesian voxels (3)"),
            choiceOption("lattice", alternatives(latticeNames()) + " (both)", latticeNames())},
        false},
    actionSphere};

} // namespace

} // namespace tool
} // namespace bccvdb

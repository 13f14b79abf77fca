// OpenVdbMesher.cc: the volumeToMesh reference (the one library source that includes OpenVDB's
// VolumeToMesh.h).
#include <bccvdb/analysis/OpenVdbMesher.h>

#include <openvdb/tools/VolumeToMesh.h>

#include <tbb/task_arena.h>

namespace bccvdb {

PolygonMesh openvdbVolumeToMesh(const openvdb::FloatGrid& grid, double isovalue, double adaptivity, int threads)
{
    PolygonMesh mesh;
    auto run = [&] {
        openvdb::tools::volumeToMesh(grid, mesh.points, mesh.triangles, mesh.quads, isovalue, adaptivity);
    };
    if (threads > 0) {
        tbb::task_arena arena(threads);
        arena.execute(run);
    } else {
        run();
    }
    return mesh;
}

} // namespace bccvdb

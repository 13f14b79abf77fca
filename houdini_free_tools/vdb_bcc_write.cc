// vdb_bcc_write.cc: the -write action (write volumes (.vdb, .raw) or the last mesh (.ply, .obj, .stl)).
#include "vdb_bcc_actions.h"

#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/io/MeshIO.h>
#include <bccvdb/io/RawIO.h>
#include <bccvdb/io/VdbIO.h>

#include <iomanip>
#include <limits>
#include <iostream>
#include <sstream>

namespace fs = std::filesystem;

namespace bccvdb {
namespace tool {

namespace {

/// The mesh of an out-of-core volume, made now, slab by slab, straight into its PLY file.
void writeDeferredMesh(const Action& a, ToolState& state, const std::string& path, const std::string& ext)
{
    if (ext != ".ply") {
        throw UsageError("-write " + path + ": a mesh made out of core is written as PLY (.ply), "
                         "whose counts can wait until the end");
    }
    DeferredMesh& d = *state.deferredMesh;
    OutOfCoreOptions opt = d.options;
    opt.binary = a.get("format", "binary") != "ascii";
    opt.inputs = state.inputs;
    const auto t0 = std::chrono::steady_clock::now();
    const ProgressLabel label(state, d.volume);
    OutOfCoreResult r;
    try {
        r = meshVdbFileToPly(*d.file, d.file->volume(d.volume), d.isovalue, d.method, path, opt);
    } catch (const openvdb::ValueError& e) {
        // Worded as the in-memory -mesh words it.
        const std::string what = e.what();
        if (what.rfind("isovalue ", 0) == 0) throw openvdb::ValueError("-mesh: " + what);
        throw;
    }
    const ExtractionStats& st = r.stats;
    printMeshStats(state.meshName, st, opt.extraction.snap, seconds(t0));
    std::cout << "  out of core: " << r.slabs << " slabs of " << r.slabWidth << " anchors in " << r.reads
              << " reads of the file (" << r.readSpan << " indices or more), at most "
              << r.mostSlabsHeld << " slab meshes held (" << formatBytes(r.mostHeldBytes) << "), largest slab read "
              << formatBytes(r.mostSlabBytes) << "; seconds reading " << r.readSeconds << ", extracting "
              << r.extractSeconds << ", merging " << r.mergeSeconds << ", normals and writing " << r.writeSeconds << "\n";
    std::cout << "wrote " << path << ": " << st.points << " points, " << st.triangles << " triangles"
              << (opt.extraction.gradientNormals ? ", normals" : "") << "\n";
}

/// The BCC volume of an out-of-core Cartesian grid, made now, slab by slab, straight into its
/// .vdb file; the volume then stays in that file, out of core, for -mesh ... -write FILE.ply.
void writeDeferredResample(const Action& a, ToolState& state, const std::string& path)
{
    DeferredResample& d = *state.deferredResample;
    if (a.get("lattice", "both") == "cartesian") {
        throw UsageError("-write " + path + ": '" + d.volume + "' is a Cartesian grid read out of core; it stays in " +
                         d.file->path() + " (lattice=bcc writes its BCC volume)");
    }
    for (const ToolVolume& v : state.volumes) {
        if (v.name != d.volume) {
            throw UsageError("-write " + path + ": '" + d.volume + "' is resampled out of core into a file of its own; "
                             "'" + v.name + "' would not be written with it (read one grid: -read FILE grid=NAME)");
        }
    }
    OutOfCoreResampleOptions opt = d.options;
    opt.inputs = state.inputs;
    // An unnamed grid's volume takes the file's name, as a grid read whole does.
    opt.volumeName = d.volume.empty() ? fs::path(d.file->path()).stem().string() : d.volume;
    const auto t0 = std::chrono::steady_clock::now();
    const ProgressLabel label(state, d.volume);
    const VdbSlabReader::CartesianGrid& g = d.file->cartesian(d.volume);
    const OutOfCoreResampleResult r = resampleVdbFileToBcc(*d.file, g, path, opt);
    // The Eq. 7 array that holds both lattices' active samples, as interleavedExtent() gives it.
    openvdb::CoordBBox plane = r.activeBox[0];
    plane.expand(r.activeBox[1]);
    int zLo = std::numeric_limits<int>::max(), zHi = std::numeric_limits<int>::lowest();
    for (int l = 0; l < 2; ++l) {
        if (r.activeBox[l].empty()) continue;
        zLo = std::min(zLo, 2 * r.activeBox[l].min().z() + l);
        zHi = std::max(zHi, 2 * r.activeBox[l].max().z() + l);
    }
    const std::string bccDims = plane.empty() ? std::string("empty")
                                              : std::to_string(plane.dim().x()) + "x" + std::to_string(plane.dim().y()) +
                                                    "x" + std::to_string(zHi - zLo + 1);
    std::cout << "tobcc " << d.volume << ": " << dimsText(r.inputActiveBox) << " -> " << bccDims << " (T = " << r.spacing << ", "
              << resampleFilterName(opt.resample.filter) << " resampling out of core, " << std::fixed
              << std::setprecision(2) << seconds(t0) << " s)\n" << std::defaultfloat;
    std::cout << "  out of core: " << r.reads << " reads of the file (" << r.slabs << " making leaves), "
              << r.readWidth << " indices wide, largest read " << formatBytes(r.mostReadBytes) << ", largest batch of leaves "
              << formatBytes(r.mostLeafBytes) << ", topology held " << formatBytes(r.topologyBytes) << ", values spooled "
              << formatBytes(r.spoolBytes) << "; seconds summarizing " << r.summarySeconds << ", resampling "
              << r.resampleSeconds << ", writing " << r.writeSeconds << "\n";
    std::cout << "wrote " << path << ": 1 BCC volume(s), 0 Cartesian grid(s) (" << r.leaves[0] << " + " << r.leaves[1]
              << " leaves, " << r.samples[0] << " + " << r.samples[1] << " active samples"
              << (a.get("lattice", "both") == "both" ? "; the Cartesian grid stays in " + d.file->path() + ", read out of core"
                                                     : std::string())
              << ")\n";
    const std::string name = d.volume;
    state.deferredResample.reset();
    // The volume written is read out of core from here on (-mesh ... -write FILE.ply).
    for (ToolVolume& v : state.volumes) {
        if (v.name != name) continue;
        v.outOfCore = std::make_shared<const VdbSlabReader>(path);
        v.bccSource = "resampled out of core into " + path;
    }
    state.inputs.push_back(path);
}

void actionWrite(const Action& a, ToolState& state)
{
    if (a.files.size() != 1) throw UsageError("-write takes exactly one file");
    const std::string path = a.files[0];
    const std::string ext = lowerExtension(path);
    if (ext == ".ply" || ext == ".obj" || ext == ".stl") {
        if (state.deferredMesh) return writeDeferredMesh(a, state, path, ext);
        if (!state.mesh) throw UsageError("-write " + path + ": there is no mesh yet (use -mesh first)");
        MeshFormat format = meshFormatFromPath(path);
        if (format == MeshFormat::PlyBinary && a.get("format", "binary") == "ascii") format = MeshFormat::PlyAscii;
        const bool withNormals = !state.normals.empty() && format != MeshFormat::Stl;
        writeMesh(path, *state.mesh, format, withNormals ? state.normals : std::vector<openvdb::Vec3s>(),
            state.inputs, state.interrupter);
        std::cout << "wrote " << path << ": " << state.mesh->points.size() << " points, "
                  << state.mesh->triangleCount() << " triangles" << (withNormals ? ", normals" : "") << "\n";
        return;
    }
    if (state.volumes.empty()) throw UsageError("-write " + path + ": there is no volume yet");
    if (state.deferredResample) {
        if (ext != ".vdb") {
            throw UsageError("-write " + path + ": a volume resampled out of core is written as .vdb, leaf by leaf");
        }
        return writeDeferredResample(a, state, path);
    }
    // A .vdb takes every volume, a .raw the current one: one whose samples are not in memory
    // is refused rather than left out silently.
    for (size_t i = ext == ".vdb" ? 0 : state.volumes.size() - 1; i < state.volumes.size(); ++i) {
        const ToolVolume& v = state.volumes[i];
        if (v.outOfCore) {
            throw UsageError("-write " + path + ": '" + v.name + "' is read out of core (it does not fit in memory, "
                             "or outofcore=on): only its mesh can be written, as .ply");
        }
        if (v.cartesianFile) {
            throw UsageError("-write " + path + ": '" + v.name + "' is a Cartesian grid read out of core (it does not "
                             "fit in memory, or outofcore=on): only its BCC volume can be written (-tobcc first)");
        }
    }
    if (ext == ".vdb") {
        const std::string lattice = a.get("lattice", "both");
        // Every grid in its own value type: double BCC pairs as double, Cartesian grids as read.
        VdbOutput out;
        for (const ToolVolume& v : state.volumes) {
            if (v.bcc && lattice != "cartesian") {
                if (v.bccDouble) out.bccDouble.push_back(&*v.bccDouble);
                else out.bcc.push_back(&*v.bcc);
            }
            if (v.cartesian && lattice != "bcc") {
                if (v.cartesianStored) out.cartesian.push_back(v.cartesianStored);
                else out.cartesian.push_back(v.cartesian);
            }
        }
        const size_t bccCount = out.bcc.size() + out.bccDouble.size();
        if (bccCount == 0 && out.cartesian.empty()) {
            throw UsageError("-write " + path + ": no volume has a " + lattice + " lattice to write");
        }
        writeVdb(path, out, state.inputs, state.interrupter);
        std::cout << "wrote " << path << ": " << bccCount << " BCC volume(s), " << out.cartesian.size()
                  << " Cartesian grid(s)\n";
        return;
    }
    if (ext == ".raw") {
        const ToolVolume& v = state.volumes.back();
        const RawType type = parseRawType(a.get("type", v.integerValued ? "uint8" : "float32"));
        const std::string lattice = a.get("lattice", v.bcc ? "bcc" : "cartesian");
        if (lattice == "both") {
            throw UsageError("-write " + path + ": a .raw file holds one lattice (lattice=bcc or cartesian)");
        }
        if (lattice == "bcc") {
            if (!v.bcc) throw UsageError("-write: the current volume has no BCC samples (use -tobcc)");
            const InterleavedExtent e = writeRawBcc(path, *v.bcc, type, InterleavedExtent(), state.inputs);
            std::cout << "wrote " << path << ": " << e.nx << "x" << e.ny << "x" << e.nz << " "
                      << rawTypeName(type) << " (Eq. 7 layout)\n";
        } else {
            if (!v.cartesian) throw UsageError("-write: the current volume has no Cartesian grid (use -tocart)");
            const openvdb::CoordBBox box = writeRawCartesian(path, *v.cartesian, type, state.inputs);
            std::cout << "wrote " << path << ": " << dimsText(box) << " " << rawTypeName(type) << "\n";
        }
        return;
    }
    throw UsageError("-write: cannot tell the format of '" + path + "' (.vdb, .raw, .ply, .obj, .stl)");
}

const ActionRegistration registration{20,
    {"write", "write volumes (.vdb, .raw) or the last mesh (.ply, .obj, .stl)",
        {rawTypeSpec("raw sample type uint8 | uint16 | float32"),
            choiceOption("lattice", ".vdb: both | bcc | cartesian (both); .raw: bcc | cartesian", latticeNames()),
            choiceOption("format", "ply: binary | ascii (binary)", {"binary", "ascii"})},
        true},
    actionWrite};

} // namespace

} // namespace tool
} // namespace bccvdb

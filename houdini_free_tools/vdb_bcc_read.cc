// vdb_bcc_read.cc: the -read action (read a .vdb (every BCC volume and scalar grid) or a .raw volume).
#include "vdb_bcc_actions.h"

#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/io/RawIO.h>
#include <bccvdb/io/VdbIO.h>

#include <algorithm>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace fs = std::filesystem;

namespace bccvdb {
namespace tool {

namespace {

void readInMemory(const Action& a, ToolState& state, const std::string& path, VdbContents contents);

/// With outofcore=on, or =auto (the default) when the file's BCC volumes would take more than a
/// quarter of the memory that may be used, or its Cartesian grids more than half (out of core,
/// only -tobcc works on them, so they stay in memory while most actions still fit): they stay in
/// the file, the volumes to be meshed slab by slab (MeshVdbFile.h), the grids to be resampled to
/// BCC slab by slab (ResampleVdbFile.h). True when the file has been read (out of core, or, being small, whole);
/// false when the caller is to read it whole.
bool readOutOfCore(const Action& a, ToolState& state, const std::string& path)
{
    const std::string mode = a.get("outofcore", "auto");
    if (mode == "off") return false;
    const std::uint64_t room = memoryHeadroomBytes();
    if (mode == "auto") {
        // A file much smaller than the memory is read whole without walking it twice (its
        // values would have to be packed more than 32 to 1 to take a quarter of the memory);
        // one that still does not fit is refused by readVdb(), and then read out of core.
        std::error_code ec;
        const std::uint64_t bytes = std::uint64_t(fs::file_size(path, ec));
        if (!ec && bytes <= room / 128) {
            try {
                VdbContents contents = readVdb(path);
                // Values packed far more than usual (constant leaves, zip) can still take more
                // than the quarter: then out of core, as a larger file would go.
                std::uint64_t held = 0, grids = 0;
                for (size_t b = 0; b < contents.bcc.size(); ++b) {
                    held += contents.bcc[b].memUsage();
                    if (contents.bccDouble[b]) held += contents.bccDouble[b]->memUsage();
                }
                for (const openvdb::GridBase::Ptr& g : contents.cartesian) grids += g->memUsage();
                if (held <= room / 4 && grids <= room / 2) {
                    readInMemory(a, state, path, std::move(contents));
                    return true;
                }
            } catch (const NotEnoughMemoryError&) {
                // on, out of core
            }
        }
    }
    std::shared_ptr<const VdbSlabReader> file;
    try {
        file = std::make_shared<const VdbSlabReader>(path);
    } catch (const openvdb::IoError&) {
        if (mode == "on") throw;
        return false; // readVdb says what is wrong, or reads what the slab reader cannot
    }
    const std::string want = a.get("grid");
    std::uint64_t whole = 0, wholeGrids = 0;
    std::vector<const VdbSlabReader::Volume*> chosen;
    for (const VdbSlabReader::Volume& v : file->volumes()) {
        if (!want.empty() && v.name != want) continue;
        chosen.push_back(&v);
        whole = saturatingAdd(whole, v.wholeBytes);
    }
    // Scalar grids only (what -tobcc resamples); a grid with a BCC volume's name joins it, as a
    // file read whole joins them.
    std::vector<const VdbSlabReader::CartesianGrid*> grids;
    for (const VdbSlabReader::CartesianGrid& g : file->cartesian()) {
        if (!want.empty() && g.name != want) continue;
        if (!resamplesOutOfCore(g.valueType)) continue;
        if (std::count_if(file->cartesian().begin(), file->cartesian().end(),
                [&](const VdbSlabReader::CartesianGrid& o) { return o.name == g.name; }) > 1) {
            continue; // grids read out of core are found by name: one of two namesakes would be lost
        }
        grids.push_back(&g);
        wholeGrids = saturatingAdd(wholeGrids, g.wholeBytes);
    }
    if (mode == "auto" && ((chosen.empty() && grids.empty()) || (whole <= room / 4 && wholeGrids <= room / 2))) {
        return false;
    }
    if (chosen.empty() && grids.empty()) {
        throw openvdb::ValueError(path + " has no BCC volume or scalar grid" +
                                  (want.empty() ? "" : " named '" + want + "'") + " to read out of core");
    }
    const size_t firstVolume = state.volumes.size();
    for (const VdbSlabReader::Volume* v : chosen) {
        ToolVolume t;
        t.name = v->name;
        t.outOfCore = file;
        t.bccSource = "out of core in " + path;
        state.volumes.push_back(std::move(t));
    }
    for (const VdbSlabReader::CartesianGrid* g : grids) {
        const auto volumesEnd = state.volumes.begin() + std::ptrdiff_t(firstVolume + chosen.size());
        auto same = std::find_if(state.volumes.begin() + std::ptrdiff_t(firstVolume), volumesEnd,
            [&](const ToolVolume& t) { return t.name == g->name; });
        if (same != volumesEnd) {
            same->cartesianFile = file;
            continue;
        }
        ToolVolume t;
        t.name = g->name;
        t.cartesianFile = file;
        state.volumes.push_back(std::move(t));
    }
    // The BCC volumes last, so that one stays current (-mesh) when there are both.
    std::stable_partition(state.volumes.begin() + std::ptrdiff_t(firstVolume), state.volumes.end(),
        [](const ToolVolume& t) { return !t.outOfCore; });
    std::cout << "read " << path << " out of core: " << chosen.size() << " BCC volume(s) and " << grids.size()
              << " Cartesian grid(s) that would take " << formatBytes(whole) << " and " << formatBytes(wholeGrids)
              << " in memory"
              << (mode == "on" ? "" : ", more than a quarter (volumes) or half (grids) of the " + formatBytes(room) + " that may be used")
              << "; volumes are meshed slab by slab (-mesh ... -write FILE.ply), grids resampled slab by slab "
                 "(-tobcc ... -write FILE.vdb)";
    if (file->cartesianGrids() > grids.size()) {
        std::cout << "; " << file->cartesianGrids() - grids.size()
                  << " other grid(s) are not read (outofcore=off reads everything)";
    }
    std::cout << "\n";
    return true;
}

/// The volumes and grids of a .vdb file read whole.
void readInMemory(const Action& a, ToolState& state, const std::string& path, VdbContents contents)
{
    const std::string stem = fs::path(path).stem().string();
    const std::string want = a.get("grid");
    {
        // A BCC volume and a Cartesian grid of the same name are one volume with both lattices,
        // as -tobcc or -tocart made it before -write: BCC methods take the one, mc the other.
        std::vector<bool> joined(contents.cartesian.size(), false);
        size_t added = 0;
        for (size_t b = 0; b < contents.bcc.size(); ++b) {
            BccFloatGrid& g = contents.bcc[b];
            if (!want.empty() && g.name() != want) continue;
            ToolVolume v;
            v.name = g.name();
            v.bcc = g.shallowCopy(); // shares the grids read, which nothing else holds
            if (contents.bccDouble[b]) v.bccDouble = contents.bccDouble[b]->shallowCopy();
            v.bccSource = "read from " + path;
            for (size_t i = 0; i < contents.cartesian.size(); ++i) {
                if (!joined[i] && contents.cartesian[i]->getName() == g.name()) {
                    setCartesian(v, contents.cartesian[i]);
                    joined[i] = true;
                    break;
                }
            }
            v.integerValued = (!v.cartesian || allIntegers(*v.cartesian)) && allIntegers(v.bcc->primary()) &&
                              allIntegers(v.bcc->secondary());
            state.volumes.push_back(std::move(v));
            ++added;
        }
        for (size_t i = 0; i < contents.cartesian.size(); ++i) {
            const auto& base = contents.cartesian[i];
            if (joined[i] || (!want.empty() && base->getName() != want)) continue;
            ToolVolume v;
            v.name = base->getName().empty() ? stem : base->getName();
            setCartesian(v, base);
            v.integerValued = allIntegers(*v.cartesian);
            state.volumes.push_back(std::move(v));
            ++added;
        }
        if (added == 0) {
            if (!want.empty()) throw openvdb::LookupError(path + " has no volume named '" + want + "'");
            throw openvdb::ValueError(path + " holds no scalar grid");
        }
    }
}

/// A .raw volume: its dimensions and type from the options or its name.
void readRaw(const Action& a, ToolState& state, const std::string& path)
{
    const std::string ext = lowerExtension(path);
    const std::string stem = fs::path(path).stem().string();
    if (ext != ".raw") {
        throw UsageError("-read: cannot tell the format of '" + path + "' (use .vdb or .raw)");
    }
    RawFormat fmt;
    if (auto fromName = rawFormatFromFileName(path)) fmt = *fromName;
    if (a.has("dims")) fmt.dims = parseRawDims(a.get("dims"));
    if (a.has("type")) fmt.type = parseRawType(a.get("type"));
    if (fmt.dims == openvdb::Coord(0)) {
        throw UsageError("-read: give dims=X,Y,Z for " + path + " (its name does not say them)");
    }
    const std::string lattice = a.get("lattice", "cartesian");
    const double spacing = a.getDouble("spacing", 1.0);
    ToolVolume v;
    v.name = stem.substr(0, stem.find('_'));
    v.integerValued = fmt.type != RawType::Float32;
    if (lattice == "cartesian") {
        v.cartesian = readRawCartesian(path, fmt.dims, fmt.type, spacing);
        v.cartesian->setName(v.name);
    } else if (lattice == "bcc") {
        v.bcc = readRawBcc(path, fmt.dims, fmt.type, spacing);
        v.bcc->setName(v.name);
        v.bccSource = "read (Eq. 7 layout)";
    } else {
        throw UsageError("-read: lattice=" + lattice + " is not cartesian or bcc");
    }
    state.volumes.push_back(std::move(v));
}

void actionRead(const Action& a, ToolState& state)
{
    if (a.files.size() != 1) throw UsageError("-read takes exactly one file");
    state.deferredResample.reset(); // a -tobcc before is for the volume that was current then
    const std::string path = a.files[0];
    if (!fs::exists(path)) throw openvdb::IoError("cannot read " + path + ": no such file");
    state.inputs.push_back(path);
    if (lowerExtension(path) == ".vdb") {
        if (readOutOfCore(a, state, path)) return;
        readInMemory(a, state, path, readVdb(path));
        return;
    }
    readRaw(a, state, path);
}

const ActionRegistration registration{10,
    {"read", "read a .vdb (every BCC volume and scalar grid) or a .raw volume",
        {checkedOption("dims", "X,Y,Z of a raw file (default: from a name like neghip_64x64x64_uint8.raw)",
             [](const std::string& t) { parseRawDims(t); }),
            rawTypeSpec("uint8 | uint16 | float32 of a raw file"),
            choiceOption("lattice", "cartesian | bcc (raw in the Eq. 7 layout) (cartesian)", {"cartesian", "bcc"}),
            numberOption("spacing", "voxel size h, or BCC spacing T, in world units (1)"),
            {"grid", "read only the volume or grid of this name", {}, {}},
            choiceOption("outofcore",
                "a .vdb's BCC volumes (meshed slab by slab) and scalar grids (resampled to BCC slab by slab) "
                "left in the file: on, off, or auto when the volumes would take more than a quarter of the "
                "memory that may be used, or the grids more than half (auto)",
                {"auto", "on", "off"})},
        true},
    actionRead};

} // namespace

} // namespace tool
} // namespace bccvdb

// VdbIO.cc: .vdb files: pairing BCC grids on read, tagging them on write, atomic output.
#include <bccvdb/io/VdbIO.h>

#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/core/TreeMemory.h>
#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/io/VdbSlabReader.h>

#include "PosixFile.h"
#include "VdbFileCheck.h"

#include <openvdb/io/Archive.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/io.h>

#include <algorithm>
#include <optional>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <fstream>
#include <functional>
#include <ios>
#include <memory>
#include <sstream>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace bccvdb {

namespace {

using io_detail::errorText;

constexpr const char* kPrimarySuffix = ".primary";
/// Files up to this size are read into memory before they are checked and read (readVdb).
constexpr std::uint64_t kInMemoryBytes = std::uint64_t(64) << 20;
constexpr const char* kSecondarySuffix = ".secondary";

// Exception texts from OpenVDB may span lines; ours are one line each.
std::string oneLine(std::string s)
{
    std::replace(s.begin(), s.end(), '\n', ' ');
    std::replace(s.begin(), s.end(), '\r', ' ');
    while (!s.empty() && s.back() == ' ')
        s.pop_back();
    return s;
}

bool endsWith(const std::string& s, const std::string& suffix)
{
    return s.size() >= suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// Writes a seekable archive (the format io::File writes) to a stream we own, so that a failed
/// write is seen: io::File::write does not check its stream after writing.
class ArchiveWriter : public openvdb::io::Archive
{
public:
    void writeTo(
        std::ostream& os, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta) const
    {
        Archive::write(os, grids, /*seekable=*/true, meta);
    }
};

/// How one grid of a file takes part in a BCC volume, if it does.
struct Role {
    bool bcc = false;
    Lattice lattice = Lattice::Primary;
    std::string volume;
};

/// @param at  where the grid's descriptor starts in the file, for messages
Role roleOf(const openvdb::GridBase& grid, const std::string& path, std::streamoff at)
{
    Role role;
    const std::string& name = grid.getName();
    const bool primaryName = endsWith(name, kPrimarySuffix);
    const bool secondaryName = endsWith(name, kSecondarySuffix);
    const std::string stem = primaryName     ? name.substr(0, name.size() - 8)
                             : secondaryName ? name.substr(0, name.size() - 10)
                                             : name;
    if (openvdb::Metadata::ConstPtr meta = grid[kBccLatticeMeta]) {
        const auto* s = dynamic_cast<const openvdb::StringMetadata*>(meta.get());
        if (!s) {
            OPENVDB_THROW(openvdb::ValueError,
                "VDB file '" << path << "': grid '" << name << "' (at byte " << at << ") has "
                             << kBccLatticeMeta << " metadata of type " << meta->typeName()
                             << ", not a string");
        }
        if (s->value() == "primary") {
            role.lattice = Lattice::Primary;
        } else if (s->value() == "secondary") {
            role.lattice = Lattice::Secondary;
        } else {
            OPENVDB_THROW(openvdb::ValueError,
                "VDB file '" << path << "': grid '" << name << "' (at byte " << at << ") has "
                             << kBccLatticeMeta << " = '" << s->value()
                             << "' (expected primary or secondary)");
        }
        role.bcc = true;
        role.volume = stem;
        if (openvdb::Metadata::ConstPtr vol = grid[kBccVolumeMeta]) {
            if (const auto* vs = dynamic_cast<const openvdb::StringMetadata*>(vol.get())) {
                if (!vs->value().empty()) role.volume = vs->value();
            }
        }
    } else if (primaryName || secondaryName) {
        role.bcc = true;
        role.lattice = primaryName ? Lattice::Primary : Lattice::Secondary;
        role.volume = stem;
    }
    return role;
}

template <typename GridT> openvdb::FloatGrid::Ptr convertToFloat(const GridT& src)
{
    auto tree = std::make_shared<openvdb::FloatTree>(src.constTree());
    auto out = openvdb::FloatGrid::create(tree);
    out->setTransform(src.transform().copy());
    for (auto it = src.beginMeta(); it != src.endMeta(); ++it) {
        out->insertMeta(it->first, *it->second);
    }
    return out;
}

struct PendingPair {
    std::string name;
    openvdb::GridBase::Ptr grids[2]; // indexed by Lattice
    std::streamoff at[2] = {0, 0};   // where their descriptors start, for messages
};

/// The pair as a float volume (the working copy every extractor takes); a double pair is also
/// kept as it was stored, in @a asDouble.
BccFloatGrid makeVolume(const PendingPair& pair, const std::string& path, std::optional<BccDoubleGrid>& asDouble)
{
    const auto& p = pair.grids[0];
    const auto& s = pair.grids[1];
    const std::string where = "VDB file '" + path + "': BCC volume '" + pair.name + "' (grids at byte " +
                              std::to_string(pair.at[p ? 0 : 1]) +
                              (p && s ? " and " + std::to_string(pair.at[1]) : std::string()) + ")";
    if (!p || !s) {
        const auto& have = p ? p : s;
        OPENVDB_THROW(openvdb::ValueError, where << " has a " << (p ? "primary" : "secondary")
                                                 << " grid ('" << have->getName() << "') but no "
                                                 << (p ? "secondary" : "primary") << " grid");
    }
    if (p->valueType() != s->valueType() || p->type() != s->type()) {
        OPENVDB_THROW(openvdb::ValueError, where << " pairs a primary grid of type " << p->type()
                                                 << " with a secondary grid of type " << s->type()
                                                 << "; both must hold the same value type");
    }
    openvdb::FloatGrid::Ptr fp, fs;
    if (auto a = openvdb::gridPtrCast<openvdb::FloatGrid>(p)) {
        fp = a;
        fs = openvdb::gridPtrCast<openvdb::FloatGrid>(s);
    } else if (auto d = openvdb::gridPtrCast<openvdb::DoubleGrid>(p)) {
        auto ds = openvdb::gridPtrCast<openvdb::DoubleGrid>(s);
        fp = convertToFloat(*d);
        fs = convertToFloat(*ds);
        const std::string why = BccDoubleGrid::checkTransforms(d->transform(), ds->transform());
        if (!why.empty()) OPENVDB_THROW(openvdb::ValueError, where << ": " << why);
        asDouble.emplace(d, ds);
        asDouble->setName(pair.name);
    }
    if (!fp || !fs) {
        OPENVDB_THROW(openvdb::ValueError, where
                                               << " has grids of type " << p->type()
                                               << "; a BCC volume needs float (or double) samples");
    }
    const std::string why = BccFloatGrid::checkTransforms(fp->transform(), fs->transform());
    if (!why.empty()) OPENVDB_THROW(openvdb::ValueError, where << ": " << why);
    BccFloatGrid volume(fp, fs);
    volume.setName(pair.name);
    return volume;
}

/// @brief The heap a read of a file takes, from its trees' node counts (VdbFileCheck.h): every
/// tree as stored, and for each double grid the float copy its BCC pair gets (pairGrids; which
/// grids pair up is known only once they are read, so every double grid is counted).
std::uint64_t estimateReadBytes(const std::vector<detail::TreeWalk>& trees)
{
    std::uint64_t bytes = 0;
    for (const detail::TreeWalk& t : trees) {
        bytes = saturatingAdd(bytes, t.heapBytes);
        if (t.valueType == openvdb::typeNameAsString<double>()) {
            bytes = saturatingAdd(bytes, treeBytes<openvdb::FloatTree>(t.nodes));
        }
    }
    return bytes;
}

/// "2 trees, 1200 leaves" for a memory refusal.
std::string treesText(const std::vector<detail::TreeWalk>& trees)
{
    std::uint64_t leaves = 0;
    for (const detail::TreeWalk& t : trees)
        leaves += t.nodes.leaves;
    return std::to_string(trees.size()) + (trees.size() == 1 ? " tree, " : " trees, ") +
           std::to_string(leaves) + (leaves == 1 ? " leaf" : " leaves");
}

[[noreturn]] void readFailed(const std::string& path, const std::string& why)
{
    OPENVDB_THROW(openvdb::IoError, "cannot read VDB file '" << path << "': " << oneLine(why));
}

/// Reads a whole archive as io::Stream does (OpenVDB 10's Stream::Stream, without delayed loading),
/// but where the file has grid offsets it checks that each grid's reading stopped at the grid's
/// end: after a misread tree, io::Stream would read the next descriptor from the middle of the
/// data, and allocate whatever lengths it finds there.
class ArchiveReader : public openvdb::io::Archive
{
public:
    /// Which grids to read and how much of each: nothing (the grid is skipped, and its entry
    /// in the grids read is null), or the voxels of a box (CoordBBox::inf() for all of them).
    using Selection = std::function<std::optional<openvdb::CoordBBox>(const openvdb::io::GridDescriptor&)>;

    /// @param at  gets where each grid's descriptor starts
    /// @param select  null: every grid whole; otherwise what to read of each (the file must
    ///                have grid offsets, to skip grids, and no instances)
    void readFrom(std::istream& is, const std::string& path, openvdb::GridPtrVec& grids,
        std::vector<std::streamoff>& at, openvdb::MetaMap& meta, const Selection& select = nullptr)
    {
        try {
            readHeader(is);
        } catch (const std::exception& e) {
            stopped(is, path, "its header:", e);
        }
        // Tag the stream with the header's versions and compression, as io::Stream does; the
        // pointer set into the stream must not outlive the metadata it points to.
        auto streamMetadata = std::make_shared<openvdb::io::StreamMetadata>();
        openvdb::io::setStreamMetadataPtr(is, streamMetadata, /*transfer=*/false);
        struct ClearOnExit {
            std::istream& is;
            ~ClearOnExit() { openvdb::io::clearStreamMetadataPtr(is); }
        } clearOnExit{is};
        openvdb::io::setVersion(is, libraryVersion(), fileVersion());
        openvdb::io::setDataCompression(is, compression());

        int32_t gridCount = 0;
        try {
            meta.readMeta(is);
            gridCount = readGridCount(is);
        } catch (const std::exception& e) {
            stopped(is, path, "its metadata:", e);
        }
        std::vector<openvdb::io::GridDescriptor> descriptors;
        NamedGridMap namedGrids;
        for (int32_t i = 0; i < gridCount; ++i) {
            const std::streamoff descriptorAt = is.tellg();
            openvdb::io::GridDescriptor gd;
            openvdb::GridBase::Ptr grid;
            auto where = [&] {
                std::ostringstream os;
                os << "grid " << i + 1 << " of " << gridCount << " ('"
                   << openvdb::io::GridDescriptor::nameAsString(gd.uniqueName()) << "')";
                return os.str();
            };
            try {
                grid = gd.read(is); // refuses unregistered grid types
                if (select) {
                    if (!inputHasGridOffsets() || gd.isInstance()) {
                        readFailed(path, "it was written without grid offsets or with instanced grids, so "
                                         "it can only be read whole, not a slab at a time");
                    }
                    const std::optional<openvdb::CoordBBox> box = select(gd);
                    if (!box) {
                        is.seekg(gd.getEndPos());
                        grids.push_back(nullptr);
                        at.push_back(descriptorAt);
                        descriptors.push_back(gd);
                        continue;
                    }
                    // Leaves outside the box are unpacked into a scratch buffer and dropped
                    // (LeafNode::readBuffers). The stream is not marked seekable: OpenVDB would
                    // then seek over them by the sizes in the grid's delayed-load metadata,
                    // which the layout check does not verify (it checks the chunks' own sizes,
                    // which the unpacking reads).
                    readGrid(grid, gd, is, *box);
                } else {
                    readGrid(grid, gd, is);
                }
            } catch (const openvdb::IoError& e) {
                if (std::string(e.what()).find("cannot read VDB file '" + path + "'") != std::string::npos) throw;
                stopped(is, path, where() + ", whose descriptor starts at byte " + std::to_string(descriptorAt) + ":", e);
            } catch (const std::exception& e) {
                // What the layout check cannot see (packed bytes that do not unpack, a
                // transform that does not invert) OpenVDB finds: say where.
                stopped(is, path, where() + ", whose descriptor starts at byte " +
                                      std::to_string(descriptorAt) + ":",
                    e);
            }
            if (inputHasGridOffsets()) {
                const std::streamoff end = is.tellg();
                if (end != gd.getEndPos()) {
                    std::ostringstream os;
                    os << where() << ": its data was read up to byte " << end
                       << ", but its descriptor says it ends at byte " << gd.getEndPos()
                       << " (damaged tree data)";
                    readFailed(path, os.str());
                }
            }
            grids.push_back(grid);
            at.push_back(descriptorAt);
            descriptors.push_back(gd);
            namedGrids[gd.uniqueName()] = grid;
        }
        for (size_t i = 0; i < descriptors.size(); ++i) {
            if (!grids[i]) continue; // skipped (select)
            try {
                connectInstance(descriptors[i], namedGrids);
            } catch (const std::exception& e) {
                // An instance whose parent is not in the file.
                readFailed(path, "grid '" + descriptors[i].gridName() + "' (descriptor at byte " +
                                     std::to_string(at[i]) + "): " + e.what());
            }
        }
    }

private:
    /// An exception from OpenVDB's reading, as one line that says where it stopped.
    [[noreturn]] static void stopped(
        std::istream& is, const std::string& path, const std::string& where, const std::exception& e)
    {
        is.clear();
        std::ostringstream os;
        os << where << " OpenVDB stopped reading it at byte " << is.tellg() << ": "
           << (dynamic_cast<const std::ios_base::failure*>(&e)
                      ? "the file ends early or cannot be read"
                      : e.what());
        readFailed(path, os.str());
    }
};

/// The grids of a file sorted into BCC volumes (paired by role) and Cartesian grids.
/// @param at  where each grid's descriptor starts in the file, for messages
VdbContents pairGrids(const openvdb::GridPtrVec& grids, const std::vector<std::streamoff>& at,
    const openvdb::MetaMap& meta, const std::string& path)
{
    VdbContents out;
    out.path = path;
    out.metadata = meta;
    std::vector<PendingPair> pairs;
    for (size_t i = 0; i < grids.size(); ++i) {
        const openvdb::GridBase::Ptr& g = grids[i];
        if (!g) continue;
        const Role role = roleOf(*g, path, at[i]);
        if (!role.bcc) {
            out.cartesian.push_back(g);
            continue;
        }
        auto it = std::find_if(pairs.begin(), pairs.end(),
            [&](const PendingPair& p) { return p.name == role.volume; });
        if (it == pairs.end()) {
            pairs.push_back(PendingPair{role.volume, {}});
            it = pairs.end() - 1;
        }
        const int half = role.lattice == Lattice::Primary ? 0 : 1;
        openvdb::GridBase::Ptr& slot = it->grids[half];
        if (slot) {
            OPENVDB_THROW(openvdb::ValueError,
                "VDB file '" << path << "': BCC volume '" << role.volume << "' has two "
                             << latticeName(role.lattice) << " grids ('" << slot->getName()
                             << "' and '" << g->getName() << "') at bytes " << it->at[half]
                             << " and " << at[i]);
        }
        slot = g;
        it->at[half] = at[i];
    }
    for (const PendingPair& p : pairs) {
        std::optional<BccDoubleGrid> asDouble;
        out.bcc.push_back(makeVolume(p, path, asDouble));
        out.bccDouble.push_back(std::move(asDouble));
    }
    return out;
}

/// @brief Run @a read, which reads the .vdb file @a path with OpenVDB, and give what it throws
/// as one IoError line naming the file (readFailed()); a memory refusal passes as it is.
template <typename Read> void readingVdbFile(const std::string& path, Read&& read)
{
    try {
        read();
    } catch (const NotEnoughMemoryError&) {
        throw;
    } catch (const openvdb::IoError& e) {
        // Our own readFailed() lands here too; do not wrap it twice.
        const std::string what = e.what();
        if (what.find("cannot read VDB file '" + path + "'") != std::string::npos) throw;
        readFailed(path, what);
    } catch (const std::ios_base::failure&) {
        readFailed(path, "it ends early or cannot be read (truncated, or not a VDB file)");
    } catch (const openvdb::Exception& e) {
        readFailed(path, e.what());
    } catch (const std::bad_alloc&) {
        readFailed(path, "it asks for more memory than there is (corrupt?)");
    } catch (const std::exception& e) {
        readFailed(path, e.what());
    }
}

} // namespace

std::vector<std::string> VdbContents::bccNames() const
{
    std::vector<std::string> names;
    for (const auto& v : bcc)
        names.push_back(v.name());
    return names;
}

const BccFloatGrid* VdbContents::findBcc(const std::string& name) const
{
    for (const auto& v : bcc) {
        if (v.name() == name) return &v;
    }
    return nullptr;
}

openvdb::GridBase::Ptr VdbContents::findCartesian(const std::string& name) const
{
    for (const auto& g : cartesian) {
        if (g && g->getName() == name) return g;
    }
    return nullptr;
}

const BccFloatGrid& VdbContents::bccVolume(const std::string& name) const
{
    if (!name.empty()) {
        if (const BccFloatGrid* v = findBcc(name)) return *v;
    } else if (bcc.size() == 1) {
        return bcc.front();
    }
    std::ostringstream os;
    os << "VDB file '" << path << "' ";
    if (bcc.empty()) {
        os << "holds no BCC volume";
    } else {
        if (name.empty()) {
            os << "holds " << bcc.size() << " BCC volumes; name one:";
        } else {
            os << "holds no BCC volume '" << name << "'; it holds";
        }
        for (size_t i = 0; i < bcc.size(); ++i)
            os << (i ? ", '" : " '") << bcc[i].name() << "'";
    }
    if (!cartesian.empty()) os << " (and " << cartesian.size() << " Cartesian grid(s))";
    OPENVDB_THROW(openvdb::ValueError, os.str());
}

VdbContents readVdb(const std::string& path)
{
    openvdb::initialize();

    // Say why a file cannot be opened in the system's words, before OpenVDB gets to it.
    {
        const io_detail::ReadableFile file(path, "cannot read VDB file");
        if (file.size() == 0) file.fail("the file is empty");
    }

    openvdb::GridPtrVec grids;
    std::vector<std::streamoff> gridsAt;
    openvdb::MetaMap meta;
    readingVdbFile(path, [&] {
        // Read sequentially from a stream that throws on any short read, so that a truncated
        // file is refused rather than read as garbage.
        std::ifstream file(path, std::ios::in | std::ios::binary);
        if (!file) readFailed(path, "cannot open it");
        // The size is the opened file's, which a rename since the stat above cannot change.
        file.seekg(0, std::ios::end);
        const std::streamoff fileBytes = file.tellg();
        if (fileBytes < 0) readFailed(path, "cannot find its size");
        // A file of up to kInMemoryBytes is read once, into memory: the check below and
        // OpenVDB then read the very same bytes (another process may write the file between
        // them), and the check's many small reads and seeks are not system calls.
        std::istringstream inMemory;
        std::istream* in = &file;
        if (uint64_t(fileBytes) <= kInMemoryBytes) {
            std::string bytes(size_t(fileBytes), '\0');
            file.seekg(0);
            if (!file.read(&bytes[0], fileBytes)) readFailed(path, "cannot read it");
            inMemory.str(bytes);
            in = &inMemory;
        }
        std::istream& is = *in;
        // OpenVDB allocates what the file's counts and lengths say before it finds the file too
        // short for them, which for one damaged byte can take seconds and gigabytes, and trusts
        // the sizes of a tree's compressed chunks: check them all first.
        const detail::VdbLayout layout = detail::checkVdbLayout(is, uint64_t(fileBytes));
        if (!layout.problem.empty()) readFailed(path, layout.problem);
        // The walk counted every tree's nodes: refuse a file whose grids will not fit, before
        // OpenVDB allocates them.
        checkAllocation(estimateReadBytes(layout.trees), "reading VDB file '" + path + "' (" +
                                                             treesText(layout.trees) + ")");
        is.clear();
        is.seekg(0);
        is.exceptions(std::ios::failbit | std::ios::badbit);
        ArchiveReader().readFrom(is, path, grids, gridsAt, meta);
    });
    try {
        return pairGrids(grids, gridsAt, meta, path);
    } catch (const openvdb::ValueError& e) {
        // Our own refusals of the pairing name the file already.
        if (std::string(e.what()).find("'" + path + "'") != std::string::npos) throw;
        readFailed(path, e.what());
    } catch (const openvdb::Exception& e) {
        // From OpenVDB's own code on what the file held (metadata of unexpected types, say).
        readFailed(path, e.what());
    } catch (const std::bad_alloc&) {
        readFailed(path, "its grids need more memory than there is");
    } catch (const std::exception& e) {
        readFailed(path, e.what());
    }
}

BccFloatGrid readBccVolume(const std::string& path, const std::string& name)
{
    VdbContents contents = readVdb(path);
    // The volume itself, not a copy of it: the rest of the file goes with `contents`.
    return std::move(const_cast<BccFloatGrid&>(contents.bccVolume(name)));
}

namespace {

/// Tagged shallow copies of a BCC volume's two grids (they share the trees, so tagging them
/// leaves the caller's grids alone).
template <typename TreeT>
void addPair(const BccGrid<TreeT>& v, const std::string& path, std::vector<std::string>& names,
    openvdb::GridCPtrVec& grids)
{
    if (std::find(names.begin(), names.end(), v.name()) != names.end()) {
        OPENVDB_THROW(openvdb::ValueError, "cannot write VDB file '"
                                               << path << "': two BCC volumes are both called '"
                                               << v.name() << "'");
    }
    names.push_back(v.name());
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        // The written grid shares the volume's tree; only its metadata differs.
        const openvdb::MetaMap::Ptr meta = v.grid(l).copyMeta();
        meta->insertMeta(openvdb::GridBase::META_GRID_NAME,
            openvdb::StringMetadata(v.name() + (l == Lattice::Primary ? kPrimarySuffix : kSecondarySuffix)));
        meta->insertMeta(kBccLatticeMeta, openvdb::StringMetadata(latticeName(l)));
        meta->insertMeta(kBccVolumeMeta, openvdb::StringMetadata(v.name()));
        grids.push_back(v.grid(l).copyReplacingMetadata(*meta));
    }
}

} // namespace

void writeVdb(const std::string& path, const std::vector<BccFloatGrid>& bcc,
    const openvdb::GridCPtrVec& cartesian, const openvdb::MetaMap& metadata,
    const std::vector<std::string>& inputs)
{
    VdbOutput out;
    for (const BccFloatGrid& v : bcc) out.bcc.push_back(&v);
    out.cartesian = cartesian;
    out.metadata = metadata;
    writeVdb(path, out, inputs);
}

void writeVdb(const std::string& path, const VdbOutput& out, const std::vector<std::string>& inputs,
    Interrupter* interrupter)
{
    openvdb::initialize();
    // OpenVDB writes the archive in one call: the interrupter is asked before and after it.
    const std::string what = "writing " + path;
    Progress progress(interrupter, what.c_str());
    progress.check();
    openvdb::GridCPtrVec grids;
    std::vector<std::string> names;
    for (const BccFloatGrid* v : out.bcc) addPair(*v, path, names, grids);
    for (const BccDoubleGrid* v : out.bccDouble) addPair(*v, path, names, grids);
    const openvdb::GridCPtrVec& cartesian = out.cartesian;
    const openvdb::MetaMap& metadata = out.metadata;
    for (const openvdb::GridBase::ConstPtr& g : cartesian) {
        if (!g) {
            OPENVDB_THROW(openvdb::ValueError,
                "cannot write VDB file '" << path << "': a Cartesian grid is null");
        }
        const std::string& n = g->getName();
        if ((*g)[kBccLatticeMeta] || endsWith(n, kPrimarySuffix) || endsWith(n, kSecondarySuffix)) {
            OPENVDB_THROW(openvdb::ValueError,
                "cannot write VDB file '" << path << "': Cartesian grid '" << n
                                          << "' would be read back as half of a BCC volume ("
                                          << kBccLatticeMeta
                                          << " metadata or a .primary/.secondary name); rename it");
        }
        grids.push_back(g);
    }

    AtomicFile file(path, inputs);
    try {
        std::ofstream os(file.tempPath(), std::ios::out | std::ios::binary | std::ios::trunc);
        if (!os) {
            const int err = errno;
            OPENVDB_THROW(openvdb::IoError, "cannot write '" << path << "': cannot open '"
                                                             << file.tempPath()
                                                             << "': " << errorText(err));
        }
        os.exceptions(std::ios::failbit | std::ios::badbit);
        ArchiveWriter().writeTo(os, grids, metadata);
        os.flush();
        os.close();
        progress.finish(); // the last chance to stop: nothing is in place yet
    } catch (const std::ios_base::failure&) {
        const int err = errno;
        OPENVDB_THROW(openvdb::IoError,
            "cannot write '" << path << "': writing '" << file.tempPath()
                             << "' failed: " << (err ? errorText(err) : "I/O error"));
    } catch (const openvdb::IoError&) {
        throw;
    } catch (const InterruptedError&) {
        throw;
    } catch (const openvdb::Exception& e) {
        OPENVDB_THROW(openvdb::IoError, "cannot write '" << path << "': " << oneLine(e.what()));
    }
    file.commit();
}

void writeVdb(
    const std::string& path, const VdbContents& contents, const std::vector<std::string>& inputs)
{
    // Each BCC volume as it was stored: double pairs as double.
    VdbOutput out;
    for (size_t i = 0; i < contents.bcc.size(); ++i) {
        if (i < contents.bccDouble.size() && contents.bccDouble[i]) {
            out.bccDouble.push_back(&*contents.bccDouble[i]);
        } else {
            out.bcc.push_back(&contents.bcc[i]);
        }
    }
    out.cartesian.assign(contents.cartesian.begin(), contents.cartesian.end());
    out.metadata = contents.metadata;
    writeVdb(path, out, inputs);
}

BccFloatGrid toFloatBcc(const BccDoubleGrid& volume)
{
    BccFloatGrid out(convertToFloat(volume.primary()), convertToFloat(volume.secondary()));
    out.setName(volume.name());
    return out;
}

openvdb::FloatGrid::Ptr toFloatGrid(const openvdb::GridBase::Ptr& grid)
{
    if (!grid) OPENVDB_THROW(openvdb::ValueError, "toFloatGrid: null grid");
    if (auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(grid)) return f;
    if (auto d = openvdb::gridPtrCast<openvdb::DoubleGrid>(grid)) return convertToFloat(*d);
    if (auto i = openvdb::gridPtrCast<openvdb::Int32Grid>(grid)) return convertToFloat(*i);
    if (auto i = openvdb::gridPtrCast<openvdb::Int64Grid>(grid)) return convertToFloat(*i);
    OPENVDB_THROW(openvdb::ValueError,
        "grid '" << grid->getName() << "' has values of type " << grid->valueType()
                 << "; only float, double, int32 and int64 grids convert to float");
}

} // namespace bccvdb

namespace bccvdb {

namespace {

/// What names the file at @a path now: device, inode, size and times (fstat of the opened file).
VdbSlabReader::FileIdentity fileIdentity(const std::string& path)
{
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) readFailed(path, "cannot open it: " + io_detail::errorText(errno));
    struct stat st;
    const int r = ::fstat(fd, &st);
    const int err = errno;
    ::close(fd);
    if (r != 0) readFailed(path, "cannot stat it: " + io_detail::errorText(err));
    VdbSlabReader::FileIdentity id;
    id.device = std::uint64_t(st.st_dev);
    id.inode = std::uint64_t(st.st_ino);
    id.size = std::uint64_t(st.st_size);
    id.modified = st.st_mtim;
    id.changed = st.st_ctim;
    return id;
}

} // namespace

bool VdbSlabReader::FileIdentity::operator==(const FileIdentity& o) const
{
    return device == o.device && inode == o.inode && size == o.size && modified.tv_sec == o.modified.tv_sec &&
           modified.tv_nsec == o.modified.tv_nsec && changed.tv_sec == o.changed.tv_sec &&
           changed.tv_nsec == o.changed.tv_nsec;
}

bool VdbSlabReader::isTheCheckedFile(const FileIdentity& now) const
{
    FileIdentity checked = mIdentity;
    if (!mCompareDevice) checked.device = now.device;
    return now == checked;
}

namespace {

/// The fixed-size fields of serialize(), little or big endian as this machine is: the bytes
/// travel between processes of one program, never into a file.
struct SerialWriter {
    std::ostringstream os;
    template <typename T> void put(const T& v) { os.write(reinterpret_cast<const char*>(&v), sizeof(T)); }
    void text(const std::string& s)
    {
        put(std::uint64_t(s.size()));
        os.write(s.data(), std::streamsize(s.size()));
    }
};
struct SerialReader {
    std::istringstream is;
    explicit SerialReader(const std::string& b) : is(b) {}
    [[noreturn]] static void bad() { OPENVDB_THROW(openvdb::ValueError, "these bytes are not a serialized VdbSlabReader"); }
    template <typename T> T get()
    {
        T v{};
        if (!is.read(reinterpret_cast<char*>(&v), sizeof(T))) bad();
        return v;
    }
    std::string text()
    {
        const std::uint64_t n = get<std::uint64_t>();
        if (n > (std::uint64_t(1) << 32)) bad();
        std::string s(size_t(n), '\0');
        if (n > 0 && !is.read(s.data(), std::streamsize(n))) bad();
        return s;
    }
};
constexpr std::uint64_t kSerialTag = 0x626363766462534cull; // "bccvdbSL", and a version below
constexpr std::uint32_t kSerialVersion = 1;

} // namespace

std::string VdbSlabReader::serialize() const
{
    SerialWriter w;
    w.put(kSerialTag);
    w.put(kSerialVersion);
    w.text(mPath);
    w.put(mIdentity);
    w.put(std::uint64_t(mCartesianGrids));
    w.put(std::uint64_t(mVolumes.size()));
    for (const Volume& v : mVolumes) {
        w.text(v.name);
        w.put(std::int32_t(v.gridClass));
        w.put(std::uint8_t(v.isDouble));
        std::ostringstream t;
        v.transform->write(t);
        w.text(t.str());
        for (int l = 0; l < 2; ++l) {
            w.put(v.bounds[l]);
            w.put(std::uint64_t(v.leafColumns[l].size()));
            for (const auto& c : v.leafColumns[l]) {
                w.put(std::int32_t(c.first));
                w.put(c.second);
            }
            w.put(v.nodes[l]);
            w.put(std::uint64_t(v.gridIndex[l]));
        }
        w.put(v.wholeBytes);
    }
    return w.os.str();
}

VdbSlabReader VdbSlabReader::deserialize(const std::string& bytes)
{
    SerialReader r(bytes);
    if (r.get<std::uint64_t>() != kSerialTag || r.get<std::uint32_t>() != kSerialVersion) SerialReader::bad();
    VdbSlabReader out;
    out.mCompareDevice = false;
    out.mPath = r.text();
    out.mIdentity = r.get<FileIdentity>();
    out.mCartesianGrids = size_t(r.get<std::uint64_t>());
    const std::uint64_t volumes = r.get<std::uint64_t>();
    if (volumes > bytes.size()) SerialReader::bad();
    for (std::uint64_t i = 0; i < volumes; ++i) {
        Volume v;
        v.name = r.text();
        v.gridClass = openvdb::GridClass(r.get<std::int32_t>());
        v.isDouble = r.get<std::uint8_t>() != 0;
        std::istringstream t(r.text());
        openvdb::io::setCurrentVersion(t); // the map as this OpenVDB writes it
        auto transform = std::make_shared<openvdb::math::Transform>();
        transform->read(t);
        if (!t) SerialReader::bad();
        v.transform = transform;
        for (int l = 0; l < 2; ++l) {
            v.bounds[l] = r.get<openvdb::CoordBBox>();
            const std::uint64_t n = r.get<std::uint64_t>();
            if (n > bytes.size()) SerialReader::bad();
            for (std::uint64_t c = 0; c < n; ++c) {
                const int x = r.get<std::int32_t>();
                v.leafColumns[l].emplace_back(x, r.get<std::uint64_t>());
            }
            v.nodes[l] = r.get<TreeNodeCounts>();
            v.gridIndex[l] = size_t(r.get<std::uint64_t>());
        }
        v.wholeBytes = r.get<std::uint64_t>();
        out.mVolumes.push_back(std::move(v));
    }
    if (r.is.peek() != std::char_traits<char>::eof()) SerialReader::bad();
    return out;
}

std::uint64_t VdbSlabReader::leavesInColumns(const Volume& v, int lattice, int xmin, int xmax)
{
    std::uint64_t n = 0;
    for (const auto& c : v.leafColumns[lattice]) n += (c.first >= (xmin >> 3) && c.first <= (xmax >> 3)) ? c.second : 0;
    return n;
}

VdbSlabReader::VdbSlabReader(const std::string& path) : mPath(path)
{
    openvdb::initialize();
    {
        const io_detail::ReadableFile file(path, "cannot read VDB file");
        if (file.size() == 0) file.fail("the file is empty");
    }
    mIdentity = fileIdentity(path);
    openvdb::GridPtrVec grids;
    std::vector<std::streamoff> gridsAt;
    openvdb::MetaMap meta;
    std::vector<detail::TreeWalk> trees;
    readingVdbFile(path, [&] {
        std::ifstream file(path, std::ios::in | std::ios::binary);
        if (!file) readFailed(path, "cannot open it");
        // The opened file's size, which a rename since the stat above cannot change.
        file.seekg(0, std::ios::end);
        const std::streamoff bytes = file.tellg();
        if (bytes < 0 || std::uint64_t(bytes) != mIdentity.size) readFailed(path, "it changed while it was opened");
        file.seekg(0);
        const detail::VdbLayout layout = detail::checkVdbLayout(file, mIdentity.size);
        if (!layout.problem.empty()) readFailed(path, layout.problem);
        trees = layout.trees;
        // Each grid's topology, one at a time, clipped to nothing: the transforms, metadata
        // and pairing of the grids, for the largest tree's nodes without values.
        std::uint64_t largest = 0;
        for (const detail::TreeWalk& t : trees) {
            TreeNodeCounts n = t.nodes;
            largest = std::max(largest, treeBytes<openvdb::FloatTree>({0, n.lowers, n.uppers}) +
                                            n.leaves * (sizeof(openvdb::FloatTree::LeafNodeType) + kMallocOverheadBytes));
        }
        checkAllocation(largest, "checking VDB file '" + path + "' (" + treesText(trees) + ")");
        file.clear();
        file.seekg(0);
        file.exceptions(std::ios::failbit | std::ios::badbit);
        ArchiveReader().readFrom(file, path, grids, gridsAt, meta,
            [](const openvdb::io::GridDescriptor&) { return std::optional<openvdb::CoordBBox>(openvdb::CoordBBox()); });
    });
    if (trees.size() != grids.size()) readFailed(path, "its grids and trees do not match (instances?)");
    const VdbContents contents = pairGrids(grids, gridsAt, meta, path); // the same refusals as readVdb()
    mCartesianGrids = contents.cartesian.size();
    for (size_t b = 0; b < contents.bcc.size(); ++b) {
        Volume v;
        v.name = contents.bcc[b].name();
        v.gridClass = contents.bcc[b].primary().getGridClass();
        v.isDouble = contents.bccDouble[b].has_value();
        v.transform = contents.bcc[b].primary().transform().copy();
        for (size_t i = 0; i < grids.size(); ++i) {
            const Role role = roleOf(*grids[i], path, gridsAt[i]);
            if (!role.bcc || role.volume != v.name) continue;
            const int l = role.lattice == Lattice::Primary ? 0 : 1;
            v.gridIndex[l] = i;
            v.bounds[l] = trees[i].bounds;
            v.leafColumns[l] = trees[i].leafColumns;
            v.nodes[l] = trees[i].nodes;
            v.wholeBytes += trees[i].heapBytes;
            if (v.isDouble) v.wholeBytes += treeBytes<openvdb::FloatTree>(trees[i].nodes);
        }
        mVolumes.push_back(std::move(v));
    }
}

const VdbSlabReader::Volume& VdbSlabReader::volume(const std::string& name) const
{
    for (const Volume& v : mVolumes) {
        if ((name.empty() && mVolumes.size() == 1) || v.name == name) return v;
    }
    std::ostringstream os;
    os << "VDB file '" << mPath << "' ";
    if (mVolumes.empty()) {
        os << "holds no BCC volume";
    } else {
        os << (name.empty() ? "holds " + std::to_string(mVolumes.size()) + " BCC volumes; name one:"
                            : "holds no BCC volume '" + name + "'; it holds");
        for (size_t i = 0; i < mVolumes.size(); ++i) os << (i ? ", '" : " '") << mVolumes[i].name << "'";
    }
    OPENVDB_THROW(openvdb::ValueError, os.str());
}

openvdb::CoordBBox VdbSlabReader::slabBox(int xmin, int xmax)
{
    // Whole lower nodes, and every y and z bccvdb reads.
    const int unit = 128, all = 1 << 30;
    const int lo = int(std::int64_t(std::floor(double(xmin) / unit)) * unit);
    const int hi = int(std::int64_t(std::floor(double(xmax) / unit) + 1) * unit - 1);
    return openvdb::CoordBBox(openvdb::Coord(lo, -all, -all), openvdb::Coord(hi, all, all));
}

std::uint64_t VdbSlabReader::slabBytes(const Volume& v, int xmin, int xmax) const
{
    const openvdb::CoordBBox box = slabBox(xmin, xmax);
    std::uint64_t bytes = 0;
    for (int l = 0; l < 2; ++l) {
        const TreeNodeCounts& n = v.nodes[l];
        const std::uint64_t kept = leavesInColumns(v, l, box.min().x(), box.max().x());
        // Every node as OpenVDB's readTopology makes it (a leaf without its values), then the
        // values of the leaves in the box, and their float copy for a double volume.
        const std::uint64_t values = v.isDouble ? TreeNodeBytes<openvdb::DoubleTree>::leaf - sizeof(openvdb::DoubleTree::LeafNodeType)
                                                : TreeNodeBytes<openvdb::FloatTree>::leaf - sizeof(openvdb::FloatTree::LeafNodeType);
        const std::uint64_t node = v.isDouble ? sizeof(openvdb::DoubleTree::LeafNodeType) + kMallocOverheadBytes
                                              : sizeof(openvdb::FloatTree::LeafNodeType) + kMallocOverheadBytes;
        bytes = saturatingAdd(bytes, v.isDouble ? treeBytes<openvdb::DoubleTree>({0, n.lowers, n.uppers})
                                                : treeBytes<openvdb::FloatTree>({0, n.lowers, n.uppers}));
        bytes = saturatingAdd(bytes, saturatingAdd(saturatingMul(n.leaves, node), saturatingMul(kept, values)));
        if (v.isDouble) bytes = saturatingAdd(bytes, saturatingMul(kept, TreeNodeBytes<openvdb::FloatTree>::leaf));
    }
    return bytes;
}

BccFloatGrid VdbSlabReader::readSlab(const Volume& v, int xmin, int xmax) const
{
    // Another file under the name, or this one written since (size, times, inode): the check
    // no longer holds for it.
    if (!isTheCheckedFile(fileIdentity(mPath))) readFailed(mPath, "it has changed since it was checked");
    std::ostringstream what;
    what << "reading x " << xmin << " to " << xmax << " of BCC volume '" << v.name << "' from '" << mPath << "'";
    checkAllocation(slabBytes(v, xmin, xmax), what.str());
    const openvdb::CoordBBox box = slabBox(xmin, xmax);
    openvdb::GridPtrVec grids;
    std::vector<std::streamoff> gridsAt;
    openvdb::MetaMap meta;
    readingVdbFile(mPath, [&] {
        std::ifstream file(mPath, std::ios::in | std::ios::binary);
        if (!file) readFailed(mPath, "cannot open it");
        // Still the file checked once it is open (a rename between the two looks would show).
        file.seekg(0, std::ios::end);
        const std::streamoff bytes = file.tellg();
        if (bytes < 0 || std::uint64_t(bytes) != mIdentity.size || !isTheCheckedFile(fileIdentity(mPath))) {
            readFailed(mPath, "it has changed since it was checked");
        }
        file.seekg(0);
        file.exceptions(std::ios::failbit | std::ios::badbit);
        size_t index = 0;
        ArchiveReader().readFrom(file, mPath, grids, gridsAt, meta, [&](const openvdb::io::GridDescriptor&) {
            const size_t i = index++;
            return i == v.gridIndex[0] || i == v.gridIndex[1] ? std::optional<openvdb::CoordBBox>(box)
                                                              : std::optional<openvdb::CoordBBox>();
        });
    });
    VdbContents contents = pairGrids(grids, gridsAt, meta, mPath);
    return std::move(const_cast<BccFloatGrid&>(contents.bccVolume(v.name)));
}

} // namespace bccvdb

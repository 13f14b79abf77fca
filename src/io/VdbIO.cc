// VdbIO.cc: .vdb files: pairing BCC grids on read, tagging them on write, atomic output.
#include <bccvdb/io/VdbIO.h>

#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/core/TreeMemory.h>
#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/io/BccVdbLeafWriter.h>
#include <bccvdb/io/VdbSlabReader.h>

#include "PosixFile.h"
#include "VdbFileCheck.h"

#include <openvdb/io/Archive.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/io.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <algorithm>
#include <optional>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <fstream>
#include <functional>
#include <ios>
#include <map>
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

/// @brief Write a .vdb file through @a write (an archive onto a stream we own) under a temporary
/// name beside @a path, and put it in place (AtomicFile.h): a stream that fails says so in one
/// IoError, as does any other OpenVDB exception; @a progress is finished before the file is in
/// place (the last chance to stop).
void writeArchiveAtomically(const std::string& path, const std::vector<std::string>& inputs, Progress& progress,
    const std::function<void(std::ostream&)>& write)
{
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
        write(os);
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

    writeArchiveAtomically(path, inputs, progress,
        [&](std::ostream& os) { ArchiveWriter().writeTo(os, grids, metadata); });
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
constexpr std::uint32_t kSerialVersion = 2;

void putTransform(SerialWriter& w, const openvdb::math::Transform& transform)
{
    std::ostringstream t;
    transform.write(t);
    w.text(t.str());
}

openvdb::math::Transform::ConstPtr getTransform(SerialReader& r)
{
    std::istringstream t(r.text());
    openvdb::io::setCurrentVersion(t); // the map as this OpenVDB writes it
    auto transform = std::make_shared<openvdb::math::Transform>();
    transform->read(t);
    if (!t) SerialReader::bad();
    return transform;
}

void putColumns(SerialWriter& w, const std::vector<std::pair<int, std::uint64_t>>& columns)
{
    w.put(std::uint64_t(columns.size()));
    for (const auto& c : columns) {
        w.put(std::int32_t(c.first));
        w.put(c.second);
    }
}

std::vector<std::pair<int, std::uint64_t>> getColumns(SerialReader& r, size_t most)
{
    const std::uint64_t n = r.get<std::uint64_t>();
    if (n > most) SerialReader::bad();
    std::vector<std::pair<int, std::uint64_t>> columns;
    for (std::uint64_t c = 0; c < n; ++c) {
        const int x = r.get<std::int32_t>();
        columns.emplace_back(x, r.get<std::uint64_t>());
    }
    return columns;
}

} // namespace

std::string VdbSlabReader::serialize() const
{
    SerialWriter w;
    w.put(kSerialTag);
    w.put(kSerialVersion);
    w.text(mPath);
    w.put(mIdentity);
    w.put(std::uint64_t(mCartesian.size()));
    for (const CartesianGrid& g : mCartesian) {
        w.text(g.name);
        w.put(std::int32_t(g.gridClass));
        w.text(g.valueType);
        putTransform(w, *g.transform);
        w.put(g.bounds);
        w.put(g.activeBox);
        putColumns(w, g.leafColumns);
        w.put(g.nodes);
        w.put(g.wholeBytes);
        w.put(std::uint64_t(g.gridIndex));
    }
    w.put(std::uint64_t(mVolumes.size()));
    for (const Volume& v : mVolumes) {
        w.text(v.name);
        w.put(std::int32_t(v.gridClass));
        w.put(std::uint8_t(v.isDouble));
        putTransform(w, *v.transform);
        for (int l = 0; l < 2; ++l) {
            w.put(v.bounds[l]);
            putColumns(w, v.leafColumns[l]);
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
    const std::uint64_t grids = r.get<std::uint64_t>();
    if (grids > bytes.size()) SerialReader::bad();
    for (std::uint64_t i = 0; i < grids; ++i) {
        CartesianGrid g;
        g.name = r.text();
        g.gridClass = openvdb::GridClass(r.get<std::int32_t>());
        g.valueType = r.text();
        g.transform = getTransform(r);
        g.bounds = r.get<openvdb::CoordBBox>();
        g.activeBox = r.get<openvdb::CoordBBox>();
        g.leafColumns = getColumns(r, bytes.size());
        g.nodes = r.get<TreeNodeCounts>();
        g.wholeBytes = r.get<std::uint64_t>();
        g.gridIndex = size_t(r.get<std::uint64_t>());
        out.mCartesian.push_back(std::move(g));
    }
    const std::uint64_t volumes = r.get<std::uint64_t>();
    if (volumes > bytes.size()) SerialReader::bad();
    for (std::uint64_t i = 0; i < volumes; ++i) {
        Volume v;
        v.name = r.text();
        v.gridClass = openvdb::GridClass(r.get<std::int32_t>());
        v.isDouble = r.get<std::uint8_t>() != 0;
        v.transform = getTransform(r);
        for (int l = 0; l < 2; ++l) {
            v.bounds[l] = r.get<openvdb::CoordBBox>();
            v.leafColumns[l] = getColumns(r, bytes.size());
            v.nodes[l] = r.get<TreeNodeCounts>();
            v.gridIndex[l] = size_t(r.get<std::uint64_t>());
        }
        v.wholeBytes = r.get<std::uint64_t>();
        out.mVolumes.push_back(std::move(v));
    }
    if (r.is.peek() != std::char_traits<char>::eof()) SerialReader::bad();
    return out;
}

namespace {

/// Leaves in the columns of leaves (origin x >> 3, leaves) that x in [xmin, xmax] meets.
std::uint64_t leavesInColumnRange(const std::vector<std::pair<int, std::uint64_t>>& columns, int xmin, int xmax)
{
    std::uint64_t n = 0;
    for (const auto& c : columns) n += (c.first >= (xmin >> 3) && c.first <= (xmax >> 3)) ? c.second : 0;
    return n;
}

} // namespace

std::uint64_t VdbSlabReader::leavesInColumns(const Volume& v, int lattice, int xmin, int xmax)
{
    return leavesInColumnRange(v.leafColumns[lattice], xmin, xmax);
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
    for (size_t i = 0; i < grids.size(); ++i) {
        if (!grids[i] || roleOf(*grids[i], path, gridsAt[i]).bcc) continue;
        CartesianGrid g;
        g.name = grids[i]->getName();
        g.gridClass = grids[i]->getGridClass();
        g.valueType = grids[i]->valueType();
        g.transform = grids[i]->transform().copy();
        g.bounds = trees[i].bounds;
        g.activeBox = trees[i].activeBounds;
        g.leafColumns = trees[i].leafColumns;
        g.nodes = trees[i].nodes;
        g.wholeBytes = trees[i].heapBytes;
        g.gridIndex = i;
        mCartesian.push_back(std::move(g));
    }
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

namespace {

/// The item called @a name, or with an empty name the only one; else a ValueError that lists
/// them ("VDB file 'f' holds no KIND 'x'; it holds 'a', 'b'").
template <typename T>
const T& namedOrOnly(const std::vector<T>& items, const std::string& name, const std::string& path, const std::string& kind)
{
    for (const T& item : items) {
        if ((name.empty() && items.size() == 1) || item.name == name) return item;
    }
    std::ostringstream os;
    os << "VDB file '" << path << "' ";
    if (items.empty()) {
        os << "holds no " << kind;
    } else {
        os << (name.empty() ? "holds " + std::to_string(items.size()) + " " + kind + "s; name one:"
                            : "holds no " + kind + " '" + name + "'; it holds");
        for (size_t i = 0; i < items.size(); ++i) os << (i ? ", '" : " '") << items[i].name << "'";
    }
    OPENVDB_THROW(openvdb::ValueError, os.str());
}

} // namespace

const VdbSlabReader::Volume& VdbSlabReader::volume(const std::string& name) const
{
    return namedOrOnly(mVolumes, name, mPath, "BCC volume");
}

openvdb::CoordBBox VdbSlabReader::slabBox(int xmin, int xmax)
{
    // Whole lower nodes, and every y and z bccvdb reads.
    const int unit = 128, all = 1 << 30;
    const int lo = int(std::int64_t(std::floor(double(xmin) / unit)) * unit);
    const int hi = int(std::int64_t(std::floor(double(xmax) / unit) + 1) * unit - 1);
    return openvdb::CoordBBox(openvdb::Coord(lo, -all, -all), openvdb::Coord(hi, all, all));
}

namespace {

/// The heap of a clipped read of one tree (VdbSlabReader::slabBytes()): every node as OpenVDB's
/// readTopology makes it (a leaf without its values), then the values of the leaves in the box
/// (@a leavesInBox), and with @a floatCopy their float copy.
template <typename TreeT>
std::uint64_t clippedTreeBytes(const TreeNodeCounts& n, std::uint64_t leavesInBox, bool floatCopy)
{
    using LeafT = typename TreeT::LeafNodeType;
    const std::uint64_t values = TreeNodeBytes<TreeT>::leaf - sizeof(LeafT);
    const std::uint64_t node = sizeof(LeafT) + kMallocOverheadBytes;
    std::uint64_t bytes = treeBytes<TreeT>({0, n.lowers, n.uppers});
    bytes = saturatingAdd(bytes, saturatingAdd(saturatingMul(n.leaves, node), saturatingMul(leavesInBox, values)));
    if (floatCopy) bytes = saturatingAdd(bytes, saturatingMul(leavesInBox, TreeNodeBytes<openvdb::FloatTree>::leaf));
    return bytes;
}

} // namespace

std::uint64_t VdbSlabReader::slabBytes(const Volume& v, int xmin, int xmax) const
{
    const openvdb::CoordBBox box = slabBox(xmin, xmax);
    std::uint64_t bytes = 0;
    for (int l = 0; l < 2; ++l) {
        const std::uint64_t kept = leavesInColumns(v, l, box.min().x(), box.max().x());
        bytes = saturatingAdd(bytes, v.isDouble ? clippedTreeBytes<openvdb::DoubleTree>(v.nodes[l], kept, true)
                                                : clippedTreeBytes<openvdb::FloatTree>(v.nodes[l], kept, false));
    }
    return bytes;
}

std::uint64_t VdbSlabReader::slabBytes(const CartesianGrid& g, int xmin, int xmax) const
{
    const openvdb::CoordBBox box = slabBox(xmin, xmax);
    const std::uint64_t kept = leavesInColumnRange(g.leafColumns, box.min().x(), box.max().x());
    if (g.valueType == "double") return clippedTreeBytes<openvdb::DoubleTree>(g.nodes, kept, false);
    if (g.valueType == "float") return clippedTreeBytes<openvdb::FloatTree>(g.nodes, kept, false);
    // Integers (as 8-byte values, the larger kind) and their float copy.
    return clippedTreeBytes<openvdb::Int64Tree>(g.nodes, kept, true);
}

const VdbSlabReader::CartesianGrid& VdbSlabReader::cartesian(const std::string& name) const
{
    return namedOrOnly(mCartesian, name, mPath, "Cartesian grid");
}

openvdb::GridPtrVec VdbSlabReader::readClipped(const std::vector<size_t>& gridIndices, int xmin, int xmax,
    std::uint64_t bytes, const std::string& what, openvdb::MetaMap& meta, std::vector<std::streamoff>& gridsAt) const
{
    // Another file under the name, or this one written since (size, times, inode): the check
    // no longer holds for it.
    if (!isTheCheckedFile(fileIdentity(mPath))) readFailed(mPath, "it has changed since it was checked");
    std::ostringstream text;
    text << "reading x " << xmin << " to " << xmax << " of " << what << " from '" << mPath << "'";
    checkAllocation(bytes, text.str());
    const openvdb::CoordBBox box = slabBox(xmin, xmax);
    openvdb::GridPtrVec grids;
    readingVdbFile(mPath, [&] {
        std::ifstream file(mPath, std::ios::in | std::ios::binary);
        if (!file) readFailed(mPath, "cannot open it");
        // Still the file checked once it is open (a rename between the two looks would show).
        file.seekg(0, std::ios::end);
        const std::streamoff size = file.tellg();
        if (size < 0 || std::uint64_t(size) != mIdentity.size || !isTheCheckedFile(fileIdentity(mPath))) {
            readFailed(mPath, "it has changed since it was checked");
        }
        file.seekg(0);
        file.exceptions(std::ios::failbit | std::ios::badbit);
        size_t index = 0;
        ArchiveReader().readFrom(file, mPath, grids, gridsAt, meta, [&](const openvdb::io::GridDescriptor&) {
            const size_t i = index++;
            return std::find(gridIndices.begin(), gridIndices.end(), i) != gridIndices.end()
                       ? std::optional<openvdb::CoordBBox>(box)
                       : std::optional<openvdb::CoordBBox>();
        });
    });
    return grids;
}

BccFloatGrid VdbSlabReader::readSlab(const Volume& v, int xmin, int xmax) const
{
    openvdb::MetaMap meta;
    std::vector<std::streamoff> gridsAt;
    const openvdb::GridPtrVec grids = readClipped({v.gridIndex[0], v.gridIndex[1]}, xmin, xmax,
        slabBytes(v, xmin, xmax), "BCC volume '" + v.name + "'", meta, gridsAt);
    VdbContents contents = pairGrids(grids, gridsAt, meta, mPath);
    return std::move(const_cast<BccFloatGrid&>(contents.bccVolume(v.name)));
}

openvdb::GridBase::Ptr VdbSlabReader::readSlab(const CartesianGrid& g, int xmin, int xmax) const
{
    openvdb::MetaMap meta;
    std::vector<std::streamoff> gridsAt;
    const openvdb::GridPtrVec grids = readClipped({g.gridIndex}, xmin, xmax, slabBytes(g, xmin, xmax),
        "Cartesian grid '" + g.name + "'", meta, gridsAt);
    if (g.gridIndex >= grids.size() || !grids[g.gridIndex]) readFailed(mPath, "grid '" + g.name + "' is not where the check found it");
    return grids[g.gridIndex];
}

} // namespace bccvdb

// ---------------------------------------------------------------------------------------------
// BccVdbLeafWriter (BccVdbLeafWriter.h)

namespace bccvdb {

namespace {

/// @brief Archive::write() and Archive::writeGrid() of OpenVDB 10 for grids whose leaves' values
/// are not in their trees: the same header, descriptors, offsets, compression flags, metadata
/// and topology, and the values' bytes from @a buffers.
class SpooledArchive : public openvdb::io::Archive
{
public:
    /// The flags writeGrid() compresses @a grid's values with (Archive::setGridCompression).
    std::uint32_t gridCompression(const openvdb::GridBase& grid) const
    {
        std::ostringstream scratch;
        setGridCompression(scratch, grid);
        return openvdb::io::getDataCompression(scratch);
    }
    std::uint32_t archiveCompression() const { return compression(); }

    /// @param grids      to write (their trees' topology)
    /// @param metaGrids  per grid, a shallow copy holding the metadata to write (statistics and
    ///                   delayed-load metadata included, as writeGrid() would add them)
    /// @param buffers    writes grid @a i's leaves' values, in the order of its tree's leaves
    void writeTo(std::ostream& os, const openvdb::GridCPtrVec& grids, const openvdb::GridCPtrVec& metaGrids,
        const openvdb::MetaMap& fileMeta, const std::function<void(std::ostream&, size_t)>& buffers) const
    {
        namespace io = openvdb::io;
        io::StreamMetadata::Ptr fileStream = io::getStreamMetadataPtr(os);
        if (!fileStream) {
            fileStream.reset(new io::StreamMetadata);
            io::setStreamMetadataPtr(os, fileStream, /*transfer=*/false);
        }
        io::setDataCompression(os, compression());
        io::setWriteGridStatsMetadata(os, isGridStatsMetadataEnabled());
        writeHeader(os, /*seekable=*/true);
        fileMeta.writeMeta(os);
        const std::int32_t count = std::int32_t(grids.size());
        os.write(reinterpret_cast<const char*>(&count), sizeof(count));
        for (size_t i = 0; i < grids.size(); ++i) {
            const openvdb::GridBase& grid = *grids[i];
            // Per grid, a copy of the file's stream metadata (as writeGrid()).
            io::StreamMetadata::Ptr gridStream(new io::StreamMetadata(*fileStream));
            gridStream->setHalfFloat(grid.saveFloatAsHalf());
            gridStream->gridMetadata() = static_cast<const openvdb::MetaMap&>(grid);
            io::setStreamMetadataPtr(os, gridStream, /*transfer=*/false);
            // Names are unique here (name.primary, name.secondary): no suffix to add.
            io::GridDescriptor gd(grid.getName(), grid.type(), grid.saveFloatAsHalf());
            gd.writeHeader(os);
            const std::int64_t offsetPos = std::int64_t(os.tellp());
            gd.writeStreamPos(os);
            gd.setGridPos(os.tellp());
            setGridCompression(os, grid);
            metaGrids[i]->writeMeta(os);
            grid.writeTransform(os);
            grid.writeTopology(os);
            gd.setBlockPos(os.tellp());
            buffers(os, i);
            gd.setEndPos(os.tellp());
            os.seekp(offsetPos, std::ios_base::beg);
            gd.writeStreamPos(os);
            gd.seekToEnd(os);
            io::setStreamMetadataPtr(os, fileStream, /*transfer=*/false);
            io::setDataCompression(os, compression());
        }
    }
};

/// @brief OpenVDB's SignedFloodFillOp (tools/SignedFloodFill.h, OpenVDB 10) above the leaves,
/// bottom-up: lower nodes, upper nodes, root. It reads each leaf's first and last values from
/// @a leafValue instead of the leaf, whose values are not in memory; a test compares the result
/// with tools::signedFloodFill() of the whole tree.
template <typename TreeT, typename LeafValueT> struct TileSignFill {
    using ValueT = typename TreeT::ValueType;
    using LeafT = typename TreeT::LeafNodeType;
    using RootT = typename TreeT::RootNodeType;
    using UpperT = typename RootT::ChildNodeType;
    using LowerT = typename UpperT::ChildNodeType;

    const LeafValueT& leafValue; // (leaf, last) -> the leaf's first or last value
    ValueT outside, inside;

    template <typename NodeT> ValueT end(const NodeT& node, bool last) const
    {
        if constexpr (std::is_same_v<NodeT, LeafT>) {
            return leafValue(node, last);
        } else {
            const openvdb::Index i = last ? NodeT::NUM_VALUES - 1 : 0;
            if (node.isChildMaskOn(i)) return end(*node.getTable()[i].getChild(), last);
            return node.getTable()[i].getValue();
        }
    }

    template <typename NodeT> void fill(NodeT& node) const
    {
        const typename NodeT::NodeMaskType& childMask = node.getChildMask();
        auto* table = const_cast<typename NodeT::UnionType*>(node.getTable());
        const openvdb::Index first = childMask.findFirstOn();
        if (first < NodeT::NUM_VALUES) {
            bool xInside = end(*table[first].getChild(), false) < 0, yInside = xInside, zInside = xInside;
            for (openvdb::Index x = 0; x != (1 << NodeT::LOG2DIM); ++x) {
                const openvdb::Index x00 = x << (2 * NodeT::LOG2DIM);
                if (childMask.isOn(x00)) xInside = end(*table[x00].getChild(), true) < 0;
                yInside = xInside;
                for (openvdb::Index y = 0; y != (1 << NodeT::LOG2DIM); ++y) {
                    const openvdb::Index xy0 = x00 + (y << NodeT::LOG2DIM);
                    if (childMask.isOn(xy0)) yInside = end(*table[xy0].getChild(), true) < 0;
                    zInside = yInside;
                    for (openvdb::Index z = 0; z != (1 << NodeT::LOG2DIM); ++z) {
                        const openvdb::Index xyz = xy0 + z;
                        if (childMask.isOn(xyz)) {
                            zInside = end(*table[xyz].getChild(), true) < 0;
                        } else {
                            table[xyz].setValue(zInside ? inside : outside);
                        }
                    }
                }
            }
        } else {
            const ValueT v = table[0].getValue() < 0 ? inside : outside;
            for (openvdb::Index i = 0; i < NodeT::NUM_VALUES; ++i) table[i].setValue(v);
        }
    }

    void operator()(TreeT& tree) const
    {
        std::vector<LowerT*> lowers;
        tree.getNodes(lowers);
        for (LowerT* n : lowers) fill(*n);
        std::vector<UpperT*> uppers;
        tree.getNodes(uppers);
        for (UpperT* n : uppers) fill(*n);
        RootT& root = tree.root();
        std::map<openvdb::Coord, const UpperT*> children;
        for (auto it = root.cbeginChildOn(); it; ++it) children.emplace(it.getCoord(), &*it);
        const int dim = int(UpperT::DIM);
        if (!children.empty()) {
            // Tiles inside between two children on one z-scanline, as the op's root step.
            for (auto a = children.begin(), b = std::next(a); b != children.end(); ++a, ++b) {
                const openvdb::Coord d = b->first - a->first;
                if (d[0] != 0 || d[1] != 0 || d[2] == dim) continue;
                if (!(end(*a->second, true) < 0) || !(end(*b->second, false) < 0)) continue;
                for (openvdb::Coord c = a->first + openvdb::Coord(0, 0, dim); c[2] != b->first[2]; c[2] += dim) {
                    root.addTile(c, inside, false);
                }
            }
            root.setBackground(outside, /*updateChildNodes=*/false);
        }
    }
};

/// The file descriptor of a spool read back, closed on every path.
struct SpoolReader {
    int fd = -1;
    std::string path;
    explicit SpoolReader(const std::string& p) : fd(::open(p.c_str(), O_RDONLY | O_CLOEXEC)), path(p)
    {
        if (fd < 0) OPENVDB_THROW(openvdb::IoError, "cannot read back the spool '" << p << "': " << errorText(errno));
    }
    ~SpoolReader() { ::close(fd); }
    void read(std::uint64_t offset, std::uint32_t bytes, std::string& out) const
    {
        out.resize(bytes);
        size_t done = 0;
        while (done < bytes) {
            const ssize_t n = ::pread(fd, out.data() + done, bytes - done, off_t(offset + done));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                OPENVDB_THROW(openvdb::IoError,
                    "cannot read back the spool '" << path << "': " << (n < 0 ? errorText(errno) : "it is short"));
            }
            done += size_t(n);
        }
    }
};

} // namespace

template <typename TreeT> struct BccVdbLeafWriter<TreeT>::Impl {
    using MaskT = typename LeafT::NodeMaskType;
    /// Leaves added between two checks of the topology's memory.
    static constexpr std::uint64_t kCheckedLeaves = 4096;
    /// One leaf in the spool: where its bytes are, and what the file's metadata and the tiles'
    /// fill need of its values.
    struct Record {
        openvdb::Coord origin;
        std::uint64_t offset = 0;
        std::uint32_t bytes = 0;
        std::int8_t maskMetadata = 0;
        std::int64_t compressedBytes = 0;
        ValueT first{}, last{};
        bool operator<(const Record& o) const { return origin < o.origin; }
    };

    std::string path;
    std::vector<std::string> inputs;
    std::optional<BccGrid<TreeT>> volume;
    bool fill = false;
    ValueT outside{}, inside{};
    SpooledArchive archive;
    std::uint32_t gridCompression[2] = {0, 0};
    std::vector<Record> records[2];
    std::unique_ptr<AtomicFile> spool;
    std::uint64_t spoolBytes = 0;
    std::ostringstream buffer;

    const Record& record(int l, const openvdb::Coord& origin) const
    {
        const std::vector<Record>& r = records[l];
        Record key;
        key.origin = origin;
        const auto it = std::lower_bound(r.begin(), r.end(), key);
        if (it == r.end() || it->origin != origin) {
            OPENVDB_THROW(openvdb::ValueError, "BccVdbLeafWriter: a leaf of the tree has no spool record");
        }
        return *it;
    }
};

template <typename TreeT>
BccVdbLeafWriter<TreeT>::BccVdbLeafWriter(const std::string& path, const BccGrid<TreeT>& description,
    bool signedFloodFill, const std::vector<std::string>& inputs)
    : mImpl(new Impl)
{
    openvdb::initialize();
    Impl& m = *mImpl;
    m.path = path;
    m.inputs = inputs;
    for (Lattice l : {Lattice::Primary, Lattice::Secondary}) {
        if (description.grid(l).tree().leafCount() != 0) {
            OPENVDB_THROW(openvdb::ValueError, "BccVdbLeafWriter: the description of '" << description.name()
                                                                                      << "' already has leaves");
        }
    }
    m.volume.emplace(description.primary().deepCopy(), description.secondary().deepCopy());
    m.volume->setName(description.name());
    m.fill = signedFloodFill;
    m.outside = ValueT(openvdb::math::Abs(description.primary().background()));
    m.inside = ValueT(openvdb::math::negative(m.outside));
    for (int l = 0; l < 2; ++l) m.gridCompression[l] = m.archive.gridCompression(m.volume->grid(Lattice(l)));
    // Both files are refused here, before any work, if they cannot be made (or the target is an
    // input); the spool is never committed, so its temporary goes when the writer does.
    AtomicFile::checkNotAnInput(path, inputs);
    m.spool.reset(new AtomicFile(path + ".leaves", inputs));
}

template <typename TreeT> BccVdbLeafWriter<TreeT>::~BccVdbLeafWriter() = default;

template <typename TreeT> std::uint64_t BccVdbLeafWriter<TreeT>::leaves() const
{
    return mImpl->records[0].size() + mImpl->records[1].size();
}

template <typename TreeT> std::uint64_t BccVdbLeafWriter<TreeT>::heldBytes() const
{
    std::uint64_t bytes = 0;
    for (int l = 0; l < 2; ++l) {
        bytes += mImpl->volume->grid(Lattice(l)).tree().memUsage();
        bytes += mImpl->records[l].capacity() * sizeof(typename Impl::Record);
    }
    return bytes;
}

template <typename TreeT> std::uint64_t BccVdbLeafWriter<TreeT>::spoolBytes() const { return mImpl->spoolBytes; }

template <typename TreeT> void BccVdbLeafWriter<TreeT>::add(Lattice l, std::unique_ptr<LeafT> leaf)
{
    namespace io = openvdb::io;
    using MaskT = typename Impl::MaskT;
    Impl& m = *mImpl;
    if (!leaf) OPENVDB_THROW(openvdb::ValueError, "BccVdbLeafWriter: a null leaf");
    TreeT& tree = m.volume->grid(l).tree();
    if (tree.probeConstLeaf(leaf->origin())) {
        OPENVDB_THROW(openvdb::ValueError, "BccVdbLeafWriter: the leaf at " << leaf->origin() << " of the "
                                                                        << latticeName(l) << " lattice came twice");
    }
    if (m.fill) openvdb::tools::SignedFloodFillOp<TreeT>(m.outside, m.inside)(*leaf);
    // The background the file will have: after a fill, the outside value (|background|), which
    // the fill makes the root's, and against which the leaf's inactive values are coded.
    const ValueT background = m.fill ? m.outside : tree.background();
    const bool toHalf = m.volume->grid(l).saveFloatAsHalf();
    typename Impl::Record r;
    r.origin = leaf->origin();
    r.first = leaf->getFirstValue();
    r.last = leaf->getLastValue();
    // What Archive::writeGrid() records for delayed loading (populateDelayedLoadMetadata), with
    // the archive's flags as it uses them.
    const ValueT* values = leaf->buffer().data();
    const io::MaskCompress<ValueT, MaskT> mask(leaf->valueMask(), MaskT(), values, background);
    r.maskMetadata = std::int8_t(mask.metadata);
    const std::uint32_t c = m.archive.archiveCompression();
    if (c & (io::COMPRESS_BLOSC | io::COMPRESS_ZIP)) {
        r.compressedBytes = std::int64_t(io::writeCompressedValuesSize(
                                values, LeafT::SIZE, leaf->valueMask(), mask.metadata, toHalf, c)) + 8;
    }
    // The bytes LeafNode::writeBuffers() writes in the file, with the grid's flags and background.
    m.buffer.str(std::string());
    m.buffer.clear();
    io::setDataCompression(m.buffer, m.gridCompression[l == Lattice::Primary ? 0 : 1]);
    io::setGridBackgroundValuePtr(m.buffer, &background);
    leaf->writeBuffers(m.buffer, toHalf);
    const std::string bytes = m.buffer.str();
    m.spool->write(bytes);
    r.offset = m.spoolBytes;
    r.bytes = std::uint32_t(bytes.size());
    m.spoolBytes += bytes.size();
    // The tree keeps the leaf without its values.
    typename LeafT::Buffer none(openvdb::PartialCreate(), background);
    leaf->swap(none);
    // What the topology and records grow by is checked as it grows (MemoryBudget.h): the records
    // when their array doubles, the leaves every kCheckedLeaves.
    std::vector<typename Impl::Record>& records = m.records[l == Lattice::Primary ? 0 : 1];
    if (records.size() == records.capacity()) {
        checkAllocation(std::max<std::uint64_t>(records.capacity(), 1024) * 2 * sizeof(r),
            "the leaf records of '" + m.path + "'");
    }
    if (leaves() % Impl::kCheckedLeaves == 0) {
        checkAllocation(Impl::kCheckedLeaves * (sizeof(LeafT) + kMallocOverheadBytes),
            "the topology of '" + m.path + "' (" + std::to_string(leaves()) + " leaves so far)");
    }
    records.push_back(r);
    tree.addLeaf(leaf.release());
}

template <typename TreeT> void BccVdbLeafWriter<TreeT>::finish(Interrupter* interrupter)
{
    Impl& m = *mImpl;
    const std::string what = "writing " + m.path;
    Progress progress(interrupter, what.c_str());
    progress.beginStage(0.0, 1.0, leaves() + 1);
    for (int l = 0; l < 2; ++l) std::sort(m.records[l].begin(), m.records[l].end());
    if (m.fill) {
        for (int l = 0; l < 2; ++l) {
            const auto leafValue = [&](const LeafT& leaf, bool last) {
                const typename Impl::Record& r = m.record(l, leaf.origin());
                return last ? r.last : r.first;
            };
            TileSignFill<TreeT, decltype(leafValue)>{leafValue, m.outside, m.inside}(m.volume->grid(Lattice(l)).tree());
        }
    }
    m.spool->flush();
    const SpoolReader spool(m.spool->tempPath());

    openvdb::GridCPtrVec grids, metaGrids;
    std::vector<std::string> names;
    addPair(*m.volume, m.path, names, grids);
    for (size_t i = 0; i < grids.size(); ++i) {
        // The metadata writeGrid() adds: delayed-load metadata (per leaf, in the tree's order)
        // and the statistics, with the memory the grid takes once its values are read.
        const int l = int(i);
        const TreeT& tree = m.volume->grid(Lattice(l)).tree();
        const openvdb::GridBase::Ptr meta = openvdb::ConstPtrCast<openvdb::GridBase>(grids[i]->copyGrid());
        openvdb::io::DelayedLoadMetadata delayed;
        const size_t n = size_t(tree.leafCount());
        if (n > 0) {
            delayed.resizeMask(n);
            const bool sized = m.archive.archiveCompression() & (openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ZIP);
            if (sized) delayed.resizeCompressedSize(n);
            size_t idx = 0;
            for (auto it = tree.cbeginLeaf(); it; ++it, ++idx) {
                const typename Impl::Record& r = m.record(l, it->origin());
                delayed.setMask(idx, r.maskMetadata);
                if (sized) delayed.setCompressedSize(idx, r.compressedBytes);
            }
        }
        meta->insertMeta(openvdb::GridBase::META_FILE_DELAYED_LOAD, delayed);
        const openvdb::CoordBBox bbox = grids[i]->evalActiveVoxelBoundingBox();
        meta->insertMeta(openvdb::GridBase::META_FILE_BBOX_MIN, openvdb::Vec3IMetadata(bbox.min().asVec3i()));
        meta->insertMeta(openvdb::GridBase::META_FILE_BBOX_MAX, openvdb::Vec3IMetadata(bbox.max().asVec3i()));
        meta->insertMeta(openvdb::GridBase::META_FILE_MEM_BYTES,
            openvdb::Int64Metadata(std::int64_t(grids[i]->memUsage() + n * LeafT::SIZE * sizeof(ValueT))));
        meta->insertMeta(openvdb::GridBase::META_FILE_VOXEL_COUNT,
            openvdb::Int64Metadata(std::int64_t(grids[i]->activeVoxelCount())));
        meta->insertMeta(openvdb::GridBase::META_FILE_COMPRESSION,
            openvdb::StringMetadata(openvdb::io::compressionToString(m.gridCompression[l])));
        metaGrids.push_back(meta);
    }

    std::string bytes;
    writeArchiveAtomically(m.path, m.inputs, progress, [&](std::ostream& os) {
        m.archive.writeTo(os, grids, metaGrids, openvdb::MetaMap(), [&](std::ostream& out, size_t i) {
            const int l = int(i);
            for (auto it = m.volume->grid(Lattice(l)).tree().cbeginLeaf(); it; ++it) {
                const typename Impl::Record& r = m.record(l, it->origin());
                spool.read(r.offset, r.bytes, bytes);
                out.write(bytes.data(), std::streamsize(bytes.size()));
                progress.advance();
            }
        });
    });
}

template class BccVdbLeafWriter<openvdb::FloatTree>;
template class BccVdbLeafWriter<openvdb::DoubleTree>;

} // namespace bccvdb

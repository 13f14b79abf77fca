// VdbFileCheck.cc: walks a .vdb file's header, metadata and grid descriptors with bounds checks.
#include "VdbFileCheck.h"

#include <openvdb/Metadata.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/points/StreamCompression.h>
#include <openvdb/version.h>

#include <algorithm>
#include <istream>
#include <limits>
#include <sstream>

namespace bccvdb {
namespace detail {

namespace {

// The layout is that which OpenVDB 10's readers expect: io::Archive::readHeader,
// MetaMap::readMeta, Metadata::read, io::DelayedLoadMetadata::readValue, io::GridDescriptor::read,
// io::Archive::readGridCompression, then the grid's metadata and math::Transform::read.
// Integers are stored in the byte order of the machine that wrote them, as OpenVDB reads them.

constexpr uint32_t kFileVersionWithLibraryVersion = 211;
constexpr uint32_t kFileVersionWithGridOffsetsFlag = 212;
constexpr size_t kUuidChars = 36; // 32 hex digits and 4 hyphens
constexpr size_t kOldUuidBytes = 16;
constexpr size_t kBloscHeaderBytes = 16;

/// Thrown inside the walk to stop at the first problem found.
struct LayoutProblem {
    std::string why;
};

template <typename... Parts> [[noreturn]] void refuse(const Parts&... parts)
{
    std::ostringstream os;
    (os << ... << parts);
    throw LayoutProblem{os.str()};
}

/// A name read from the file, fit for a one-line message: damaged bytes may be anything.
std::string printable(const std::string& s, size_t shown = 60)
{
    std::string out;
    for (size_t i = 0; i < s.size() && i < shown; ++i) {
        const auto c = static_cast<unsigned char>(s[i]);
        out += (c >= 0x20 && c < 0x7f) ? char(c) : '?';
    }
    if (s.size() > shown) out += "...";
    return out;
}

/// Reads the file's fields in order and never past its limit: the end of the file, or of the
/// part being read (a grid's leading part, a metadata value), which nested parts narrow.
class Cursor
{
public:
    struct Limit {
        uint64_t end;
        std::string what; // completes "the N bytes left ..."
    };

    Cursor(std::istream& is, uint64_t fileBytes)
        : mIs(is)
        , mFileBytes(fileBytes)
        , mLimit{fileBytes, "in the file"}
    {
    }

    uint64_t pos() const { return mPos; }
    uint64_t left() const { return mLimit.end - mPos; }
    uint64_t fileBytes() const { return mFileBytes; }
    std::string leftText() const
    {
        return "the " + std::to_string(left()) + " bytes left " + mLimit.what;
    }

    /// Reads up to @a end (at most the current limit) until restore(); returns the old limit.
    Limit narrow(uint64_t end, std::string what)
    {
        Limit old = mLimit;
        mLimit = Limit{std::min(end, mLimit.end), std::move(what)};
        return old;
    }
    void restore(Limit old) { mLimit = std::move(old); }

    /// Moves to byte @a p, which the caller has checked lies within the file.
    void seek(uint64_t p) { mPos = p; }

    void read(void* dst, uint64_t n, const std::string& where, const char* field)
    {
        if (n > left()) {
            refuse(
                where, ": the ", n, "-byte ", field, " at byte ", mPos, " runs past ", leftText());
        }
        if (mStreamPos != mPos) {
            mIs.clear();
            mIs.seekg(std::streamoff(mPos));
        }
        mIs.read(static_cast<char*>(dst), std::streamsize(n));
        if (!mIs || uint64_t(mIs.gcount()) != n) {
            mStreamPos = kUnknown;
            refuse(where, ": cannot read the ", field, " at byte ", mPos);
        }
        mPos += n;
        mStreamPos = mPos;
    }

    void skip(uint64_t n, const std::string& where, const char* field)
    {
        if (n > left()) {
            refuse(
                where, ": the ", n, "-byte ", field, " at byte ", mPos, " runs past ", leftText());
        }
        mPos += n;
    }

    template <typename T> T get(const std::string& where, const char* field)
    {
        T value{};
        read(&value, sizeof(T), where, field);
        return value;
    }

    /// A string as util::readString reads it: a uint32 length, then that many bytes, of which
    /// the first @a keep are returned (the rest are skipped, not read).
    std::string string(const std::string& where, const char* field, size_t keep)
    {
        const uint64_t at = mPos;
        const std::string lengthField = std::string(field) + " length";
        const uint32_t n = get<uint32_t>(where, lengthField.c_str());
        if (n > left()) {
            refuse(
                where, ": ", lengthField, " ", n, " (at byte ", at, ") is more than ", leftText());
        }
        std::string s(std::min<uint64_t>(n, keep), '\0');
        if (!s.empty()) read(&s[0], s.size(), where, field);
        skip(n - s.size(), where, field);
        return s;
    }

private:
    static constexpr uint64_t kUnknown = std::numeric_limits<uint64_t>::max();

    std::istream& mIs;
    const uint64_t mFileBytes;
    Limit mLimit;
    uint64_t mPos = 0;
    uint64_t mStreamPos = kUnknown; // where the stream is, to seek only when needed
};

struct Header {
    uint32_t fileVersion = 0;
    bool hasGridOffsets = true;
};

bool isHex(char c)
{
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}

Header checkHeader(Cursor& c)
{
    const std::string where = "header";
    const auto magic = c.get<int64_t>(where, "magic number");
    if (magic != int64_t(openvdb::OPENVDB_MAGIC)) {
        refuse("not a VDB file (its first 8 bytes are not the VDB magic number)");
    }
    Header h;
    h.fileVersion = c.get<uint32_t>(where, "file format version");
    if (h.fileVersion <= openvdb::OPENVDB_FILE_VERSION &&
        h.fileVersion < kFileVersionWithLibraryVersion) {
        // Versions before 211 stored major, minor and patch numbers apart.
        const auto minor = c.get<uint32_t>(where, "file format minor version");
        const auto patch = c.get<uint32_t>(where, "file format patch version");
        h.fileVersion = 100 * h.fileVersion + 10 * minor + patch;
    }
    if (h.fileVersion >= kFileVersionWithLibraryVersion) c.skip(8, where, "library version");
    if (h.fileVersion >= kFileVersionWithGridOffsetsFlag) {
        h.hasGridOffsets = c.get<char>(where, "grid offsets flag") != 0;
    }
    if (h.fileVersion >= openvdb::OPENVDB_FILE_VERSION_SELECTIVE_COMPRESSION &&
        h.fileVersion < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION) {
        c.skip(1, where, "compression flag");
    }
    if (h.fileVersion >= openvdb::OPENVDB_FILE_VERSION_BOOST_UUID) {
        // OpenVDB parses the text with boost's operator>>, which skips white space: anything but
        // the exact form would put its reading and ours out of step.
        const uint64_t at = c.pos();
        char uuid[kUuidChars];
        c.read(uuid, kUuidChars, where, "UUID");
        for (size_t i = 0; i < kUuidChars; ++i) {
            const bool hyphen = i == 8 || i == 13 || i == 18 || i == 23;
            if (hyphen ? uuid[i] != '-' : !isHex(uuid[i])) {
                refuse(where, ": the UUID at byte ", at, " is not 32 hex digits and 4 hyphens");
            }
        }
    } else {
        c.skip(kOldUuidBytes, where, "UUID");
    }
    return h;
}

/// One array of io::DelayedLoadMetadata: @a count elements of @a elementBytes, stored raw (size
/// field 0) or as one Blosc chunk; the compressed sizes may be absent (size field 0xffffffff).
void checkDelayedLoadArray(Cursor& c, const std::string& where, const char* field, uint32_t count,
    uint64_t elementBytes, bool mayBeAbsent)
{
    const uint64_t at = c.pos();
    const auto bytes = c.get<uint32_t>(where, "delayed-load array size");
    if (mayBeAbsent && bytes == std::numeric_limits<uint32_t>::max()) return;
    if (bytes == 0) {
        c.skip(count * elementBytes, where, field);
        return;
    }
    if (bytes > c.left()) {
        refuse(
            where, ": ", field, " size ", bytes, " (at byte ", at, ") is more than ", c.leftText());
    }
    // OpenVDB reserves the size that the chunk's header says it unpacks to before unpacking it.
    if (bytes < kBloscHeaderBytes) {
        refuse(where, ": the ", field, " at byte ", at, " is a ", bytes,
            "-byte Blosc chunk, shorter than a Blosc header");
    }
    unsigned char header[kBloscHeaderBytes];
    c.read(header, kBloscHeaderBytes, where, field);
    const uint64_t unpacked = uint64_t(header[4]) | uint64_t(header[5]) << 8 |
                              uint64_t(header[6]) << 16 | uint64_t(header[7]) << 24;
    // OpenVDB pads short arrays with zeros to BLOSC_PAD_BYTES before packing them.
    const uint64_t arrayBytes = count * elementBytes;
    const uint64_t padded = std::max<uint64_t>(arrayBytes, openvdb::compression::BLOSC_PAD_BYTES);
    if (unpacked < arrayBytes || unpacked > padded) {
        refuse(where, ": the ", field, " at byte ", at, " unpacks to ", unpacked,
            " bytes, not the ", arrayBytes, " of ", count, " leaves");
    }
    c.skip(bytes - kBloscHeaderBytes, where, field);
}

/// io::DelayedLoadMetadata (which io::File writes into every grid): a leaf count, then a mask
/// byte and a compressed size per leaf. OpenVDB sizes its arrays by the count alone.
void checkDelayedLoadValue(Cursor& c, const std::string& where, uint32_t size)
{
    if (size == 0) return;
    const Cursor::Limit outer = c.narrow(c.pos() + size, "in its value");
    const uint64_t at = c.pos();
    const auto count = c.get<uint32_t>(where, "leaf count");
    // Every leaf takes dozens of bytes of the file, so more leaves than bytes is damage.
    if (count > c.fileBytes()) {
        refuse(where, ": leaf count ", count, " (at byte ", at, ") is more than the file's ",
            c.fileBytes(), " bytes could hold");
    }
    using DelayedLoad = openvdb::io::DelayedLoadMetadata;
    checkDelayedLoadArray(c, where, "leaf mask", count, sizeof(DelayedLoad::MaskType), false);
    checkDelayedLoadArray(
        c, where, "compressed leaf sizes", count, sizeof(DelayedLoad::CompressedSizeType), true);
    c.restore(outer);
}

/// A metadata value of type @a type whose size field says @a size (checked to fit); reads past it.
void checkMetadataValue(Cursor& c, const std::string& where, const std::string& type, uint32_t size)
{
    const uint64_t end = c.pos() + size;
    if (type == openvdb::StringMetadata::staticTypeName()) {
        // Any bytes make a string.
    } else if (!openvdb::Metadata::isRegisteredType(type)) {
        // Read as raw bytes (UnknownMetadata) of the size given.
    } else if (type == openvdb::io::DelayedLoadMetadata::staticTypeName()) {
        checkDelayedLoadValue(c, where, size);
    } else {
        // OpenVDB reads a fixed-size value's own size, whatever the file says; a size that
        // differs would put the rest of its reading out of step with the file.
        const openvdb::Index32 expected = openvdb::Metadata::createMetadata(type)->size();
        if (size != expected) {
            refuse(where, ": value size ", size, " is not the ", expected, " bytes of a ",
                printable(type), " value");
        }
    }
    c.seek(end);
}

/// A MetaMap as MetaMap::readMeta reads it: a uint32 count, then per entry a name, a type name
/// and the value (a uint32 size, then the value's bytes).
void checkMetadata(Cursor& c, const std::string& where)
{
    // Longer type names are not registered ones; their bytes are skipped, not read.
    constexpr size_t kTypeNameKept = 1024;
    constexpr uint64_t kEntryMinBytes = 12; // the name length, type-name length and value size

    const uint64_t at = c.pos();
    const auto count = c.get<uint32_t>(where, "metadata count");
    if (count * kEntryMinBytes > c.left()) {
        refuse(where, ": metadata count ", count, " (at byte ", at, ") needs at least ",
            count * kEntryMinBytes, " bytes, more than ", c.leftText());
    }
    for (uint32_t i = 0; i < count; ++i) {
        const std::string entry = where + " entry " + std::to_string(i + 1);
        const std::string name = c.string(entry, "name", 61);
        const std::string named = entry + " ('" + printable(name) + "')";
        const std::string type = c.string(named, "type name", kTypeNameKept);
        const uint64_t sizeAt = c.pos();
        const auto size = c.get<uint32_t>(named, "value size");
        if (size > c.left()) {
            refuse(named, ": value size ", size, " (at byte ", sizeAt, ") is more than ",
                c.leftText());
        }
        checkMetadataValue(c, named, type, size);
    }
}

/// What a grid stores before its tree: compression flags, metadata, the transform's type name.
void checkGridStart(Cursor& c, const Header& h, const std::string& where)
{
    if (h.fileVersion >= openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION) {
        const uint64_t at = c.pos();
        const auto flags = c.get<uint32_t>(where, "compression flags");
        const uint32_t known = openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK |
                               openvdb::io::COMPRESS_BLOSC;
        if (flags & ~known) {
            std::ostringstream hex;
            hex << std::hex << flags;
            refuse(where, ": compression flags 0x", hex.str(), " (at byte ", at,
                ") have bits that OpenVDB does not know");
        }
    }
    checkMetadata(c, where + " metadata");
    // Before grid instancing, files stored the transform after the tree.
    if (h.fileVersion >= openvdb::OPENVDB_FILE_VERSION_GRID_INSTANCING) {
        c.string(where, "transform type name", 0);
    }
}

/// The grid count and each grid's descriptor, then the start of the grid it describes.
void checkGrids(Cursor& c, const Header& h)
{
    const bool instancing = h.fileVersion >= openvdb::OPENVDB_FILE_VERSION_GRID_INSTANCING;
    // A descriptor holds at least the lengths of its names and three 8-byte offsets.
    const uint64_t descriptorMinBytes = (instancing ? 12 : 8) + 24;

    const uint64_t at = c.pos();
    const auto count = c.get<int32_t>("file", "grid count");
    if (count < 0) refuse("grid count ", count, " (at byte ", at, ") is negative");
    if (uint64_t(count) * descriptorMinBytes > c.left()) {
        refuse("grid count ", count, " (at byte ", at, ") needs at least ",
            uint64_t(count) * descriptorMinBytes, " bytes, more than ", c.leftText());
    }
    for (int32_t i = 0; i < count; ++i) {
        std::string where = "grid " + std::to_string(i + 1) + " of " + std::to_string(count);
        const std::string name = c.string(where, "unique name", 61);
        where += " ('" + printable(openvdb::io::GridDescriptor::nameAsString(name)) + "')";
        c.string(where, "grid type", 0);
        const bool instance = instancing && !c.string(where, "instance parent name", 1).empty();
        const uint64_t offsetsAt = c.pos();
        const auto gridPos = c.get<int64_t>(where, "grid offset");
        const auto blockPos = c.get<int64_t>(where, "block offset");
        const auto endPos = c.get<int64_t>(where, "end offset");
        if (!h.hasGridOffsets) {
            // io::Stream writes no offsets (they read 0). Its grid follows the descriptor, but
            // where the grid ends, and so where the next descriptor starts, only a reader of
            // the grid's tree can tell: check the first grid's start and stop there.
            checkGridStart(c, h, where);
            return;
        }
        // OpenVDB's writer puts a grid right after its descriptor and the next descriptor at the
        // grid's end; io::Stream reads them in that order whatever the offsets say, so offsets
        // that say otherwise are damage.
        const uint64_t descriptorEnd = c.pos();
        if (gridPos != int64_t(descriptorEnd)) {
            refuse(where, ": grid offset ", gridPos, " (at byte ", offsetsAt, ") is not byte ",
                descriptorEnd, ", where its descriptor ends");
        }
        if (endPos < gridPos || uint64_t(endPos) > c.fileBytes()) {
            refuse(where, ": end offset ", endPos, " (at byte ", offsetsAt + 16,
                ") is not between its grid offset ", gridPos, " and the end of the file (byte ",
                c.fileBytes(), ")");
        }
        // An instance shares its parent's tree and stores none; OpenVDB leaves its block offset 0.
        const bool hasTree = !(instance && blockPos == 0);
        if (hasTree && (blockPos < gridPos || blockPos > endPos)) {
            refuse(where, ": block offset ", blockPos, " (at byte ", offsetsAt + 8,
                ") is not between its grid offset ", gridPos, " and its end offset ", endPos);
        }
        const uint64_t startEnd = uint64_t(hasTree ? blockPos : endPos);
        const Cursor::Limit file = c.narrow(
            startEnd, "before byte " + std::to_string(startEnd) +
                          (hasTree ? ", where its tree's values start" : ", where it ends"));
        checkGridStart(c, h, where);
        c.restore(file);
        c.seek(uint64_t(endPos));
    }
}

} // namespace

std::string vdbLayoutProblem(std::istream& is, std::uint64_t fileBytes)
{
    try {
        Cursor c(is, fileBytes);
        const Header h = checkHeader(c);
        checkMetadata(c, "file metadata");
        checkGrids(c, h);
    } catch (const LayoutProblem& p) {
        return p.why;
    }
    return {};
}

} // namespace detail
} // namespace bccvdb

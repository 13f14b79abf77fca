// RawIO.cc: raw volume files, read with every size and value checked, written atomically.
#include <bccvdb/io/RawIO.h>

#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/core/TreeMemory.h>

#include "PosixFile.h"

#include <openvdb/Exceptions.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace bccvdb {

namespace {

std::string lower(std::string s)
{
    std::transform(
        s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

std::string dimsText(const openvdb::Coord& d)
{
    std::ostringstream os;
    os << d.x() << "x" << d.y() << "x" << d.z();
    return os.str();
}

std::optional<RawType> rawTypeFromName(const std::string& name)
{
    const std::string n = lower(name);
    if (n == "uint8" || n == "u8") return RawType::UInt8;
    if (n == "uint16" || n == "u16") return RawType::UInt16;
    if (n == "float32" || n == "f32" || n == "float") return RawType::Float32;
    return std::nullopt;
}

// Three positive decimal integers separated by one of @a seps; nothing else.
std::optional<openvdb::Coord> dimsFromText(const std::string& text, const char* seps)
{
    int v[3];
    const char* p = text.data();
    const char* end = p + text.size();
    for (int i = 0; i < 3; ++i) {
        if (i > 0) {
            if (p == end || *p == '\0' || !std::strchr(seps, *p)) return std::nullopt;
            ++p;
        }
        if (p == end || !std::isdigit(static_cast<unsigned char>(*p))) return std::nullopt;
        const auto r = std::from_chars(p, end, v[i]);
        if (r.ec != std::errc()) return std::nullopt;
        p = r.ptr;
    }
    if (p != end) return std::nullopt;
    return openvdb::Coord(v[0], v[1], v[2]);
}

// Bytes a volume needs, or 0 if the count does not fit (callers have checked dims > 0).
std::uint64_t bytesNeeded(const openvdb::Coord& d, RawType type)
{
    const unsigned __int128 n = (unsigned __int128)d.x() * (unsigned __int128)d.y() *
                                (unsigned __int128)d.z() * rawTypeBytes(type);
    if (n > (unsigned __int128)(std::numeric_limits<std::ptrdiff_t>::max())) return 0;
    return std::uint64_t(n);
}

void checkFinite(const std::string& what, const float* v, size_t n, bool allowInf)
{
    size_t bad = 0, first = 0;
    for (size_t i = 0; i < n; ++i) {
        if (std::isnan(v[i]) || (!allowInf && std::isinf(v[i]))) {
            if (bad++ == 0) first = i;
        }
    }
    if (bad) {
        OPENVDB_THROW(openvdb::ValueError,
            what << ": " << bad << " value" << (bad > 1 ? "s are" : " is")
                 << (allowInf ? " NaN" : " NaN or infinite") << ", the first at index " << first
                 << " (value " << v[first] << ")");
    }
}

} // namespace

RawType parseRawType(const std::string& name)
{
    if (auto t = rawTypeFromName(name)) return *t;
    OPENVDB_THROW(openvdb::ValueError,
        "unknown raw sample type '" << name << "' (expected uint8, uint16 or float32)");
}

const char* rawTypeName(RawType type)
{
    switch (type) {
    case RawType::UInt8:
        return "uint8";
    case RawType::UInt16:
        return "uint16";
    case RawType::Float32:
        return "float32";
    }
    return "unknown";
}

size_t rawTypeBytes(RawType type)
{
    switch (type) {
    case RawType::UInt8:
        return 1;
    case RawType::UInt16:
        return 2;
    case RawType::Float32:
        return 4;
    }
    return 0;
}

openvdb::Coord parseRawDims(const std::string& text)
{
    const auto d = dimsFromText(text, ",xX");
    if (!d) {
        OPENVDB_THROW(openvdb::ValueError,
            "bad raw dimensions '" << text << "' (expected X,Y,Z: three positive integers)");
    }
    if (d->x() <= 0 || d->y() <= 0 || d->z() <= 0) {
        OPENVDB_THROW(openvdb::ValueError, "raw dimensions must be positive, got '" << text << "'");
    }
    return *d;
}

std::optional<RawFormat> rawFormatFromFileName(const std::string& path)
{
    const std::string name = std::filesystem::path(path).filename().string();
    std::optional<openvdb::Coord> dims;
    std::optional<RawType> type;
    size_t begin = 0;
    while (begin <= name.size()) {
        size_t end = name.find_first_of("_-.", begin);
        if (end == std::string::npos) end = name.size();
        const std::string part = name.substr(begin, end - begin);
        if (!dims) {
            if (auto d = dimsFromText(part, "xX"); d && d->x() > 0 && d->y() > 0 && d->z() > 0) {
                dims = d;
            }
        }
        if (!type) type = rawTypeFromName(part);
        begin = end + 1;
    }
    if (!dims || !type) return std::nullopt;
    return RawFormat{*dims, *type};
}

std::uint64_t estimateRawImportBytes(const openvdb::Coord& dims, RawType type, RawImport into)
{
    if (dims.x() <= 0 || dims.y() <= 0 || dims.z() <= 0) return 0;
    const std::uint64_t n = saturatingMul(saturatingMul(std::uint64_t(dims.x()), std::uint64_t(dims.y())), std::uint64_t(dims.z()));
    const std::uint64_t file = saturatingMul(n, rawTypeBytes(type));
    const std::uint64_t floats = saturatingMul(n, sizeof(float));
    if (into == RawImport::Array) return saturatingAdd(file, floats);
    std::uint64_t grids = 0;
    auto addGrid = [&](int planes) {
        if (planes <= 0) return;
        grids = saturatingAdd(grids, estimateDenseFloatGridBytes(openvdb::CoordBBox(
                                  openvdb::Coord(0), openvdb::Coord(dims.x() - 1, dims.y() - 1, planes - 1))));
    };
    if (into == RawImport::Bcc) {
        addGrid((dims.z() + 1) / 2);
        addGrid(dims.z() / 2);
    } else {
        addGrid(dims.z());
    }
    // Reading holds the file's bytes and the floats; building, the floats and the grids.
    return saturatingAdd(floats, std::max(file, grids));
}

namespace {

/// @brief readRawArray, refusing what would not fit in memory (see MemoryBudget.h) once the
/// file is known to be the right size and before anything is allocated: with a wrong size the
/// file is what is wrong, whatever memory the step would take.
std::vector<float> readSamples(
    const std::string& path, const openvdb::Coord& dims, RawType type, RawImport into)
{
    if (dims.x() <= 0 || dims.y() <= 0 || dims.z() <= 0) {
        OPENVDB_THROW(openvdb::ValueError,
            "raw file '" << path << "': dimensions must be positive, got " << dimsText(dims));
    }
    const std::uint64_t expected = bytesNeeded(dims, type);
    if (expected == 0) {
        OPENVDB_THROW(openvdb::ValueError, "raw file '" << path << "': dimensions "
                                                        << dimsText(dims)
                                                        << " are too large to address");
    }

    io_detail::ReadableFile file(path, "cannot read raw file");
    if (file.size() != expected) {
        OPENVDB_THROW(openvdb::IoError,
            "raw file '" << path << "' holds " << file.size() << " bytes, but " << dimsText(dims)
                         << " " << rawTypeName(type) << " samples need " << expected << " bytes");
    }
    checkAllocation(estimateRawImportBytes(dims, type, into),
        "reading raw file '" + path + "' (" + dimsText(dims) + " " + rawTypeName(type) +
            (into == RawImport::Bcc ? ", Eq. 7 layout)" : ")"));

    std::vector<unsigned char> bytes(expected);
    const std::uint64_t done = file.read(bytes.data(), bytes.size());
    if (done < bytes.size()) file.fail("it ended after " + std::to_string(done) + " bytes");

    const size_t count = expected / rawTypeBytes(type);
    std::vector<float> values(count);
    const unsigned char* b = bytes.data();
    switch (type) {
    case RawType::UInt8:
        for (size_t i = 0; i < count; ++i)
            values[i] = float(b[i]);
        break;
    case RawType::UInt16:
        for (size_t i = 0; i < count; ++i) {
            values[i] = float(std::uint16_t(b[2 * i] | (b[2 * i + 1] << 8)));
        }
        break;
    case RawType::Float32:
        for (size_t i = 0; i < count; ++i) {
            const std::uint32_t u = std::uint32_t(b[4 * i]) | (std::uint32_t(b[4 * i + 1]) << 8) |
                                    (std::uint32_t(b[4 * i + 2]) << 16) |
                                    (std::uint32_t(b[4 * i + 3]) << 24);
            std::memcpy(&values[i], &u, 4);
        }
        size_t bad = 0, first = 0;
        for (size_t i = 0; i < count; ++i) {
            if (!std::isfinite(values[i]) && bad++ == 0) first = i;
        }
        if (bad) {
            const size_t nx = size_t(dims.x()), ny = size_t(dims.y());
            OPENVDB_THROW(openvdb::ValueError,
                "raw file '" << path << "': " << bad << " float32 sample"
                             << (bad > 1 ? "s are" : " is")
                             << " NaN or infinite, the first at index " << first << " (x "
                             << first % nx << ", y " << (first / nx) % ny << ", z "
                             << first / (nx * ny) << ")");
        }
        break;
    }
    return values;
}

} // namespace

std::vector<float> readRawArray(const std::string& path, const openvdb::Coord& dims, RawType type)
{
    return readSamples(path, dims, type, RawImport::Array);
}

openvdb::FloatGrid::Ptr readRawCartesian(const std::string& path, const openvdb::Coord& dims,
    RawType type, double voxelSize, const openvdb::Vec3d& origin)
{
    const std::vector<float> v = readSamples(path, dims, type, RawImport::Cartesian);
    auto grid = denseToGrid(v.data(), dims.x(), dims.y(), dims.z(), voxelSize, origin);
    grid->setName(std::filesystem::path(path).stem().string());
    return grid;
}

BccFloatGrid readRawBcc(const std::string& path, const openvdb::Coord& dims, RawType type,
    double spacing, const openvdb::Vec3d& origin)
{
    const std::vector<float> v = readSamples(path, dims, type, RawImport::Bcc);
    BccFloatGrid grid = interleavedToBcc(v.data(), dims.x(), dims.y(), dims.z(), spacing, origin);
    grid.setName(std::filesystem::path(path).stem().string());
    return grid;
}

void writeRawArray(const std::string& path, const float* data, size_t count, RawType type,
    const std::vector<std::string>& inputs)
{
    if (count > 0 && !data) {
        OPENVDB_THROW(openvdb::ValueError, "cannot write raw file '" << path << "': no data");
    }
    checkFinite("cannot write raw file '" + path + "' as " + rawTypeName(type), data, count,
        type != RawType::Float32);

    AtomicFile file(path, inputs);
    constexpr size_t kChunk = size_t(1) << 16;
    std::vector<unsigned char> buf(kChunk * 4);
    for (size_t begin = 0; begin < count; begin += kChunk) {
        const size_t n = std::min(kChunk, count - begin);
        const float* v = data + begin;
        unsigned char* out = buf.data();
        switch (type) {
        case RawType::UInt8:
            for (size_t i = 0; i < n; ++i) {
                out[i] = static_cast<unsigned char>(std::lround(std::clamp(v[i], 0.0f, 255.0f)));
            }
            break;
        case RawType::UInt16:
            for (size_t i = 0; i < n; ++i) {
                const auto u =
                    static_cast<std::uint16_t>(std::lround(std::clamp(v[i], 0.0f, 65535.0f)));
                out[2 * i] = static_cast<unsigned char>(u & 0xff);
                out[2 * i + 1] = static_cast<unsigned char>(u >> 8);
            }
            break;
        case RawType::Float32:
            for (size_t i = 0; i < n; ++i) {
                std::uint32_t u;
                std::memcpy(&u, &v[i], 4);
                for (int k = 0; k < 4; ++k)
                    out[4 * i + k] = static_cast<unsigned char>(u >> (8 * k));
            }
            break;
        }
        file.write(buf.data(), n * rawTypeBytes(type));
    }
    file.commit();
}

openvdb::CoordBBox writeRawCartesian(const std::string& path, const openvdb::FloatGrid& grid,
    RawType type, const std::vector<std::string>& inputs)
{
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    if (box.empty()) {
        OPENVDB_THROW(openvdb::ValueError, "cannot write raw file '" << path << "': the grid '"
                                                                     << grid.getName()
                                                                     << "' has no active voxels");
    }
    const std::vector<float> v = gridToDense(grid, box);
    writeRawArray(path, v.data(), v.size(), type, inputs);
    return box;
}

InterleavedExtent writeRawBcc(const std::string& path, const BccFloatGrid& grid, RawType type,
    const InterleavedExtent& extent, const std::vector<std::string>& inputs)
{
    const InterleavedExtent e = extent.empty() ? interleavedExtent(grid) : extent;
    if (e.empty()) {
        OPENVDB_THROW(openvdb::ValueError, "cannot write raw file '"
                                               << path << "': the BCC volume '" << grid.name()
                                               << "' has no active samples");
    }
    const std::vector<float> v = bccToInterleaved(grid, e);
    writeRawArray(path, v.data(), v.size(), type, inputs);
    return e;
}

} // namespace bccvdb

// fuzz_raw.cc: the raw reader (readRawArray, readRawCartesian, readRawBcc) on every sample type,
// both layouts, any dimensions and any bytes. What it reads must be exactly the file's samples,
// in the right places; what it refuses must be refused with the right exception, on one line,
// naming the file.
//
// Input: byte 0 picks the type (bits 0-1), the layout (bit 2) and how dimensions are chosen
// (bits 3-4: 0 small and the payload cut or repeated to fit, 1 small and the payload as it is,
// 2 any 32-bit integers, 3 the payload as it is with dimensions that fit it if any); byte 1 the
// spacing; then the dimensions; the rest is the file.
#include "FuzzUtil.h"

#include <bccvdb/core/InterleavedLayout.h>
#include <bccvdb/io/RawIO.h>

#include <cmath>
#include <limits>
#include <vector>

using namespace bccvdb;
using openvdb::Coord;

namespace {

const double kSpacings[] = {1.0, 0.5, 2.0, 1e-3, 3.75, 1e6, 0.0, -1.0,
    std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()};

enum class Expect { Ok, ValueError, IoError };

float decode(const std::vector<std::uint8_t>& b, size_t i, RawType t)
{
    switch (t) {
    case RawType::UInt8: return float(b[i]);
    case RawType::UInt16: return float(unsigned(b[2 * i]) | (unsigned(b[2 * i + 1]) << 8));
    case RawType::Float32: {
        std::uint32_t u = std::uint32_t(b[4 * i]) | (std::uint32_t(b[4 * i + 1]) << 8) |
                          (std::uint32_t(b[4 * i + 2]) << 16) | (std::uint32_t(b[4 * i + 3]) << 24);
        float f;
        std::memcpy(&f, &u, 4);
        return f;
    }
    }
    return 0.0f;
}

bool sameBits(float a, float b) { return std::memcmp(&a, &b, 4) == 0; }

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size)
{
    fuzz::initOnce();
    static fuzz::MemFile file;
    fuzz::Input in(data, size);
    const std::uint8_t b0 = in.byte();
    const RawType type = RawType(std::min(b0 & 3, 2));
    const bool bcc = (b0 >> 2) & 1;
    const int mode = (b0 >> 3) & 3;
    const double spacing = kSpacings[in.byte() % (sizeof kSpacings / sizeof kSpacings[0])];
    const size_t tb = rawTypeBytes(type);

    Coord dims;
    if (mode == 2) {
        dims = Coord(int(in.u32()), int(in.u32()), int(in.u32()));
    } else if (mode == 3) {
        const int nx = 1 + in.byte() % 16, ny = 1 + in.byte() % 16;
        const size_t plane = size_t(nx) * size_t(ny) * tb;
        dims = Coord(nx, ny, int(std::max<size_t>(1, in.left() / plane)));
    } else {
        dims = Coord(1 + in.byte() % 20, 1 + in.byte() % 20, 1 + in.byte() % 20);
    }
    std::vector<std::uint8_t> bytes(data + std::min(in.pos, size), data + size);
    const bool positive = dims.x() > 0 && dims.y() > 0 && dims.z() > 0;
    const unsigned __int128 need128 =
        positive ? (unsigned __int128)dims.x() * unsigned(dims.y()) * unsigned(dims.z()) * tb : 0;
    if (mode == 0 && positive) {
        const size_t need = size_t(need128);
        const size_t have = bytes.size();
        bytes.resize(need);
        for (size_t i = have; i < need; ++i) bytes[i] = have ? bytes[i % have] : std::uint8_t(i);
    }
    file.set(bytes.data(), bytes.size());
    const std::string& path = file.path();

    // What the reader must do, in the order it checks.
    Expect expect = Expect::Ok;
    const size_t n = positive && need128 == bytes.size() ? bytes.size() / tb : 0;
    if (!positive) {
        expect = Expect::ValueError;
    } else if (need128 > (unsigned __int128)std::numeric_limits<std::ptrdiff_t>::max()) {
        expect = Expect::ValueError;
    } else if (need128 != bytes.size()) {
        expect = Expect::IoError;
    } else if (type == RawType::Float32) {
        for (size_t i = 0; i < n; ++i) {
            if (!std::isfinite(decode(bytes, i, type))) expect = Expect::ValueError;
        }
    }
    const bool arrayOk = expect == Expect::Ok;
    const bool spacingOk = spacing > 0.0 && std::isfinite(spacing);

    // readRawArray: the samples, converted exactly.
    try {
        const std::vector<float> v = readRawArray(path, dims, type);
        FUZZ_CHECK(arrayOk, "readRawArray accepted what it must refuse");
        FUZZ_CHECK(v.size() == n, "%zu values for %zu samples", v.size(), n);
        for (size_t i = 0; i < n; ++i) {
            FUZZ_CHECK(sameBits(v[i], decode(bytes, i, type)), "sample %zu changed", i);
        }
    } catch (const openvdb::IoError& e) {
        FUZZ_CHECK(expect == Expect::IoError, "unexpected IoError: %s", e.what());
        fuzz::checkMessage(e, path, "readRawArray");
    } catch (const openvdb::ValueError& e) {
        FUZZ_CHECK(expect == Expect::ValueError, "unexpected ValueError: %s", e.what());
        fuzz::checkMessage(e, path, "readRawArray");
    }

    // The grid it becomes, sample by sample.
    try {
        if (!bcc) {
            const openvdb::FloatGrid::Ptr g = readRawCartesian(path, dims, type, spacing);
            FUZZ_CHECK(arrayOk && spacingOk, "readRawCartesian accepted what it must refuse");
            FUZZ_CHECK(g->activeVoxelCount() == n, "%llu active voxels for %zu samples",
                (unsigned long long)g->activeVoxelCount(), n);
            FUZZ_CHECK(g->voxelSize()[0] == spacing, "voxel size %g, not %g", g->voxelSize()[0], spacing);
            auto acc = g->getConstAccessor();
            size_t i = 0;
            for (int z = 0; z < dims.z(); ++z)
                for (int y = 0; y < dims.y(); ++y)
                    for (int x = 0; x < dims.x(); ++x, ++i) {
                        FUZZ_CHECK(acc.isValueOn(Coord(x, y, z)), "voxel %d,%d,%d inactive", x, y, z);
                        FUZZ_CHECK(sameBits(acc.getValue(Coord(x, y, z)), decode(bytes, i, type)),
                            "voxel %d,%d,%d holds the wrong sample", x, y, z);
                    }
        } else {
            const BccFloatGrid g = readRawBcc(path, dims, type, spacing);
            FUZZ_CHECK(arrayOk && spacingOk, "readRawBcc accepted what it must refuse");
            FUZZ_CHECK(g.activeSampleCount() == n, "%llu active samples for %zu",
                (unsigned long long)g.activeSampleCount(), n);
            FUZZ_CHECK(g.secondary().transform().indexToWorld(Coord(0)).x() ==
                           g.primary().transform().indexToWorld(openvdb::Vec3d(0.5)).x(),
                "secondary lattice not half a spacing off");
            const InterleavedExtent e = interleavedExtent(g);
            FUZZ_CHECK(e.nx == dims.x() && e.ny == dims.y() && e.nz == dims.z(),
                "extent %dx%dx%d for a %dx%dx%d file", e.nx, e.ny, e.nz, dims.x(), dims.y(),
                dims.z());
            const std::vector<float> back = bccToInterleaved(g, e);
            FUZZ_CHECK(back.size() == n, "interleaved round trip size");
            for (size_t i = 0; i < n; ++i) {
                FUZZ_CHECK(sameBits(back[i], decode(bytes, i, type)), "element %zu moved", i);
            }
        }
    } catch (const openvdb::IoError& e) {
        FUZZ_CHECK(expect == Expect::IoError, "unexpected IoError: %s", e.what());
        fuzz::checkMessage(e, path, "readRaw grid");
    } catch (const openvdb::ValueError& e) {
        FUZZ_CHECK(expect == Expect::ValueError || (arrayOk && !spacingOk),
            "unexpected ValueError: %s", e.what());
        // A bad spacing is an argument error, said without the file.
        fuzz::checkMessage(e, arrayOk ? std::string() : path, "readRaw grid");
    }
    return 0;
}

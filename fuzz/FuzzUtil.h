// FuzzUtil.h: what the fuzz targets share: an in-memory file with a path (memfd), a reader of
// the fuzz input, and the checks every refusal must pass (an OpenVDB exception of the expected
// kind, on one line, naming the file). A broken invariant aborts, which libFuzzer reports.
#pragma once

#include <openvdb/openvdb.h>

#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <sys/mman.h>
#include <unistd.h>

namespace fuzz {

[[noreturn]] inline void fail(const char* fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    std::fprintf(stderr, "FUZZ INVARIANT BROKEN: ");
    std::vfprintf(stderr, fmt, ap);
    std::fprintf(stderr, "\n");
    va_end(ap);
    std::abort();
}

#define FUZZ_CHECK(cond, ...)                                                                      \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);         \
            ::fuzz::fail(__VA_ARGS__);                                                             \
        }                                                                                          \
    } while (0)

/// @brief A file that lives in memory (memfd_create) but has a path, so that readers that take
/// a path read the fuzz input without touching the disk.
class MemFile
{
public:
    MemFile()
    {
        mFd = ::memfd_create("bccvdb-fuzz", 0);
        if (mFd < 0) fail("memfd_create failed");
        mPath = "/proc/self/fd/" + std::to_string(mFd);
    }
    ~MemFile() { ::close(mFd); }
    MemFile(const MemFile&) = delete;
    MemFile& operator=(const MemFile&) = delete;

    /// Replace the file's contents.
    void set(const void* data, size_t size)
    {
        if (::ftruncate(mFd, 0) != 0 || ::ftruncate(mFd, off_t(size)) != 0) fail("ftruncate");
        const char* p = static_cast<const char*>(data);
        size_t done = 0;
        while (done < size) {
            const ssize_t n = ::pwrite(mFd, p + done, size - done, off_t(done));
            if (n <= 0) fail("pwrite");
            done += size_t(n);
        }
    }
    const std::string& path() const { return mPath; }

private:
    int mFd = -1;
    std::string mPath;
};

/// Consumes the fuzz input byte by byte; reads past the end give zeros.
struct Input {
    const std::uint8_t* data;
    size_t size;
    size_t pos = 0;

    Input(const std::uint8_t* d, size_t n) : data(d), size(n) {}
    bool empty() const { return pos >= size; }
    size_t left() const { return pos < size ? size - pos : 0; }
    std::uint8_t byte() { return pos < size ? data[pos++] : 0; }
    std::uint32_t u32()
    {
        std::uint32_t v = 0;
        for (int i = 0; i < 4; ++i) v |= std::uint32_t(byte()) << (8 * i);
        return v;
    }
    float f32()
    {
        const std::uint32_t u = u32();
        float f;
        std::memcpy(&f, &u, 4);
        return f;
    }
};

/// @brief An expected refusal: a one-line message that names @a path (when given).
/// @param echoesInput  the message may quote text from the input that holds line breaks
inline void checkMessage(const std::exception& e, const std::string& path, const char* where,
    bool echoesInput = false)
{
    const std::string m = e.what();
    FUZZ_CHECK(echoesInput || m.find('\n') == std::string::npos, "%s: message spans lines: %s",
        where, m.c_str());
    FUZZ_CHECK(!m.empty(), "%s: empty message", where);
    if (!path.empty()) {
        FUZZ_CHECK(m.find(path) != std::string::npos, "%s: message does not name '%s': %s", where,
            path.c_str(), m.c_str());
    }
}

/// OpenVDB's runtime setup, once.
inline void initOnce()
{
    static const bool done = [] {
        openvdb::initialize();
        return true;
    }();
    (void)done;
}

} // namespace fuzz

// PosixFile.h: the io layer's one way to open and read a file with POSIX calls: errors as the
// system words them, reads retried after signals (EINTR), the descriptor closed on every path.
// Private to src/io (RawIO, MeshIO and VdbIO read through it; AtomicFile writes).
#pragma once

#include <openvdb/Exceptions.h>

#include <cstdint>
#include <string>

namespace bccvdb {
namespace io_detail {

/// The system's sentence for an errno value ("No such file or directory").
std::string errorText(int err);

/// @brief A regular file open for reading.
/// Every failure throws openvdb::IoError "@a failure '@a path': reason", e.g.
/// "cannot read raw file 'x.raw': No such file or directory" or "...: it is a folder".
class ReadableFile
{
public:
    ReadableFile(const std::string& path, const std::string& failure);
    ~ReadableFile();
    ReadableFile(const ReadableFile&) = delete;
    ReadableFile& operator=(const ReadableFile&) = delete;

    /// Size in bytes, from fstat when the file was opened.
    std::uint64_t size() const { return mSize; }
    /// Read up to @a n bytes into @a buf; fewer only at the end of the file.
    std::uint64_t read(void* buf, std::uint64_t n);
    /// Throw the IoError for @a why, in this file's words.
    [[noreturn]] void fail(const std::string& why) const;

private:
    std::string mPath, mFailure;
    int mFd = -1;
    std::uint64_t mSize = 0;
};

} // namespace io_detail
} // namespace bccvdb

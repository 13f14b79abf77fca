// PosixFile.cc: open, fstat and read loops for the io layer.
#include "PosixFile.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

namespace bccvdb {
namespace io_detail {

std::string errorText(int err)
{
    return std::error_code(err, std::generic_category()).message();
}

ReadableFile::ReadableFile(const std::string& path, const std::string& failure) : mPath(path), mFailure(failure)
{
    mFd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (mFd < 0) fail(errorText(errno));
    struct stat st;
    if (::fstat(mFd, &st) != 0) {
        const int err = errno;
        ::close(mFd);
        fail(errorText(err));
    }
    if (S_ISDIR(st.st_mode)) {
        ::close(mFd);
        fail("it is a folder");
    }
    mSize = std::uint64_t(st.st_size);
}

ReadableFile::~ReadableFile()
{
    if (mFd >= 0) ::close(mFd);
}

std::uint64_t ReadableFile::read(void* buf, std::uint64_t n)
{
    char* out = static_cast<char*>(buf);
    std::uint64_t done = 0;
    while (done < n) {
        const ssize_t got = ::read(mFd, out + done, size_t(n - done));
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) fail(errorText(errno));
        if (got == 0) break; // end of the file
        done += std::uint64_t(got);
    }
    return done;
}

void ReadableFile::fail(const std::string& why) const
{
    OPENVDB_THROW(openvdb::IoError, mFailure << " '" << mPath << "': " << why);
}

} // namespace io_detail
} // namespace bccvdb

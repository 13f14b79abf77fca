// AtomicFile.cc: temporary file beside the target, fsync, rename into place; nothing half-written.
#include <bccvdb/io/AtomicFile.h>

#include "PosixFile.h"

#include <openvdb/Exceptions.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace bccvdb {

namespace {

constexpr size_t kBufferBytes = size_t(1) << 20;

using io_detail::errorText;

// The process umask, read without changing it (umask(2) can only be read by setting it, which
// would race with other threads). Linux reports it in /proc/self/status since 4.7.
mode_t currentUmask()
{
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line)) {
        if (line.compare(0, 6, "Umask:") == 0) {
            return mode_t(std::strtoul(line.c_str() + 6, nullptr, 8));
        }
    }
    return 022;
}

// Temporary files in flight, for removeTemporariesOnInterrupt()'s handler. A signal handler may
// not allocate or lock, so the table is fixed: each slot holds a copy of one path and a state
// (0 free, 1 being filled, 2 live) that the handler reads with acquire loads. Files beyond the
// table, or with longer paths, are still written atomically; an interrupt just leaves their
// hidden temporary behind, as SIGKILL always does.
constexpr int kTrackedFiles = 64;
constexpr size_t kTrackedPathBytes = 4096;
struct TrackedTemporary {
    std::atomic<int> state{0};
    char path[kTrackedPathBytes];
};
TrackedTemporary gTracked[kTrackedFiles];

int trackTemporary(const std::string& path)
{
    if (path.size() >= kTrackedPathBytes) return -1;
    for (int i = 0; i < kTrackedFiles; ++i) {
        int expected = 0;
        if (gTracked[i].state.compare_exchange_strong(expected, 1, std::memory_order_acquire)) {
            std::memcpy(gTracked[i].path, path.c_str(), path.size() + 1);
            gTracked[i].state.store(2, std::memory_order_release);
            return i;
        }
    }
    return -1;
}

void untrackTemporary(int slot)
{
    if (slot >= 0) gTracked[slot].state.store(0, std::memory_order_release);
}

extern "C" void removeTemporariesAndDie(int sig)
{
    // unlink(2), signal(2) and raise(3) are async-signal-safe.
    removeTemporariesFromSignalHandler();
    // Die of the signal itself, so that the parent sees what stopped us.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

} // namespace

void removeTemporariesFromSignalHandler()
{
    for (TrackedTemporary& t : gTracked) {
        if (t.state.load(std::memory_order_acquire) == 2) ::unlink(t.path);
    }
}

void removeTemporariesOnInterrupt()
{
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction old {};
        if (::sigaction(sig, nullptr, &old) != 0) continue;
        // Leave ignored signals ignored and the host's own handlers in place.
        if (old.sa_handler != SIG_DFL || (old.sa_flags & SA_SIGINFO)) continue;
        struct sigaction sa {};
        sa.sa_handler = removeTemporariesAndDie;
        sigemptyset(&sa.sa_mask);
        ::sigaction(sig, &sa, nullptr);
    }
}

void AtomicFile::checkNotAnInput(const std::string& path, const std::vector<std::string>& inputs)
{
    struct stat out;
    if (::stat(path.c_str(), &out) != 0) return; // nothing there yet: cannot be an input
    for (const std::string& in : inputs) {
        struct stat st;
        if (::stat(in.c_str(), &st) == 0 && st.st_dev == out.st_dev && st.st_ino == out.st_ino) {
            OPENVDB_THROW(openvdb::IoError, "refusing to write '"
                                                << path << "': it is the input file '" << in
                                                << "' (the same file); choose another output name");
        }
    }
}

AtomicFile::AtomicFile(const std::string& path, const std::vector<std::string>& inputs)
    : mPath(path)
    , mResolved(path)
{
    namespace fs = std::filesystem;
    if (path.empty()) OPENVDB_THROW(openvdb::IoError, "cannot write a file with an empty name");
    checkNotAnInput(path, inputs);

    std::error_code ec;
    if (fs::is_symlink(fs::symlink_status(path, ec))) {
        const fs::path real = fs::weakly_canonical(fs::path(path), ec);
        if (!ec) mResolved = real.string();
    }
    struct stat old;
    const bool hadTarget = ::stat(mResolved.c_str(), &old) == 0;
    if (hadTarget && S_ISDIR(old.st_mode)) {
        OPENVDB_THROW(openvdb::IoError, "cannot write '" << path << "': it is a folder");
    }

    const fs::path target(mResolved);
    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::string templ = (dir / ("." + target.filename().string() + ".tmpXXXXXX")).string();
    mFd = ::mkostemp(templ.data(), O_CLOEXEC);
    if (mFd < 0) {
        const int err = errno;
        OPENVDB_THROW(openvdb::IoError, "cannot write '"
                                            << path << "': cannot create a temporary file in '"
                                            << dir.string() << "': " << errorText(err));
    }
    mTempPath = templ;
    mTrackSlot = trackTemporary(mTempPath);

    // mkstemp makes the file 0600; give it the permissions the target has or would get.
    const mode_t mode = hadTarget ? (old.st_mode & 07777) : (0666 & ~currentUmask());
    if (::fchmod(mFd, mode) != 0) fail("cannot set permissions of '" + mTempPath + "'", errno);
    mBuffer.resize(kBufferBytes);
}

AtomicFile::~AtomicFile()
{
    discard();
}

void AtomicFile::fail(const std::string& what, int err)
{
    discard();
    OPENVDB_THROW(
        openvdb::IoError, "cannot write '" << mPath << "': " << what << ": " << errorText(err));
}

void AtomicFile::write(const void* data, size_t bytes)
{
    if (mFd < 0) {
        OPENVDB_THROW(openvdb::IoError, "cannot write '" << mPath << "': the file is closed");
    }
    const char* src = static_cast<const char*>(data);
    if (mBuffered + bytes > mBuffer.size()) flushBuffer();
    if (bytes >= mBuffer.size()) {
        // Large blocks go straight through; there is nothing buffered before them now.
        while (bytes > 0) {
            const ssize_t n = ::write(mFd, src, bytes);
            if (n < 0) {
                if (errno == EINTR) continue;
                fail("writing '" + mTempPath + "' failed", errno);
            }
            src += n;
            bytes -= size_t(n);
        }
        return;
    }
    std::memcpy(mBuffer.data() + mBuffered, src, bytes);
    mBuffered += bytes;
}

void AtomicFile::flush()
{
    if (mFd < 0) {
        OPENVDB_THROW(openvdb::IoError, "cannot write '" << mPath << "': the file is closed");
    }
    flushBuffer();
}

void AtomicFile::flushBuffer()
{
    size_t done = 0;
    while (done < mBuffered) {
        const ssize_t n = ::write(mFd, mBuffer.data() + done, mBuffered - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            fail("writing '" + mTempPath + "' failed", errno);
        }
        done += size_t(n);
    }
    mBuffered = 0;
}

void AtomicFile::commit()
{
    if (mCommitted) return;
    if (mFd < 0) {
        OPENVDB_THROW(openvdb::IoError, "cannot write '" << mPath << "': the file was discarded");
    }
    flushBuffer();
    if (::fsync(mFd) != 0) fail("fsync of '" + mTempPath + "' failed", errno);
    const int fd = mFd;
    mFd = -1;
    if (::close(fd) != 0) fail("closing '" + mTempPath + "' failed", errno);
    if (::rename(mTempPath.c_str(), mResolved.c_str()) != 0) {
        fail("renaming '" + mTempPath + "' into place failed", errno);
    }
    mCommitted = true;
    untrackTemporary(mTrackSlot);
    mTrackSlot = -1;
    mTempPath.clear();

    // Make the rename itself durable. The file is already complete under its name whatever
    // happens here, so a failure is not reported.
    namespace fs = std::filesystem;
    const fs::path target(mResolved);
    const std::string dir = target.has_parent_path() ? target.parent_path().string() : ".";
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        (void)::fsync(dfd);
        ::close(dfd);
    }
}

void AtomicFile::discard() noexcept
{
    if (mFd >= 0) {
        ::close(mFd);
        mFd = -1;
    }
    if (!mCommitted && !mTempPath.empty()) {
        ::unlink(mTempPath.c_str());
        mTempPath.clear();
    }
    untrackTemporary(mTrackSlot);
    mTrackSlot = -1;
    mBuffered = 0;
}

void writeFileAtomically(const std::string& path, const std::function<void(AtomicFile&)>& body,
    const std::vector<std::string>& inputs)
{
    AtomicFile file(path, inputs);
    body(file);
    file.commit();
}

} // namespace bccvdb

// AtomicFile.h: write an output file so that it appears whole or not at all. Every bccvdb writer
// (raw, .vdb, meshes) goes through it, so a crash, a full disk or a bad value half-way through a
// write never leaves a truncated file under the target's name and never destroys an input.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace bccvdb {

/// @brief A file being written under a temporary name beside its target, renamed into place by
/// commit().
///
/// The constructor creates `DIR/.NAME.tmpXXXXXX` (mkstemp) in the target's folder, so the final
/// rename(2) never crosses file systems and is atomic. Bytes go in through write() (buffered) or,
/// for libraries that write by path, through tempPath(). commit() flushes, fsyncs, renames over
/// the target and fsyncs the folder. If commit() is never reached (an exception, an early return)
/// the destructor removes the temporary file and the target is left exactly as it was.
///
/// The new file gets the old target's permission bits if there was one, otherwise 0666 less the
/// umask, as open(2) would give. A target that is a symbolic link is resolved: the file it points
/// to is replaced and the link is kept.
///
/// @throw openvdb::IoError (from every member that can fail) with the target's path and the
///        system's reason (strerror), on one line.
///
/// Thread-safety: one AtomicFile is not thread-safe. Different AtomicFiles may be written from
/// different threads at once: the only state they share is the fixed, lock-free table of
/// temporaries that removeTemporariesOnInterrupt()'s handler reads.
///
/// @code
///     bccvdb::writeFileAtomically("table.csv", [&](bccvdb::AtomicFile& f) { f.write(csvText); });
/// @endcode
class AtomicFile
{
public:
    /// @brief Start writing @a path.
    /// @param path    the file to create or replace
    /// @param inputs  files the program is reading; writing over any of them (the same file,
    ///                through any name or hard link) is refused before anything is created
    /// @throw openvdb::IoError if @a path is empty, is one of @a inputs, is a folder, or if the
    ///        temporary file cannot be created (missing or read-only folder, ...) or given its
    ///        permissions
    /// @note Allocates a 1 MiB write buffer.
    explicit AtomicFile(const std::string& path, const std::vector<std::string>& inputs = {});
    /// Removes the temporary file unless commit() succeeded.
    ~AtomicFile();

    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    /// The target, as given (symbolic links not resolved).
    const std::string& path() const { return mPath; }
    /// The temporary file, for writers that need a path; do not mix with write().
    const std::string& tempPath() const { return mTempPath; }

    /// @brief Append bytes (buffered; errors may surface at a later write or at commit()).
    /// @details Blocks of 1 MiB or more go straight to write(2), after what is buffered.
    /// @throw openvdb::IoError if the file was already committed or discarded, or if write(2)
    ///        fails (the temporary file is then removed and the object is discarded)
    void write(const void* data, size_t bytes);
    void write(std::string_view text) { write(text.data(), text.size()); }

    /// @brief Hand what is buffered to write(2), so that the temporary file (tempPath()) holds
    /// every byte written so far (for a file read back before it is committed, or never).
    /// @throw openvdb::IoError as write()
    void flush();

    /// @brief Flush, fsync, and rename the temporary file over the target, then fsync the
    /// folder. Calling it again after success does nothing.
    /// @details A failure of the folder's fsync is not reported: the file is complete under its
    ///          name by then.
    /// @throw openvdb::IoError if any step up to the rename fails, or if the file was
    ///        discarded; the temporary file is then removed and the target left as it was.
    void commit();

    /// @brief Give up: remove the temporary file (idempotent, never throws).
    void discard() noexcept;

    /// True once commit() has succeeded.
    bool committed() const { return mCommitted; }

    /// @brief Refuse to write @a path if it is the same file as one of @a inputs.
    /// @details Compares device and inode (stat(2)), so any name or hard link of an input is
    ///          caught; a @a path that does not exist yet passes, as do inputs that cannot be
    ///          stat'ed. Thread-safe.
    /// @throw openvdb::IoError naming both paths
    static void checkNotAnInput(const std::string& path, const std::vector<std::string>& inputs);

private:
    void flushBuffer();
    [[noreturn]] void fail(const std::string& what, int err);

    std::string mPath;     // as given
    std::string mResolved; // target after resolving a symbolic link
    std::string mTempPath;
    int mFd = -1;
    bool mCommitted = false;
    std::vector<char> mBuffer;
    size_t mBuffered = 0;
    int mTrackSlot = -1; // entry in the table removeTemporariesOnInterrupt()'s handler reads
};

/// @brief Make SIGINT, SIGTERM and SIGHUP remove every AtomicFile temporary still being written
/// before the process dies of the signal, so that an interrupted run leaves neither a partial
/// file nor a hidden temporary (the target is never touched either way).
/// @details For programs to call once from main(): a library must not take signals from its
/// host, so bccvdb never installs the handler itself. Signals that are ignored or already have
/// a handler are left alone. SIGKILL cannot be caught; after it the temporary stays, hidden.
/// Only the first 64 files written at once, with paths shorter than 4096 bytes, are tracked;
/// others are still written atomically, but an interrupt leaves their hidden temporary behind.
/// After removing them the handler re-raises the signal with its default action, so the
/// process still dies of it. Never throws.
void removeTemporariesOnInterrupt();

/// @brief Remove every AtomicFile temporary still being written, from a program's own signal
/// handler (async-signal-safe: unlink(2) only, no allocation, no lock).
void removeTemporariesFromSignalHandler();

/// @brief Write @a path atomically: call @a body with the open AtomicFile, then commit.
/// @details If @a body throws, the temporary file is removed and the exception propagates.
/// @param inputs  files being read, which must not be overwritten (see AtomicFile's constructor)
/// @throw openvdb::IoError as AtomicFile's constructor, write() and commit(); whatever @a body
///        throws
void writeFileAtomically(const std::string& path, const std::function<void(AtomicFile&)>& body,
    const std::vector<std::string>& inputs = {});

} // namespace bccvdb

// Interrupt.h: progress and cancellation of long calls, through OpenVDB's interrupter interface
// (openvdb::util::NullInterrupter: start, wasInterrupted(percent), end), so that a host
// application that already drives OpenVDB's tools drives bccvdb's the same way.
//
// The long calls of bccvdb (extraction, Marching Cubes, sweeps, resampling, writing meshes and
// .vdb files) take an optional Interrupter*. (Reading files does not yet: OpenVDB's own reader
// cannot be interrupted inside a grid.) It calls start(name) once, wasInterrupted(p)
// now and then with p rising from 0 to 100 (or -1, OpenVDB's "no percentage", where a call only
// checks between steps), and end() once, on success and on failure alike.
// When wasInterrupted returns true the call throws InterruptedError: it returns nothing, frees
// what it allocated and leaves no output file behind.
//
// Example, a host that cancels after five seconds:
//
//     struct Deadline : bccvdb::Interrupter {
//         std::chrono::steady_clock::time_point until = std::chrono::steady_clock::now() + 5s;
//         bool wasInterrupted(int) override { return std::chrono::steady_clock::now() > until; }
//     } deadline;
//     bccvdb::ExtractionOptions options;
//     options.interrupter = &deadline;
//     try { auto result = bccvdb::extractIsosurface(volume, 0.5, bccvdb::Method::MMH, options); }
//     catch (const bccvdb::InterruptedError&) { /* nothing was made */ }
#pragma once

#include <openvdb/Exceptions.h>
#include <openvdb/util/NullInterrupter.h>

#include <atomic>
#include <cstdint>
#include <string>

namespace bccvdb {

/// OpenVDB's interrupter interface. bccvdb calls wasInterrupted() from its worker threads, so an
/// implementation must be thread-safe (as OpenVDB's documentation also requires). The interrupter
/// is only borrowed: it must outlive the call it is passed to.
using Interrupter = openvdb::util::NullInterrupter;

/// @brief Thrown by a long call whose interrupter asked it to stop; bccvdb's calls say
/// "NAME was interrupted", NAME being what they passed to start().
class InterruptedError : public openvdb::Exception
{
public:
    InterruptedError() noexcept : openvdb::Exception("InterruptedError") {}
    explicit InterruptedError(const std::string& msg) noexcept
        : openvdb::Exception("InterruptedError", &msg)
    {
    }
};

/// @brief The progress of one operation, reported to an interrupter (or to nobody).
///
/// The constructor calls start(name), the destructor end(). The work is split into stages, each
/// a share [from, to] of the whole; advance() adds done units to the current stage from any
/// thread and polls wasInterrupted() whenever the whole's permille changes (at most about a
/// thousand polls per operation, as OpenVDB asks), throwing InterruptedError once it says stop.
/// With a null interrupter every member does nothing but count. Once the interrupter has said
/// stop, every later poll throws again without asking it.
class Progress
{
public:
    /// @param interrupter  the caller's, or null
    /// @param name         passed to start() and used in InterruptedError's message (null: "")
    Progress(Interrupter* interrupter, const char* name);
    /// Calls end(), swallowing whatever it throws: the destructor also runs while an exception
    /// (InterruptedError included) unwinds the operation.
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    /// Start a stage of @a units units that spans [@a from, @a to] of the whole (0 … 1, clamped).
    /// Not thread-safe: call it between parallel loops, not from inside one. It polls the
    /// interrupter at the stage's start. @throw InterruptedError
    void beginStage(double from, double to, std::uint64_t units);
    /// Add @a units done to the current stage; thread-safe. @throw InterruptedError
    void advance(std::uint64_t units = 1);
    /// Poll the interrupter without advancing (wasInterrupted(-1)); thread-safe.
    /// @throw InterruptedError
    void check();
    /// Report 100% (the last chance to stop before the result is handed over).
    /// @throw InterruptedError
    void finish();
    /// True when there is an interrupter to report to.
    bool active() const { return mInterrupter != nullptr; }

private:
    void poll(int permille);

    Interrupter* mInterrupter;
    std::string mName;
    double mFrom = 0.0, mTo = 0.0;
    std::uint64_t mUnits = 0;
    std::atomic<std::uint64_t> mDone{0};
    std::atomic<int> mPolledPermille{-1};
    std::atomic<bool> mInterrupted{false};
};

} // namespace bccvdb

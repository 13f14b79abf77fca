// TerminalProgress.h: vdb_bcc's progress bars and Ctrl-C, as one bccvdb::Interrupter that every
// long library call of the tool is given.
#pragma once

#include <bccvdb/core/Interrupt.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace bccvdb {
namespace tool {

/// @brief Draws one line on a terminal for the running operation (name, percent, a bar,
/// elapsed and remaining time), redrawn at most ten times a second and only once the
/// operation has run half a second, so quick steps stay silent; the line is erased when the
/// operation ends. Draws nothing when the stream is not a terminal (pipes, files, CI).
/// wasInterrupted() is true once Ctrl-C was pressed (installInterruptHandler), so the library
/// call throws InterruptedError and the tool stops cleanly. Thread-safe.
class TerminalProgress final : public Interrupter
{
public:
    /// @param stream  where to draw (stderr)
    /// @param draw    draw at all; by default, when @a stream is a terminal
    explicit TerminalProgress(std::FILE* stream = stderr);
    TerminalProgress(std::FILE* stream, bool draw);

    void start(const char* name = nullptr) override;
    void end() override;
    bool wasInterrupted(int percent = -1) override;

    /// Whether this one draws (its stream is a terminal).
    bool draws() const { return mDraw; }
    /// Shown before the operation's name, e.g. the volume's name; empty for none.
    void setLabel(const std::string& label);

    /// @brief Make the first SIGINT (Ctrl-C) a request to stop that wasInterrupted() reports,
    /// and the second one immediate: it removes the temporaries of files being written and
    /// dies of the signal (AtomicFile.h). For main() to call once, before
    /// removeTemporariesOnInterrupt (which then leaves SIGINT to this handler).
    static void installInterruptHandler();
    /// True once SIGINT has asked to stop.
    static bool interruptRequested();

private:
    using Clock = std::chrono::steady_clock;
    void draw(int percent, Clock::time_point now);

    std::FILE* mStream;
    bool mDraw;
    std::mutex mMutex; // guards the fields below and the drawing
    int mDepth = 0;
    std::string mName, mLabel;
    Clock::time_point mStart, mLastDraw;
    bool mDrawn = false;
    double mDelay = 0.5; ///< seconds an operation runs before its line appears
};

/// "4.2 s", "3 min 05 s", "1 h 02 min": a duration as the progress line shows it.
std::string formatDuration(double seconds);

} // namespace tool
} // namespace bccvdb

// TerminalProgress.cc: progress line and Ctrl-C handling of vdb_bcc.
#include "TerminalProgress.h"

#include <bccvdb/io/AtomicFile.h>

#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <csignal>

namespace bccvdb {
namespace tool {

namespace {

// Written by the handler, read by every worker: a lock-free atomic is safe in both places.
std::atomic<int> gInterruptRequests{0};
static_assert(std::atomic<int>::is_always_lock_free, "the SIGINT flag must be lock-free");

extern "C" void onInterrupt(int sig)
{
    if (gInterruptRequests.exchange(1) == 0) return; // the running step stops at its next poll
    // Asked twice: stop now, leaving no temporary file behind (async-signal-safe).
    removeTemporariesFromSignalHandler();
    ::signal(sig, SIG_DFL);
    ::raise(sig);
}

constexpr int kBarWidth = 24;

} // namespace

std::string formatDuration(double seconds)
{
    char buf[64];
    if (!(seconds >= 0.0) || !std::isfinite(seconds)) return "?";
    if (seconds < 60.0) {
        std::snprintf(buf, sizeof buf, "%.1f s", seconds);
    } else if (seconds < 3600.0) {
        const long s = std::lround(seconds);
        std::snprintf(buf, sizeof buf, "%ld min %02ld s", s / 60, s % 60);
    } else {
        const long m = std::lround(seconds / 60.0);
        std::snprintf(buf, sizeof buf, "%ld h %02ld min", m / 60, m % 60);
    }
    return buf;
}

TerminalProgress::TerminalProgress(std::FILE* stream)
    : TerminalProgress(stream, stream && ::isatty(::fileno(stream)) == 1)
{
}

TerminalProgress::TerminalProgress(std::FILE* stream, bool draw) : mStream(stream), mDraw(draw && stream)
{
    // BCCVDB_PROGRESS_DELAY=SECONDS: how long an operation runs before its line appears
    // (the tests set 0 to see every one).
    if (const char* d = std::getenv("BCCVDB_PROGRESS_DELAY")) {
        char* end = nullptr;
        const double v = std::strtod(d, &end);
        if (end != d && v >= 0.0 && std::isfinite(v)) mDelay = v;
    }
}

void TerminalProgress::start(const char* name)
{
    std::lock_guard<std::mutex> lock(mMutex);
    if (mDepth++ > 0) return; // a call inside a call: the outer one's line goes on
    mName = name ? name : "working";
    mStart = mLastDraw = Clock::now();
    mDrawn = false;
}

void TerminalProgress::setLabel(const std::string& label)
{
    std::lock_guard<std::mutex> lock(mMutex);
    mLabel = label;
}

void TerminalProgress::end()
{
    std::lock_guard<std::mutex> lock(mMutex);
    if (mDepth > 0 && --mDepth > 0) return;
    if (mDrawn) {
        std::fputs("\r\033[K", mStream); // erase the line; the tool prints its own summary
        std::fflush(mStream);
    }
    mDrawn = false;
}

bool TerminalProgress::wasInterrupted(int percent)
{
    if (interruptRequested()) return true;
    if (!mDraw || percent < 0) return false;
    std::unique_lock<std::mutex> lock(mMutex, std::try_to_lock);
    if (!lock.owns_lock() || mDepth == 0) return false; // another thread is drawing
    const Clock::time_point now = Clock::now();
    const double running = std::chrono::duration<double>(now - mStart).count();
    const double sinceDraw = std::chrono::duration<double>(now - mLastDraw).count();
    if (running >= mDelay && (sinceDraw >= 0.1 || !mDrawn)) draw(percent, now);
    return false;
}

void TerminalProgress::draw(int percent, Clock::time_point now)
{
    percent = percent > 100 ? 100 : percent;
    const double elapsed = std::chrono::duration<double>(now - mStart).count();
    const int filled = percent * kBarWidth / 100;
    std::string bar(size_t(filled), '=');
    bar.resize(size_t(kBarWidth), ' ');
    std::string left = "?";
    if (percent > 0) left = formatDuration(elapsed * (100.0 - percent) / percent);
    const std::string what = mLabel.empty() ? mName : mLabel + ": " + mName;
    std::fprintf(mStream, "\r\033[K%s %3d%% [%s] %s elapsed, %s left", what.c_str(), percent, bar.c_str(),
        formatDuration(elapsed).c_str(), left.c_str());
    std::fflush(mStream);
    mLastDraw = now;
    mDrawn = true;
}

void TerminalProgress::installInterruptHandler()
{
    struct sigaction old {};
    if (::sigaction(SIGINT, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) return; // e.g. nohup, `&`
    struct sigaction sa {};
    sa.sa_handler = onInterrupt;
    sa.sa_flags = SA_RESTART; // reads and waits in flight go on; the flag is polled
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, nullptr);
}

bool TerminalProgress::interruptRequested() { return gInterruptRequests.load(std::memory_order_relaxed) != 0; }

} // namespace tool
} // namespace bccvdb

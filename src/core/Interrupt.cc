// Interrupt.cc: Progress, the bridge from bccvdb's passes to an OpenVDB-style interrupter.
#include <bccvdb/core/Interrupt.h>

#include <algorithm>

namespace bccvdb {

Progress::Progress(Interrupter* interrupter, const char* name)
    : mInterrupter(interrupter), mName(name ? name : "")
{
    if (mInterrupter) mInterrupter->start(mName.c_str()); // ours: lives as long as the operation
}

Progress::~Progress()
{
    // Also runs while an exception unwinds: a host's end() that throws must not terminate us.
    try {
        if (mInterrupter) mInterrupter->end();
    } catch (...) {
    }
}

void Progress::beginStage(double from, double to, std::uint64_t units)
{
    mFrom = std::clamp(from, 0.0, 1.0);
    mTo = std::clamp(to, mFrom, 1.0);
    mUnits = units;
    mDone.store(0, std::memory_order_relaxed);
    if (mInterrupter) poll(int(mFrom * 1000.0));
}

void Progress::advance(std::uint64_t units)
{
    if (!mInterrupter) return;
    const std::uint64_t done = mDone.fetch_add(units, std::memory_order_relaxed) + units;
    const double share = mUnits ? std::min(1.0, double(done) / double(mUnits)) : 1.0;
    const int permille = int((mFrom + (mTo - mFrom) * share) * 1000.0);
    if (permille > mPolledPermille.load(std::memory_order_relaxed)) poll(permille);
}

void Progress::finish()
{
    if (mInterrupter) poll(1000);
}

void Progress::check()
{
    if (mInterrupter) poll(-1);
}

void Progress::poll(int permille)
{
    if (mInterrupted.load(std::memory_order_relaxed)) throw InterruptedError(mName + " was interrupted");
    int percent = -1;
    if (permille >= 0) {
        // One poll per permille: the thread that moves the mark polls, the others go on.
        int seen = mPolledPermille.load(std::memory_order_relaxed);
        do {
            if (permille <= seen) return;
        } while (!mPolledPermille.compare_exchange_weak(seen, permille, std::memory_order_relaxed));
        percent = permille / 10;
    }
    if (mInterrupter->wasInterrupted(percent)) {
        mInterrupted.store(true, std::memory_order_relaxed);
        throw InterruptedError(mName + " was interrupted");
    }
}

} // namespace bccvdb

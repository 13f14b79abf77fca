// OutOfCoreSteps.h: what the out-of-core drivers (MeshVdbFile.cc, ResampleVdbFile.cc) share
// between their steps: a stopwatch that adds each step's seconds to the figure they report, and
// the return of what a step freed when a memory bound is set. Private to src/outofcore.
#pragma once

#include <bccvdb/core/MemoryBudget.h>

#include <chrono>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace bccvdb {
namespace outofcore_detail {

/// Adds the time it lives to a sum of seconds.
struct Stopwatch {
    double& sum;
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    explicit Stopwatch(double& s) : sum(s) {}
    ~Stopwatch() { sum += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
};

/// @brief Under a bound (max_memory=), which is checked against what the process holds (its
/// resident set), what a slab freed must go back: glibc keeps it otherwise. Without one it is
/// kept, for the next read's topology to reuse (faulting in fresh pages is slow).
inline void releaseFreedMemoryUnderBound()
{
#if defined(__GLIBC__)
    if (maxMemory() != 0) malloc_trim(0);
#endif
}

} // namespace outofcore_detail
} // namespace bccvdb

// Measurement.h: the one measurement harness of bccvdb's benchmarks and of the tool's -compare:
// medians of timed runs, peak resident memory of a call, bytes of leaves and meshes, and a
// plain-text table printer. Nothing here is timed in the unit tests (those would flake).
#pragma once

#include <bccvdb/core/PolygonMesh.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace bccvdb {

using MeasureClock = std::chrono::steady_clock;

/// Seconds (wall time, steady clock) since @a t0.
double secondsSince(MeasureClock::time_point t0);

/// Median of @a values (the mean of the middle two for an even count); 0 for none. Takes a copy,
/// which it sorts.
double median(std::vector<double> values);

/// @brief Median wall time of @a runs calls of @a fn, in seconds, after one untimed warm-up call
/// (@a fn runs runs + 1 times, on the calling thread; with runs ≤ 0 only the warm-up runs and
/// the result is 0). Exceptions from @a fn propagate.
double medianSeconds(int runs, const std::function<void()>& fn);

/// A field of /proc/self/status in KiB ("VmRSS:", "VmHWM:", colon included), or -1 where it is
/// missing (or there is no /proc).
long long procStatusKiB(const char* field);

/// @brief Growth of the peak resident set during @a fn, in MiB: VmHWM after @a fn minus VmRSS
/// before it, with the high-water mark reset through /proc/self/clear_refs (after malloc_trim,
/// so freed memory does not count). Negative where the kernel does not offer the reset. Coarse
/// (pages, allocator caching) but it sees every allocation, TBB's and OpenVDB's included.
/// @note Process-wide: the reset and the high-water mark cover every thread, so nothing else
///       should run meanwhile; not thread-safe with other measurements. Exceptions from @a fn
///       propagate.
double peakResidentGrowthMiB(const std::function<void()>& fn);

/// Bytes of the leaf buffers a mesher reads from @a tree: values and value masks (leaves only,
/// not the internal nodes).
template<typename TreeT>
std::uint64_t leafBytes(const TreeT& tree)
{
    using LeafT = typename TreeT::LeafNodeType;
    return tree.leafCount() *
           (LeafT::SIZE * sizeof(typename TreeT::ValueType) + sizeof(typename LeafT::NodeMaskType));
}

/// Bytes of a mesh's arrays: points·12 + triangles·12 + quads·16 (sizes, not capacities).
std::uint64_t meshBytes(const PolygonMesh& mesh);

/// @brief A plain-text table: a header row and data rows of preformatted cells, printed with
/// every column as wide as its widest cell (the first column left-aligned, the others right),
/// columns two spaces apart, trailing spaces trimmed. Not thread-safe while rows are added.
class TextTable
{
public:
    explicit TextTable(std::vector<std::string> header) : mHeader(std::move(header)) {}
    /// Add a row (as many cells as the header; missing cells print empty).
    void add(std::vector<std::string> row) { mRows.push_back(std::move(row)); }
    /// The table, one line per row, each ending in a newline.
    std::string str() const;
    /// Write str() to @a out.
    void print(std::FILE* out = stdout) const { std::fputs(str().c_str(), out); }

    /// printf-style formatting of one cell, e.g. TextTable::cell("%.2f", ratio); at most 255
    /// characters (longer output is cut).
    static std::string cell(const char* format, ...) __attribute__((format(printf, 1, 2)));

private:
    std::vector<std::string> mHeader;
    std::vector<std::vector<std::string>> mRows;
};

} // namespace bccvdb

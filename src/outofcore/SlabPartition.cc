// SlabPartition.cc: slabs along x balanced by leaves (SlabPartition.h).
#include <bccvdb/outofcore/SlabPartition.h>

#include <algorithm>
#include <map>

namespace bccvdb {

double SlabPartition::imbalance() const
{
    std::uint64_t total = 0, most = 0;
    for (std::uint64_t l : leaves) {
        total += l;
        most = std::max(most, l);
    }
    if (total == 0 || leaves.empty()) return 0.0;
    return double(most) * double(leaves.size()) / double(total);
}

SlabPartition partitionColumns(const std::vector<std::pair<int, std::uint64_t>>& columns,
    std::int64_t beginBlock, std::int64_t endBlock, int parts)
{
    if (parts < 1) OPENVDB_THROW(openvdb::ValueError, "a volume is cut into 1 or more slabs, not " << parts);
    if (endBlock <= beginBlock) OPENVDB_THROW(openvdb::ValueError, "there are no block columns to cut into slabs");
    // Running sums at each column plane that holds leaves: sums[i] leaves lie below plane at[i].
    std::vector<std::int64_t> at = {beginBlock};
    std::vector<std::uint64_t> sums = {0};
    for (const auto& [bx, n] : columns) {
        if (bx < beginBlock || bx >= endBlock || n == 0) continue;
        if (at.back() != bx) {
            at.push_back(bx);
            sums.push_back(sums.back());
        }
        at.push_back(bx + 1);
        sums.push_back(sums.back() + n);
    }
    const std::uint64_t total = sums.back();
    const size_t last = sums.size() - 1;
    SlabPartition p;
    p.begins.push_back(beginBlock * 8);
    // The least bound on a part's leaves that some cut into @a parts runs meets (binary search:
    // greedy packing from the left says whether a bound can be met), then cuts that meet it,
    // each as near to where the running sum reaches r/parts of the total as the bound allows.
    std::uint64_t widest = 0;
    for (size_t k = 1; k <= last; ++k) widest = std::max(widest, sums[k] - sums[k - 1]);
    // The last plane whose sum is at most @a limit.
    auto lastWithin = [&](std::uint64_t limit) {
        return size_t(std::upper_bound(sums.begin(), sums.end(), limit) - sums.begin()) - 1;
    };
    auto partsNeeded = [&](std::uint64_t bound) {
        std::uint64_t n = 0;
        for (size_t i = 0; sums[i] < total; ++n) i = lastWithin(sums[i] + bound);
        return n;
    };
    std::uint64_t lo = widest, hi = std::max(widest, total);
    while (lo < hi) {
        const std::uint64_t mid = lo + (hi - lo) / 2;
        if (partsNeeded(mid) <= std::uint64_t(parts)) hi = mid;
        else lo = mid + 1;
    }
    const std::uint64_t bound = lo;
    // fromRight[k]: the first plane from which the rest fits in k parts under the bound (packing
    // from the right end, which leaves the most room before it).
    std::vector<size_t> fromRight(size_t(parts) + 1, last);
    for (int k = 1; k <= parts; ++k) {
        const size_t j = fromRight[size_t(k) - 1];
        const std::uint64_t need = sums[j] > bound ? sums[j] - bound : 0;
        fromRight[size_t(k)] = size_t(std::lower_bound(sums.begin(), sums.end(), need) - sums.begin());
    }
    size_t i = 0, prev = 0;
    for (int r = 1; r < parts; ++r) {
        // The plane whose running sum is nearest to r/parts of the total (ties: the lower one;
        // of planes with one sum, the first) ...
        const long double target = (long double)total * r / parts;
        while (i + 1 < sums.size() && (long double)sums[i + 1] < target) ++i;
        size_t best = i;
        if (i + 1 < sums.size() && (long double)sums[i + 1] - target < target - (long double)sums[i]) best = i + 1;
        while (best > 0 && sums[best - 1] == sums[best]) --best;
        // ... within what the bound allows: this part at most the bound, the rest in the parts left.
        const size_t most = lastWithin(sums[prev] + bound);
        const size_t least = std::max(prev, fromRight[size_t(parts - r)]);
        best = std::max(least, std::min(best, most));
        best = std::max(best, prev);
        p.begins.push_back(total == 0 ? beginBlock * 8 : at[best] * 8);
        prev = best;
    }
    p.begins.push_back(endBlock * 8);
    // The leaves of each part, from the same sums.
    auto below = [&](std::int64_t x) {
        const std::int64_t bx = x / 8;
        const size_t k = size_t(std::upper_bound(at.begin(), at.end(), bx) - at.begin());
        return k == 0 ? std::uint64_t(0) : sums[k - 1];
    };
    for (int r = 0; r < parts; ++r) p.leaves.push_back(below(p.begins[size_t(r) + 1]) - below(p.begins[size_t(r)]));
    return p;
}

SlabPartition partitionSlabs(const VdbSlabReader::Volume& v, const openvdb::CoordBBox& domain, int parts)
{
    std::map<int, std::uint64_t> sum;
    for (int l = 0; l < 2; ++l) {
        for (const auto& [bx, n] : v.leafColumns[l]) sum[bx] += n;
    }
    const std::vector<std::pair<int, std::uint64_t>> columns(sum.begin(), sum.end());
    if (domain.empty()) OPENVDB_THROW(openvdb::ValueError, "'" << v.name << "' is empty: there is nothing to cut into slabs");
    const std::int64_t begin = std::int64_t(domain.min().x()) >> 3;
    const std::int64_t end = (std::int64_t(domain.max().x()) >> 3) + 1;
    return partitionColumns(columns, begin, end, parts);
}

} // namespace bccvdb

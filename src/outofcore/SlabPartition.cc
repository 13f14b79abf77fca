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
    SlabPartition p;
    p.begins.push_back(beginBlock * 8);
    size_t i = 0;
    for (int r = 1; r < parts; ++r) {
        // The plane whose running sum is nearest to r/parts of the total (ties: the lower one;
        // of planes with one sum, the first), never below the previous cut.
        const long double target = (long double)total * r / parts;
        while (i + 1 < sums.size() && (long double)sums[i + 1] < target) ++i;
        size_t best = i;
        if (i + 1 < sums.size() && (long double)sums[i + 1] - target < target - (long double)sums[i]) best = i + 1;
        while (best > 0 && sums[best - 1] == sums[best]) --best;
        const std::int64_t plane = std::max(at[best] * 8, p.begins.back());
        p.begins.push_back(total == 0 ? beginBlock * 8 : plane);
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

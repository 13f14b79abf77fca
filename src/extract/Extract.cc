// Extract.cc: the sparse, output-sensitive isosurface extractor shared by every method.
//
// Passes, in the spirit of VTK's Flying Edges (the heavy passes are parallel over blocks, and
// the output arrays are allocated once, at their exact size):
//   1. scan (CellBlocks.h): per leaf of each lattice, the range of all its values (active or
//      not, since cells read inactive values too) and the bit of every sample that lies below
//      the isovalue; non-finite values are refused here. The candidate blocks and their
//      neighbours; a block is visited when its neighbourhood's range straddles the isovalue.
//   2. count: per visited block, classify its cells 10 anchors at a time with bit operations
//      on rows of below/active bits, count its triangles, and mark the lattice edges it *owns*
//      (whose canonical sample lies in the block) that any visited block's cells use: the
//      cells of the neighbouring anchors are classified too, so no block needs another's
//      results and nothing is stored but the owned edges' ids.
//   (check: the counts are exact, so the mesh's bytes are checked against the memory bound
//    here, before the output is allocated: MemoryBudget.h. Every table above is checked the
//    same way where it is allocated, from its own element sizes.)
//   3. number: points are numbered block by block (blocks in key order, i.e. (x, y, z) of
//      their origins), and within a block in the order of (x, y, z, slot) of its owned edges,
//      so a prefix sum over the blocks' counts gives every point its index. The owned edge ids
//      the count pass left in per-thread pools are copied into one array in that same order,
//      so a point's index is its block's base plus its position there, and the pools are freed
//      before the output arrays are allocated once, at their exact size.
//   4. generate: per visited block, write its owned points and its triangles, whose corners
//      are looked up in the owning block's ids. Points and triangles land where the numbering
//      says, so the output is identical for any thread count.
#include "CellBlocks.h"
#include "RegionKeys.h"
#include "SampleSnap.h"
#include "SampleWeld.h"

#include <bccvdb/core/Gradient.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/extract/Region.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

#include <memory>
#include <type_traits>

namespace bccvdb {

namespace {

using namespace detail;

constexpr int kExt = 12;                       // mask window: samples at block origin -2 .. +9
constexpr int kRows = kExt * kExt;             // (x, y) rows of the window, per lattice
constexpr std::uint32_t kAnchorBits = 0x3FF;   // anchors z = -1 .. 8 (bit j is z = j - 1)
constexpr std::uint32_t kInteriorBits = 0x1FE; // anchors z = 0 .. 7
constexpr int kRowIds = kBlock * kSlots;       // owned edge ids per (x, y) row: z·14 + slot
constexpr int kOwnedIds = kBlock * kBlock * kRowIds; // 7168
constexpr int kNearIds = 10 * 10 * 10 * kSlots;      // edges at block coordinates -1 .. 8
constexpr int kMaxCells = 16;
constexpr std::uint32_t kNoPoint = SampleGroups::kNone;
constexpr int kWarpSamples = 2 * 10 * 10 * 10; // both lattices' samples at block coordinates -1 .. 8

/// A sample's warp under snapping's cut-point rule (SampleSnap.h): its nearest violating
/// crossing and that crossing's position, or none.
struct SampleWarp {
    std::uint32_t nearest;
    openvdb::Vec3s position;
};

/// The set bits of @a v. (Bit arithmetic rather than __builtin_popcount, which without -mpopcnt,
/// as this portable build is, calls libgcc's __popcountdi2: 2-3% of an extraction's time, in the
/// count pass's statistics.)
inline int popcount(std::uint32_t v)
{
    v = v - ((v >> 1) & 0x55555555u);
    v = (v & 0x33333333u) + ((v >> 2) & 0x33333333u);
    return int((((v + (v >> 4)) & 0x0F0F0F0Fu) * 0x01010101u) >> 24);
}
inline int lowestBit(std::uint32_t v) { return __builtin_ctz(v); }

/// Id of an owned edge: canonical sample (x, y, z) in [0, 8)³ of the block, and slot.
inline int ownedId(int x, int y, int z, int slot) { return ((x * kBlock + y) * kBlock + z) * kSlots + slot; }
/// Id of an edge whose canonical sample lies at block coordinates in [-1, 8]³.
inline int nearId(int x, int y, int z, int slot)
{
    return (((x + 1) * 10 + (y + 1)) * 10 + (z + 1)) * kSlots + slot;
}
inline bool inBlock(int x, int y, int z)
{
    return unsigned(x) < unsigned(kBlock) && unsigned(y) < unsigned(kBlock) && unsigned(z) < unsigned(kBlock);
}
inline int side(int v) { return v < 0 ? -1 : (v >= kBlock ? 1 : 0); }

struct FastEdge {
    std::int8_t ox = 0, oy = 0, oz = 0; // canonical sample's offset from the anchor
    std::uint8_t slot = 0;
};

/// A cell prepared for the row masks: where each vertex's bits are, and its edges' keys.
struct FastCell {
    int nv = 0;
    int rowOff[8] = {}; // lattice·kRows + dx·kExt + dy
    int shift[8] = {};  // dz + 1
    int lattice[8] = {};
    Coord offset[8];
    std::uint32_t primaryVertices = 0;
    bool centre = false;
    bool centreChangesEdges = false; // the centre bit changes which edges carry points
    const CaseTable* table = nullptr;
    std::vector<FastEdge> edges;
    std::vector<std::uint32_t> usedEdges; // per case: the table edges its triangles use
    /// Per axis: the edges an anchor just below (index 0) or just above (index 1) the block can
    /// make the block own (canonical offset +1, or -1, along that axis).
    std::uint32_t sideEdges[3][2] = {};
    std::uint32_t allEdges = 0;

    std::uint32_t relevant(int sx, int sy) const
    {
        std::uint32_t m = allEdges;
        if (sx) m &= sideEdges[0][sx > 0];
        if (sy) m &= sideEdges[1][sy > 0];
        return m;
    }
};

std::vector<FastCell> prepareFastCells(const MethodCells& mc)
{
    std::vector<FastCell> out;
    for (size_t c = 0; c < mc.cells.size(); ++c) {
        const CellDefinition& def = mc.cells[c];
        FastCell fc;
        fc.nv = int(def.vertices.size());
        fc.table = &mc.tables[c];
        fc.centre = def.centreVertex;
        if (fc.nv > 8 || fc.table->edges.size() > 32) {
            OPENVDB_THROW(openvdb::ValueError, "cell " + def.name + " is too large for the extractor");
        }
        for (int i = 0; i < fc.nv; ++i) {
            const Sample& s = def.vertices[size_t(i)];
            for (int a = 0; a < 3; ++a) {
                if (s.ijk[a] < -1 || s.ijk[a] > 1) {
                    OPENVDB_THROW(openvdb::ValueError, "cell " + def.name + " reaches beyond one sample");
                }
            }
            fc.lattice[i] = s.lattice == Lattice::Primary ? 0 : 1;
            fc.offset[i] = s.ijk;
            fc.rowOff[i] = fc.lattice[i] * kRows + s.ijk.x() * kExt + s.ijk.y();
            fc.shift[i] = s.ijk.z() + 1;
            if (s.lattice == Lattice::Primary) fc.primaryVertices |= 1u << i;
        }
        for (const auto& e : fc.table->edges) {
            FastEdge fe;
            int a = e[0], b = e[1];
            const Sample& sa = def.vertices[size_t(a)];
            const Sample& sb = def.vertices[size_t(b)];
            if (sa.lattice == sb.lattice) {
                if (sb.ijk < sa.ijk) std::swap(a, b);
                const Coord d = def.vertices[size_t(b)].ijk - def.vertices[size_t(a)].ijk;
                const int axis = d.x() ? 0 : (d.y() ? 1 : 2);
                if (std::abs(d.x()) + std::abs(d.y()) + std::abs(d.z()) != 1 || d[axis] != 1) {
                    OPENVDB_THROW(openvdb::ValueError, "cell " + def.name + " has an edge that is no lattice edge");
                }
                fe.slot = std::uint8_t((sa.lattice == Lattice::Primary ? 0 : 3) + axis);
            } else {
                if (sa.lattice == Lattice::Secondary) std::swap(a, b);
                const Coord d = def.vertices[size_t(a)].ijk - def.vertices[size_t(b)].ijk;
                for (int k = 0; k < 3; ++k) {
                    if (d[k] < 0 || d[k] > 1) {
                        OPENVDB_THROW(openvdb::ValueError, "cell " + def.name + " has an edge that is no lattice edge");
                    }
                }
                fe.slot = std::uint8_t(6 + d.x() + 2 * d.y() + 4 * d.z());
            }
            const Coord& o = def.vertices[size_t(a)].ijk;
            fe.ox = std::int8_t(o.x());
            fe.oy = std::int8_t(o.y());
            fe.oz = std::int8_t(o.z());
            const std::uint32_t bit = 1u << fc.edges.size();
            fc.allEdges |= bit;
            for (int axis = 0; axis < 3; ++axis) {
                if (o[axis] == 1) fc.sideEdges[axis][0] |= bit;
                if (o[axis] == -1) fc.sideEdges[axis][1] |= bit;
            }
            fc.edges.push_back(fe);
        }
        const int cases = fc.table->caseCount();
        fc.usedEdges.assign(size_t(cases), 0);
        for (int k = 0; k < cases; ++k) {
            for (std::uint32_t t = fc.table->caseOffsets[k]; t < fc.table->caseOffsets[k + 1]; ++t) {
                for (int v = 0; v < 3; ++v) fc.usedEdges[size_t(k)] |= 1u << fc.table->triangles[t][v];
            }
        }
        if (fc.centre) {
            const int real = 1 << fc.nv;
            for (int k = 0; k < real && k + real < cases; ++k) {
                if (fc.usedEdges[size_t(k)] != fc.usedEdges[size_t(k + real)]) fc.centreChangesEdges = true;
            }
        }
        out.push_back(std::move(fc));
    }
    if (out.size() > size_t(kMaxCells)) OPENVDB_THROW(openvdb::ValueError, "too many cells per anchor");
    for (const FastCell& fc : out) {
        if (fc.nv != out.front().nv) OPENVDB_THROW(openvdb::ValueError, "cells of one method differ in size");
    }
    return out;
}

/// An owned edge id (Extract.cc's ownedId) within its (x, y) row: z·14 + slot, under 112, so
/// that one byte holds it; the row comes from the owner's row offsets.
using RowId = std::uint8_t;
static_assert(kRowIds <= 256, "a row's edge ids fit in a byte");

/// Storage for the owned edge ids of many blocks, per thread, in chunks that never move.
class IdPool
{
public:
    const RowId* store(const std::vector<RowId>& ids)
    {
        if (ids.empty()) return nullptr;
        if (mUsed + ids.size() > mSize) {
            mSize = std::max(std::min(mSize * 2, size_t(1) << 24), ids.size());
            mChunks.emplace_back(new RowId[mSize]);
            adviseHugePages(mChunks.back().get(), mSize * sizeof(RowId));
            mUsed = 0;
        }
        RowId* out = mChunks.back().get() + mUsed;
        std::copy(ids.begin(), ids.end(), out);
        mUsed += ids.size();
        return out;
    }

private:
    std::vector<std::unique_ptr<RowId[]>> mChunks;
    size_t mSize = size_t(1) << 16, mUsed = size_t(1) << 16; // the first chunk holds 2^17 ids (128 KiB), then doubling
};

/// What the count pass leaves for the blocks that own points, one entry per owner.
struct Owners {
    std::vector<const RowId*> poolIds;           ///< owned edge ids, ascending, in the pools (count pass)
    Buffer<std::uint16_t> rowOffset;             ///< 65 per owner: ids of row r (x·8 + y)
    std::vector<std::uint32_t> triangles;
    std::vector<std::uint32_t> foreignDirections; ///< neighbours owning this block's corners
    std::vector<std::uint32_t> cellsVisited, cellsIntersected;
    // Numbering (after the count): every owner's ids in one array, owner by owner.
    std::vector<std::uint32_t> pointBase;        ///< per owner + 1: index of its first point
    Buffer<RowId> ids;                           ///< owner o's ids at pointBase[o] .. pointBase[o + 1]

    /// Bytes per owner of the tables above (the ids are counted when they are gathered).
    static constexpr std::uint64_t kBytesPerOwner =
        sizeof(const RowId*) + 65 * sizeof(std::uint16_t) + 5 * sizeof(std::uint32_t);

    void resize(size_t n, const std::string& purpose)
    {
        checkAllocation(saturatingMul(n, kBytesPerOwner),
            purpose + " (the extractor's tables of " + std::to_string(n) + " blocks)");
        poolIds.assign(n, nullptr);
        rowOffset.allocate(n * 65); // written in full by the count pass
        triangles.assign(n, 0);
        foreignDirections.assign(n, 0);
        cellsVisited.assign(n, 0);
        cellsIntersected.assign(n, 0);
        pointBase.clear();
    }
    const std::uint16_t* rows(size_t o) const { return rowOffset.data() + o * 65; }
    const RowId* idsOf(size_t o) const { return ids.data() + pointBase[o]; }
};

template<typename TreeT>
struct Extractor {
    using Scan = BlockScan<TreeT>;
    using RegionT = typename Scan::RegionT;
    using Accessor = typename Scan::Accessor;

    struct Scratch {
        std::uint32_t rows[2 * kRows]; // per lattice row: below bits | active bits << 16
        std::uint32_t possible[10 * 12]; // per anchor row (x+1)·12 + y+1: anchors that may straddle
        RegionT regions[2][27];
        std::uint64_t owned[kOwnedIds / 64];
        std::uint32_t ownGlobal[kOwnedIds];
        std::uint32_t nearGlobal[kNearIds];
        std::uint32_t nearStamp[kNearIds];
        std::uint32_t stamp = 0;
        std::vector<RowId> ids;
        // Snapping (warpOf()): which owned edges are this block's points, and the warps of the
        // samples at block coordinates -1 .. 8 of both lattices, each valid at the stamp.
        std::uint32_t pointStamp[kOwnedIds];
        std::uint32_t warpStamp[kWarpSamples];
        SampleWarp warps[kWarpSamples];
        Scratch() { clearStamps(); }
        void clearStamps()
        {
            std::fill(std::begin(nearStamp), std::end(nearStamp), 0u);
            std::fill(std::begin(pointStamp), std::end(pointStamp), 0u);
            std::fill(std::begin(warpStamp), std::end(warpStamp), 0u);
        }
    };

    /// Below bits and meshed/straddling anchors of one cell along one anchor row.
    struct RowCase {
        std::uint32_t bits[8];
        std::uint32_t meshed, straddle;
    };

    const Scan& scan;
    const openvdb::math::Transform& xform;
    const double iso;
    const Boundary boundary;
    const std::vector<FastCell>& cells;
    const int numLattices;
    bool countVisited = true; ///< count the meshed cells (only for the statistics)

    // Owners: the visited blocks, plus (rarely) blocks that only own points of neighbours.
    std::vector<BlockKey> ownerKeys;
    std::vector<std::int64_t> ownerCandidate; // candidate index, or -1
    std::vector<std::uint8_t> ownerVisited;
    std::vector<std::int32_t> ownerOfCandidate; // when every owner is a candidate
    NeighbourColumns ownerNb; // otherwise
    Owners owners;

    tbb::enumerable_thread_specific<std::unique_ptr<Scratch>> scratch;
    tbb::enumerable_thread_specific<IdPool> pools;
    /// Points the generate pass put exactly on a sample (SampleWeld.h), per thread.
    tbb::enumerable_thread_specific<std::vector<SamplePoint>> samplePoints;
    bool recordSamplePoints = true;
    /// Where the generate pass puts each point's warp when it snaps (SampleSnap.h), or null.
    WarpTargets* warping = nullptr;
    double snapFraction = 0.0; ///< ExtractionOptions::snap, when warping
    /// The crossings exactly at their warped sample and where they go if its merge is undone,
    /// per thread.
    tbb::enumerable_thread_specific<std::vector<WarpTargets::Apart>> exactAtSample;
    std::uint32_t usedSlots = 0; ///< the edge slots the cells use (bit slot)
    /// By lattice, which of a sample's 14 edges the cells use, in findWarp()'s bits (+x, -x, +y,
    /// -y, +z, -z along the lattice's axis slots, then the 8 diagonal slots).
    std::uint32_t usedEdgesOf[2] = {0, 0};

    // A region (Region.h, docs/regions.md): only the cells anchored in regionBox are counted
    // and generated. Without one (the whole volume) the passes run their kRegion = false
    // instantiations, which are the code without any of this.
    bool hasRegion = false;
    openvdb::CoordBBox regionBox;           ///< the anchors, clamped to the index range
    bool regionWeld = false;                ///< record points exactly on samples (weld at merge)
    double regionSnap = 0.0;                ///< ExtractionOptions::snap (snap at merge)
    std::uint64_t* regionPointKeys = nullptr; ///< by point: regionEdgeKey()
    std::uint64_t* regionAnchors = nullptr;   ///< by triangle: regionAnchorKey()
    tbb::enumerable_thread_specific<std::vector<RegionSamplePoint>> regionSamples;

    /// The region as one block sees it, in block coordinates: which anchors of the block's
    /// window (-1 .. 8, bit a + 1, as kAnchorBits) lie in the box, and which lie within one
    /// index of the box's part of the block (their cells may use an edge the block owns in the
    /// box, which the region owns: docs/regions.md).
    struct RegionRows {
        std::uint32_t in[3] = {0, 0, 0}, near[3] = {0, 0, 0};
        int lo[3] = {0, 0, 0}, hi[3] = {-1, -1, -1}; ///< the box, clamped to [-2, 10]

        static std::uint32_t bits(int a, int b)
        {
            a = std::max(a, -1);
            b = std::min(b, kBlock);
            return a > b ? 0u : ((1u << (b - a + 1)) - 1u) << (a + 1);
        }
        std::uint32_t box(int ax, int ay) const
        {
            return (in[0] >> (ax + 1) & in[1] >> (ay + 1) & 1u) ? in[2] : 0u;
        }
        std::uint32_t nearBox(int ax, int ay) const
        {
            return (near[0] >> (ax + 1) & near[1] >> (ay + 1) & 1u) ? near[2] : 0u;
        }
        bool contains(int x, int y, int z) const
        {
            return x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1] && z >= lo[2] && z <= hi[2];
        }
    };

    RegionRows regionRows(const Coord& origin) const
    {
        RegionRows r;
        bool overlaps = true;
        for (int a = 0; a < 3; ++a) {
            r.lo[a] = std::max(regionBox.min()[a] - origin[a], -2);
            r.hi[a] = std::min(regionBox.max()[a] - origin[a], kBlock + 2);
            r.in[a] = RegionRows::bits(r.lo[a], r.hi[a]);
            overlaps = overlaps && std::max(r.lo[a], 0) <= std::min(r.hi[a], kBlock - 1);
        }
        for (int a = 0; overlaps && a < 3; ++a) {
            r.near[a] = RegionRows::bits(std::max(r.lo[a], 0) - 1, std::min(r.hi[a], kBlock - 1) + 1);
        }
        return r;
    }

    Extractor(const Scan& s, const openvdb::math::Transform& x, double isovalue, Boundary b,
        const std::vector<FastCell>& c)
        : scan(s), xform(x), iso(isovalue), boundary(b), cells(c), numLattices(s.numLattices)
    {
        for (const FastCell& cell : cells) {
            for (const FastEdge& e : cell.edges) usedSlots |= 1u << e.slot;
        }
        for (int l = 0; l < 2; ++l) {
            for (int n = 0; n < 14; ++n) {
                const int slot = n < 6 ? (l == 0 ? 0 : 3) + n / 2 : n;
                if (usedSlots >> slot & 1u) usedEdgesOf[l] |= 1u << n;
            }
        }
    }

    Scratch& local()
    {
        auto& p = scratch.local();
        if (!p) p.reset(new Scratch);
        return *p;
    }

    std::int32_t neighbour(size_t o, int d) const
    {
        if (!ownerNb.empty()) return ownerNb.find(ownerKeys, o, d);
        const std::int32_t n = scan.nb.find(scan.keys, size_t(ownerCandidate[o]), d);
        return n >= 0 ? ownerOfCandidate[size_t(n)] : -1;
    }

    // -----------------------------------------------------------------------------------------
    // Row masks: bit w of row (wx, wy) of lattice l is the sample at block coordinates
    // (wx - 2, wy - 2, w - 2); bits 16 + w say whether it is active.

    void buildMasks(Scratch& s) const
    {
        for (int l = 0; l < numLattices; ++l) {
            for (int rx = 0; rx < 3; ++rx) {
                const int x0 = rx == 0 ? 6 : 0, x1 = rx == 2 ? 2 : 8; // leaf-local x range
                for (int lx = x0; lx < x1; ++lx) {
                    const int wx = (rx - 1) * 8 + lx + 2;
                    std::uint32_t* row = s.rows + l * kRows + wx * kExt;
                    for (int ry = 0; ry < 3; ++ry) {
                        const RegionT* reg = &s.regions[l][rx * 9 + ry * 3];
                        buildRowMasks(reg[0].bits, reg[1].bits, reg[2].bits, lx, ry, row);
                    }
                }
            }
        }
    }

    /// The rows (wx, ·) of one region column (ry): bytes y of word x of the three regions
    /// along z give window bits 0-1 (z = 6, 7 below), 2-9 and 10-11 (z = 0, 1 above).
    static void buildRowMasks(const LeafBits* b0, const LeafBits* b1, const LeafBits* b2, int lx,
        int ry, std::uint32_t* row)
    {
#if defined(__SSE2__) && defined(__x86_64__)
        const __m128i zero = _mm_setzero_si128(), three = _mm_set1_epi16(3);
        auto lanes = [&](std::uint64_t w) {
            return _mm_unpacklo_epi8(_mm_cvtsi64_si128(static_cast<long long>(w)), zero);
        };
        auto combine = [&](__m128i z0, __m128i z1, __m128i z2) {
            return _mm_or_si128(_mm_or_si128(_mm_srli_epi16(z0, 6), _mm_slli_epi16(z1, 2)),
                _mm_slli_epi16(_mm_and_si128(z2, three), 10));
        };
        const __m128i below = combine(lanes(b0->below[lx]), lanes(b1->below[lx]), lanes(b2->below[lx]));
        const __m128i active = combine(lanes(b0->active[lx]), lanes(b1->active[lx]), lanes(b2->active[lx]));
        const __m128i lo = _mm_unpacklo_epi16(below, active); // y = 0 .. 3
        const __m128i hi = _mm_unpackhi_epi16(below, active); // y = 4 .. 7
        if (ry == 0) {
            _mm_storel_epi64(reinterpret_cast<__m128i*>(row), _mm_srli_si128(hi, 8)); // y = 6, 7
        } else if (ry == 1) {
            _mm_storeu_si128(reinterpret_cast<__m128i*>(row + 2), lo);
            _mm_storeu_si128(reinterpret_cast<__m128i*>(row + 6), hi);
        } else {
            _mm_storel_epi64(reinterpret_cast<__m128i*>(row + 10), lo); // y = 0, 1
        }
#else
        const int y0 = ry == 0 ? 6 : 0, y1 = ry == 2 ? 2 : 8;
        const LeafBits* reg[3] = {b0, b1, b2};
        for (int ly = y0; ly < y1; ++ly) {
            std::uint32_t r = 0;
            for (int rz = 0; rz < 3; ++rz) {
                const std::uint32_t b = std::uint32_t(reg[rz]->below[lx] >> (ly * 8)) & 0xFF;
                const std::uint32_t a = std::uint32_t(reg[rz]->active[lx] >> (ly * 8)) & 0xFF;
                const std::uint32_t both = b | a << 16;
                if (rz == 0) r |= (both >> 6) & 0x30003u;
                else if (rz == 1) r |= both << 2;
                else r |= (both & 0x30003u) << 10;
            }
            row[(ry - 1) * 8 + ly + 2] = r;
        }
#endif
    }

    /// Which anchors of each row could have a straddling cell: some sample they can read (in
    /// the 3×3×3 samples around them, on either lattice) lies below and some does not. A row
    /// without any is skipped; the test is exact for no cell and cheap for all of them.
    void buildPossible(Scratch& s) const
    {
        // z: anchor bit j reads sample bits j .. j + 2; then y and x: three rows each.
        alignas(16) std::uint32_t anyY[kExt][12], allY[kExt][12];
#if defined(__SSE2__) && defined(__x86_64__)
        const __m128i low12 = _mm_set1_epi32(0xFFF);
        for (int wx = 0; wx < kExt; ++wx) {
            alignas(16) std::uint32_t zAny[16] = {}, zAll[16] = {};
            for (int q = 0; q < 3; ++q) {
                __m128i a = _mm_setzero_si128(), b = _mm_set1_epi32(-1);
                for (int l = 0; l < numLattices; ++l) {
                    const __m128i r = _mm_and_si128(
                        _mm_loadu_si128(reinterpret_cast<const __m128i*>(s.rows + l * kRows + wx * kExt + 4 * q)), low12);
                    const __m128i r1 = _mm_srli_epi32(r, 1), r2 = _mm_srli_epi32(r, 2);
                    a = _mm_or_si128(a, _mm_or_si128(r, _mm_or_si128(r1, r2)));
                    b = _mm_and_si128(b, _mm_and_si128(r, _mm_and_si128(r1, r2)));
                }
                _mm_store_si128(reinterpret_cast<__m128i*>(zAny + 4 * q), a);
                _mm_store_si128(reinterpret_cast<__m128i*>(zAll + 4 * q), b);
            }
            for (int q = 0; q < 3; ++q) { // anchor y = ay - 1 reads window rows ay .. ay + 2
                const std::uint32_t* za = zAny + 4 * q;
                const std::uint32_t* zb = zAll + 4 * q;
                auto ld = [](const std::uint32_t* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); };
                _mm_store_si128(reinterpret_cast<__m128i*>(&anyY[wx][4 * q]),
                    _mm_or_si128(ld(za), _mm_or_si128(ld(za + 1), ld(za + 2))));
                _mm_store_si128(reinterpret_cast<__m128i*>(&allY[wx][4 * q]),
                    _mm_and_si128(ld(zb), _mm_and_si128(ld(zb + 1), ld(zb + 2))));
            }
        }
        const __m128i anchors = _mm_set1_epi32(int(kAnchorBits));
        for (int ax = 0; ax < 10; ++ax) {
            for (int q = 0; q < 3; ++q) {
                auto ld = [&](std::uint32_t (*m)[12], int x) {
                    return _mm_load_si128(reinterpret_cast<const __m128i*>(&m[x][4 * q]));
                };
                const __m128i a = _mm_or_si128(ld(anyY, ax), _mm_or_si128(ld(anyY, ax + 1), ld(anyY, ax + 2)));
                const __m128i b = _mm_and_si128(ld(allY, ax), _mm_and_si128(ld(allY, ax + 1), ld(allY, ax + 2)));
                _mm_storeu_si128(reinterpret_cast<__m128i*>(s.possible + ax * 12 + 4 * q),
                    _mm_and_si128(_mm_andnot_si128(b, a), anchors));
            }
        }
#else
        for (int wx = 0; wx < kExt; ++wx) {
            std::uint32_t zAny[16] = {}, zAll[16] = {};
            for (int wy = 0; wy < kExt; ++wy) {
                std::uint32_t a = 0, b = ~0u;
                for (int l = 0; l < numLattices; ++l) {
                    const std::uint32_t r = s.rows[l * kRows + wx * kExt + wy] & 0xFFF;
                    a |= r | r >> 1 | r >> 2;
                    b &= r & r >> 1 & r >> 2;
                }
                zAny[wy] = a;
                zAll[wy] = b;
            }
            for (int ay = 0; ay < 12; ++ay) { // anchor y = ay - 1 reads window rows ay .. ay + 2
                anyY[wx][ay] = zAny[ay] | zAny[ay + 1] | zAny[ay + 2];
                allY[wx][ay] = zAll[ay] & zAll[ay + 1] & zAll[ay + 2];
            }
        }
        for (int ax = 0; ax < 10; ++ax) {
            for (int ay = 0; ay < 12; ++ay) {
                const std::uint32_t a = anyY[ax][ay] | anyY[ax + 1][ay] | anyY[ax + 2][ay];
                const std::uint32_t b = allY[ax][ay] & allY[ax + 1][ay] & allY[ax + 2][ay];
                s.possible[ax * 12 + ay] = a & ~b & kAnchorBits;
            }
        }
#endif
    }

    /// Value of the sample of lattice @a l at block coordinates (x, y, z), each in [-8, 15].
    float value(const Scratch& s, int l, int x, int y, int z) const
    {
        return s.regions[l][Scan::regionOf(x, y, z)].value((x & 7) << 6 | (y & 7) << 3 | (z & 7));
    }

    template<int NV>
    void classify(const Scratch& s, const FastCell& cell, int rowBase, RowCase& rc) const
    {
        std::uint32_t any = 0, all = kAnchorBits, anyOn = 0, allOn = kAnchorBits, primaryOn = kAnchorBits;
        for (int i = 0; i < NV; ++i) {
            const std::uint32_t r = s.rows[rowBase + cell.rowOff[i]] >> cell.shift[i];
            const std::uint32_t b = r & 0xFFFF, a = r >> 16;
            rc.bits[i] = b;
            any |= b;
            all &= b;
            anyOn |= a;
            allOn &= a;
            if (cell.primaryVertices >> i & 1) primaryOn &= a;
        }
        std::uint32_t meshed = 0;
        switch (boundary) {
        case Boundary::Active: meshed = anyOn; break;
        case Boundary::AllActive: meshed = allOn; break;
        case Boundary::AllPrimaryActive: meshed = primaryOn; break;
        }
        rc.meshed = meshed & kAnchorBits;
        rc.straddle = any & ~all & rc.meshed;
    }

    template<int NV>
    std::uint32_t meshedOnly(const Scratch& s, const FastCell& cell, int rowBase) const
    {
        std::uint32_t anyOn = 0, allOn = kAnchorBits, primaryOn = kAnchorBits;
        for (int i = 0; i < NV; ++i) {
            const std::uint32_t a = (s.rows[rowBase + cell.rowOff[i]] >> cell.shift[i]) >> 16;
            anyOn |= a;
            allOn &= a;
            if (cell.primaryVertices >> i & 1) primaryOn &= a;
        }
        switch (boundary) {
        case Boundary::Active: return anyOn & kAnchorBits;
        case Boundary::AllActive: return allOn & kAnchorBits;
        case Boundary::AllPrimaryActive: return primaryOn & kAnchorBits;
        }
        return 0;
    }

    template<int NV>
    unsigned caseIndex(const Scratch& s, const FastCell& cell, const RowCase& rc, int j, int ax,
        int ay, bool withCentre) const
    {
        unsigned k = 0;
        for (int i = 0; i < NV; ++i) k |= ((rc.bits[i] >> j) & 1u) << i;
        if (cell.centre && withCentre) {
            // The same sum, in the same order, as the sweep.
            double sum = 0.0;
            const int az = j - 1;
            for (int i = 0; i < NV; ++i) {
                const Coord& o = cell.offset[i];
                sum += value(s, cell.lattice[i], ax + o.x(), ay + o.y(), az + o.z());
            }
            if (sum / NV < iso) k |= 1u << NV;
        }
        return k;
    }

    void resolve(Scratch& s, size_t o, Accessor* acc) const
    {
        scan.regions(ownerCandidate[o], blockOrigin(ownerKeys[o]), acc, s.regions);
    }

    // -----------------------------------------------------------------------------------------
    // Pass 2: count triangles and mark the owned edges that visited blocks' cells use.
    // In a region (kRegion) only the anchors in the box count triangles and cells, and an edge
    // is marked when an anchor in the box uses it or when it lies in the box (canonical sample)
    // and any visited anchor uses it: the region owns it (docs/regions.md).

    template<int NV, bool kRegion>
    void count(size_t o, Accessor* acc)
    {
        Scratch& s = local();
        RegionRows rr;
        if (kRegion) rr = regionRows(blockOrigin(ownerKeys[o]));
        resolve(s, o, acc);
        buildMasks(s);
        buildPossible(s);
        bool nbVisited[27];
        for (int d = 0; d < 27; ++d) {
            const std::int32_t n = neighbour(o, d);
            nbVisited[d] = n >= 0 && ownerVisited[size_t(n)];
        }
        std::fill(std::begin(s.owned), std::end(s.owned), 0ull);
        std::uint64_t tris = 0, visitedCells = 0, intersected = 0;
        std::uint32_t foreign = 0;
        RowCase rc;
        for (int ax = -1; ax <= kBlock; ++ax) {
            const int sx = side(ax);
            for (int ay = -1; ay <= kBlock; ++ay) {
                const int sy = side(ay);
                std::uint32_t allowed = (nbVisited[direction(sx, sy, -1)] ? 1u : 0u) |
                                        (nbVisited[direction(sx, sy, 0)] ? kInteriorBits : 0u) |
                                        (nbVisited[direction(sx, sy, 1)] ? 0x200u : 0u);
                // The anchors that count (kAnchorBits: all of them, without a region).
                const std::uint32_t inBox = kRegion ? rr.box(ax, ay) : kAnchorBits;
                if (kRegion) allowed &= inBox | rr.nearBox(ax, ay);
                if (!allowed) continue;
                const bool selfRow = sx == 0 && sy == 0;
                const int rowBase = (ax + 2) * kExt + (ay + 2);
                const std::uint32_t possible = s.possible[(ax + 1) * 12 + (ay + 1)] & allowed;
                if (!possible) {
                    if (selfRow && countVisited) {
                        for (const FastCell& cell : cells) {
                            visitedCells += std::uint64_t(
                                popcount(meshedOnly<NV>(s, cell, rowBase) & allowed & kInteriorBits & inBox));
                        }
                    }
                    continue;
                }
                for (const FastCell& cell : cells) {
                    // Anchors outside the block matter only through edges the block owns.
                    const std::uint32_t rel = cell.relevant(sx, sy);
                    const std::uint32_t relLo = rel & cell.sideEdges[2][0], relHi = rel & cell.sideEdges[2][1];
                    const std::uint32_t cellAllowed =
                        allowed & ((rel ? kInteriorBits : 0u) | (relLo ? 1u : 0u) | (relHi ? 0x200u : 0u));
                    if (!cellAllowed) continue;
                    if (!(selfRow && countVisited) && !(possible & cellAllowed)) continue;
                    classify<NV>(s, cell, rowBase, rc);
                    std::uint32_t str = rc.straddle & cellAllowed;
                    if (selfRow) {
                        visitedCells += std::uint64_t(popcount(rc.meshed & allowed & kInteriorBits & inBox));
                        intersected += std::uint64_t(popcount(rc.straddle & allowed & kInteriorBits & inBox));
                    }
                    while (str) {
                        const int j = lowestBit(str);
                        str &= str - 1;
                        const bool self = selfRow && (kInteriorBits >> j & 1);
                        const bool anchorIn = !kRegion || (inBox >> j & 1);
                        const unsigned k =
                            caseIndex<NV>(s, cell, rc, j, ax, ay, self || cell.centreChangesEdges);
                        if (self && anchorIn) tris += std::uint64_t(cell.table->triangleCount(int(k)));
                        std::uint32_t used = cell.usedEdges[k] & (j == 0 ? relLo : (j == 9 ? relHi : rel));
                        const int az = j - 1;
                        while (used) {
                            const FastEdge& e = cell.edges[size_t(lowestBit(used))];
                            used &= used - 1;
                            const int kx = ax + e.ox, ky = ay + e.oy, kz = az + e.oz;
                            // An anchor outside the box marks only the edges the region owns.
                            if (kRegion && !anchorIn && !rr.contains(kx, ky, kz)) continue;
                            if (inBlock(kx, ky, kz)) {
                                const int id = ownedId(kx, ky, kz, e.slot);
                                s.owned[id >> 6] |= 1ull << (id & 63);
                            } else if (self) {
                                foreign |= 1u << direction(side(kx), side(ky), side(kz));
                            }
                        }
                    }
                }
            }
        }
        s.ids.clear();
        std::uint16_t* rowOffset = owners.rowOffset.data() + o * 65;
        std::fill(rowOffset, rowOffset + 65, std::uint16_t(0));
        for (int w = 0; w < kOwnedIds / 64; ++w) {
            std::uint64_t bits = s.owned[w];
            while (bits) {
                const int id = w * 64 + __builtin_ctzll(bits);
                bits &= bits - 1;
                s.ids.push_back(RowId(id % kRowIds));
                ++rowOffset[id / kRowIds + 1];
            }
        }
        for (int r = 0; r < 64; ++r) rowOffset[r + 1] = std::uint16_t(rowOffset[r + 1] + rowOffset[r]);
        owners.poolIds[o] = pools.local().store(s.ids);
        owners.triangles[o] = std::uint32_t(tris);
        owners.foreignDirections[o] = foreign;
        owners.cellsVisited[o] = std::uint32_t(visitedCells);
        owners.cellsIntersected[o] = std::uint32_t(intersected);
    }

    // -----------------------------------------------------------------------------------------
    // Pass 3: number the points, block by block, and gather the ids into one array in that
    // order; the per-thread pools are freed.

    void number()
    {
        const size_t n = ownerKeys.size();
        std::uint64_t total = 0;
        for (size_t o = 0; o < n; ++o) total += owners.rows(o)[64];
        if (total > std::numeric_limits<openvdb::Index32>::max()) {
            OPENVDB_THROW(openvdb::ValueError, "the mesh has more points than 32-bit indices can address");
        }
        checkAllocation(saturatingAdd(saturatingMul(total, sizeof(RowId)),
                            saturatingMul(n + 1, sizeof(std::uint32_t))),
            purpose + " (the ids of " + std::to_string(total) + " points)");
        owners.pointBase.resize(n + 1);
        owners.pointBase[0] = 0;
        for (size_t o = 0; o < n; ++o) owners.pointBase[o + 1] = owners.pointBase[o] + owners.rows(o)[64];
        owners.ids.allocate(size_t(total));
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 64), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t o = r.begin(); o < r.end(); ++o) {
                if (const RowId* src = owners.poolIds[o]) {
                    std::copy(src, src + owners.rows(o)[64], owners.ids.data() + owners.pointBase[o]);
                }
            }
        });
        std::vector<const RowId*>().swap(owners.poolIds);
        pools.clear();
    }

    // -----------------------------------------------------------------------------------------
    // Pass 4: write points and triangles.

    /// The point of owner @a o on its owned edge @a id (ownedId()), or kNoPoint when the edge has
    /// none.
    std::uint32_t ownedGlobal(size_t o, int id) const
    {
        const int row = id / kRowIds;
        const std::uint16_t* ro = owners.rows(o);
        const RowId* ids = owners.idsOf(o);
        const RowId key = RowId(id % kRowIds);
        const RowId* p = std::lower_bound(ids + ro[row], ids + ro[row + 1], key);
        return p != ids + ro[row + 1] && *p == key ? owners.pointBase[o] + std::uint32_t(p - ids) : kNoPoint;
    }

    /// An edge's two samples: its canonical end (lattice la, block coordinates a) and the other
    /// (lb, b). (Plain ints: the hot loops keep them in registers.)
    struct EdgeSamples {
        int la, ax, ay, az, lb, bx, by, bz;
    };
    /// The edge in @a slot from the canonical sample (@a x, @a y, @a z) (Extract.cc's edge slots:
    /// 0-2 primary axes, 3-5 secondary axes, 6-13 from a primary sample to the secondary ones
    /// at -0/1 per axis, bit d of slot - 6 per axis).
    static EdgeSamples edgeSamples(int x, int y, int z, int slot)
    {
        EdgeSamples e;
        e.ax = e.bx = x;
        e.ay = e.by = y;
        e.az = e.bz = z;
        if (slot < 6) {
            e.la = e.lb = slot < 3 ? 0 : 1;
            const int axis = slot % 3;
            (axis == 0 ? e.bx : (axis == 1 ? e.by : e.bz)) += 1;
        } else {
            e.la = 0;
            e.lb = 1;
            const int d = slot - 6;
            e.bx -= d & 1;
            e.by -= (d >> 1) & 1;
            e.bz -= (d >> 2) & 1;
        }
        return e;
    }

    /// The index-space position of sample (@a l; @a x, @a y, @a z) in block coordinates of the
    /// block at @a origin, from its absolute coordinates.
    static Vec3d sampleIndexPosition(const Coord& origin, int l, int x, int y, int z)
    {
        const double h = l ? 0.5 : 0.0;
        return Vec3d(origin.x() + x + h, origin.y() + y + h, origin.z() + z + h);
    }
    /// Where along edge @a e of the block at @a origin the crossing at @a tpar lies: interpolated
    /// in index space from the absolute coordinates, so that it is the same bits whichever block
    /// works it out.
    openvdb::Vec3s crossingPosition(const Coord& origin, const EdgeSamples& e, double tpar) const
    {
        const Vec3d pa = sampleIndexPosition(origin, e.la, e.ax, e.ay, e.az);
        const Vec3d pb = sampleIndexPosition(origin, e.lb, e.bx, e.by, e.bz);
        const Vec3d p = xform.indexToWorld(pa + tpar * (pb - pa));
        return openvdb::Vec3s(float(p.x()), float(p.y()), float(p.z()));
    }

    /// The point on the edge in @a slot whose canonical end lies at block coordinates
    /// (@a x, @a y, @a z) (each in [-2, 9]) of owner @a o, or kNoPoint when the edge has none.
    /// (For snapping: the block's own points count once numbered, at the stamp.)
    std::uint32_t pointOnEdge(Scratch& s, size_t o, int x, int y, int z, int slot) const
    {
        if (inBlock(x, y, z)) {
            const int id = ownedId(x, y, z, slot);
            return s.pointStamp[id] == s.stamp ? s.ownGlobal[id] : kNoPoint;
        }
        return neighbourPoint(s, o, x, y, z, slot);
    }
    /// pointOnEdge() for an edge a neighbour of owner @a o owns, remembered for the block (at the
    /// stamp) where its coordinates lie in [-1, 8].
    std::uint32_t neighbourPoint(Scratch& s, size_t o, int x, int y, int z, int slot) const
    {
        const bool near = x >= -1 && x <= kBlock && y >= -1 && y <= kBlock && z >= -1 && z <= kBlock;
        const int n = near ? nearId(x, y, z, slot) : 0;
        if (near && s.nearStamp[n] == s.stamp) return s.nearGlobal[n];
        const int dx = side(x), dy = side(y), dz = side(z);
        const std::int32_t nb = neighbour(o, direction(dx, dy, dz));
        const std::uint32_t g =
            nb >= 0 ? ownedGlobal(size_t(nb), ownedId(x - dx * kBlock, y - dy * kBlock, z - dz * kBlock, slot)) : kNoPoint;
        if (near) {
            s.nearStamp[n] = s.stamp;
            s.nearGlobal[n] = g;
        }
        return g;
    }

    /// Whether sample (@a l; @a x, @a y, @a z) (block coordinates in [-2, 9]) lies below the
    /// isovalue, from the row masks (buildMasks()).
    static bool isBelow(const Scratch& s, int l, int x, int y, int z)
    {
        return s.rows[l * kRows + (x + 2) * kExt + (y + 2)] >> (z + 2) & 1u;
    }

    /// The warp of sample (@a l; @a x, @a y, @a z) (block coordinates in [-1, 8]) of owner @a o,
    /// by the rule of SampleSnap.h applied to the crossings of the cells' edges that end at it,
    /// as the records of a region's merge give them: an end violated at fraction t (tpar < snap,
    /// from the canonical end) or 1 - t (tpar > 1 - snap, from the other), the nearest by
    /// (fraction, point). Every value it reads lies in the block's window (-2 .. 9).
    const SampleWarp& warpOf(Scratch& s, size_t o, const Coord& origin, int l, int x, int y, int z) const
    {
        const int w = ((l * 10 + x + 1) * 10 + y + 1) * 10 + z + 1;
        return s.warpStamp[w] == s.stamp ? s.warps[w] : findWarp(s, o, origin, l, x, y, z, w);
    }
    /// warpOf() when the sample's warp is not known yet: worked out into its place @a w.
    const SampleWarp& findWarp(Scratch& s, size_t o, const Coord& origin, int l, int x, int y, int z, int w) const
    {
        SampleWarp& out = s.warps[w];
        s.warpStamp[w] = s.stamp;
        out.nearest = kNoPoint;
        const float vs = value(s, l, x, y, z);
        const bool below = isBelow(s, l, x, y, z);
        double best = 1.0, bestT = 0.0;
        int bestSlot = 0, bestX = 0, bestY = 0, bestZ = 0;
        // The edge in @a slot from the canonical sample (la; ax, ay, az) to (lb; bx, by, bz), which
        // ends at this sample at its canonical end (atA) or at the other.
        // (Called only for the edges that cross, from the mask below.)
        auto consider = [&](int slot, int la, int ax, int ay, int az, int lb, int bx, int by, int bz, bool atA) {
            const float other = atA ? value(s, lb, bx, by, bz) : value(s, la, ax, ay, az);
            const float va = atA ? vs : other, vb = atA ? other : vs;
            const double tpar = (iso - double(va)) / (double(vb) - double(va));
            double fraction;
            if (atA) {
                if (!(tpar < snapFraction)) return;
                fraction = tpar;
            } else {
                if (tpar < snapFraction || !(tpar > 1.0 - snapFraction)) return;
                fraction = 1.0 - tpar;
            }
            if (out.nearest != kNoPoint && fraction > best) return;
            const std::uint32_t q = pointOnEdge(s, o, ax, ay, az, slot);
            if (q == kNoPoint) return;
            if (out.nearest == kNoPoint || fraction < best || q < out.nearest) {
                out.nearest = q;
                best = fraction;
                bestT = tpar;
                bestSlot = slot;
                bestX = ax;
                bestY = ay;
                bestZ = az;
            }
        };
        // Which of the sample's 14 edges the cells use and cross (its other end on the other
        // side), from the row masks: bit n for n < 6 the axis edges +x, -x, +y, -y, +z, -z, bit
        // 6 + d the diagonal edge d (d = dx + 2 dy + 4 dz), so that only those are looked at.
        const std::uint32_t* own = s.rows + l * kRows;
        const std::uint32_t* diagonal = s.rows + (1 - l) * kRows;
        auto row = [](const std::uint32_t* lattice, int rx, int ry) { return lattice[(rx + 2) * kExt + (ry + 2)]; };
        const std::uint32_t column = row(own, x, y);
        std::uint32_t others = (row(own, x + 1, y) >> (z + 2) & 1u) | (row(own, x - 1, y) >> (z + 2) & 1u) << 1 |
                               (row(own, x, y + 1) >> (z + 2) & 1u) << 2 | (row(own, x, y - 1) >> (z + 2) & 1u) << 3 |
                               (column >> (z + 3) & 1u) << 4 | (column >> (z + 1) & 1u) << 5;
        for (int d = 0; d < 4 && (usedEdgesOf[l] >> 6) != 0; ++d) {
            const int dx = d & 1, dy = d >> 1;
            // A primary sample's diagonal neighbours are secondary samples at -d, a secondary
            // sample's primary samples at +d (dz = 0 in bit 6 + d, dz = 1 in bit 10 + d).
            const std::uint32_t r = l == 0 ? row(diagonal, x - dx, y - dy) : row(diagonal, x + dx, y + dy);
            others |= (r >> (z + 2) & 1u) << (6 + d);
            others |= ((l == 0 ? r >> (z + 1) : r >> (z + 3)) & 1u) << (10 + d);
        }
        const int axisSlot = l == 0 ? 0 : 3;
        for (std::uint32_t m = (below ? ~others : others) & usedEdgesOf[l] & 0x3FFFu; m != 0; m &= m - 1) {
            const int n = lowestBit(m);
            switch (n) {
            case 0: consider(axisSlot + 0, l, x, y, z, l, x + 1, y, z, true); break;
            case 1: consider(axisSlot + 0, l, x - 1, y, z, l, x, y, z, false); break;
            case 2: consider(axisSlot + 1, l, x, y, z, l, x, y + 1, z, true); break;
            case 3: consider(axisSlot + 1, l, x, y - 1, z, l, x, y, z, false); break;
            case 4: consider(axisSlot + 2, l, x, y, z, l, x, y, z + 1, true); break;
            case 5: consider(axisSlot + 2, l, x, y, z - 1, l, x, y, z, false); break;
            default: {
                const int d = n - 6, dx = d & 1, dy = (d >> 1) & 1, dz = (d >> 2) & 1;
                if (l == 0) consider(6 + d, 0, x, y, z, 1, x - dx, y - dy, z - dz, true);
                else consider(6 + d, 0, x + dx, y + dy, z + dz, 1, x, y, z, false);
            }
            }
        }
        if (out.nearest != kNoPoint) {
            out.position = crossingPosition(origin, edgeSamples(bestX, bestY, bestZ, bestSlot), bestT);
        }
        return out;
    }

    /// (kWarp: the whole volume, snapping, warping set.)
    template<int NV, bool kRegion, bool kWarp>
    void generate(size_t o, Accessor* acc, PolygonMesh& mesh, size_t triBase)
    {
        Scratch& s = local();
        resolve(s, o, acc);
        const Coord origin = blockOrigin(ownerKeys[o]);
        if (++s.stamp == 0) {
            s.clearStamps();
            s.stamp = 1;
        }
        // Points of the owned edges, interpolated from the canonical end so that they are the
        // same bits whichever cell asked for them (when snapping, their numbers first: warpOf()
        // looks up the block's points as it makes them).
        const RowId* ids = owners.idsOf(o);
        const std::uint16_t* ro = owners.rows(o);
        const std::uint32_t base = owners.pointBase[o];
        static_assert(!(kRegion && kWarp), "a region's merge snaps from records");
        constexpr bool warp = kWarp;
        if (warp) {
            for (int r = 0; r < 64; ++r) {
                for (int i = ro[r]; i < ro[r + 1]; ++i) {
                    const int id = r * kRowIds + ids[size_t(i)];
                    s.ownGlobal[id] = base + std::uint32_t(i);
                    s.pointStamp[id] = s.stamp;
                }
            }
            buildMasks(s); // (warpOf() reads the below bits)
        }
        for (int r = 0; r < 64; ++r) {
            for (int i = ro[r]; i < ro[r + 1]; ++i) {
                const int id = r * kRowIds + ids[size_t(i)];
                const std::uint32_t g = base + std::uint32_t(i);
                if (!warp) s.ownGlobal[id] = g;
                const int slot = id % kSlots, t = id / kSlots;
                const EdgeSamples e = edgeSamples(t >> 6, (t >> 3) & 7, t & 7, slot);
                const float va = value(s, e.la, e.ax, e.ay, e.az), vb = value(s, e.lb, e.bx, e.by, e.bz);
                const double tpar = (iso - double(va)) / (double(vb) - double(va));
                const openvdb::Vec3s here = crossingPosition(origin, e, tpar);
                mesh.points[g] = here;
                auto keyA = [&] { return samplePointKey(e.la, origin.x() + e.ax, origin.y() + e.ay, origin.z() + e.az); };
                auto keyB = [&] { return samplePointKey(e.lb, origin.x() + e.bx, origin.y() + e.by, origin.z() + e.bz); };
                auto worldA = [&] { return xform.indexToWorld(sampleIndexPosition(origin, e.la, e.ax, e.ay, e.az)); };
                auto worldB = [&] { return xform.indexToWorld(sampleIndexPosition(origin, e.lb, e.bx, e.by, e.bz)); };
                if (kRegion) {
                    // The key, and what the merge's snapping or weld will need, as the whole
                    // extraction decides or records it below (Region.h).
                    regionPointKeys[g] = regionEdgeKey(origin.x() + e.ax, origin.y() + e.ay, origin.z() + e.az, slot);
                    if (regionSnap > 0.0) {
                        if (tpar < regionSnap) regionSamples.local().push_back({keyA(), g, tpar});
                        else if (tpar > 1.0 - regionSnap) regionSamples.local().push_back({keyB(), g, 1.0 - tpar});
                    } else if (regionWeld && (tpar == 0.0 || tpar == 1.0)) {
                        regionSamples.local().push_back({tpar == 0.0 ? keyA() : keyB(), g, 0.0});
                    }
                } else if (warp) {
                    // The point's warped sample, the nearer of its edge's two ends if both are
                    // warped (SampleSnap.h).
                    const SampleWarp& wa = warpOf(s, o, origin, e.la, e.ax, e.ay, e.az);
                    const SampleWarp& wb = warpOf(s, o, origin, e.lb, e.bx, e.by, e.bz);
                    const SampleWarp* a = wa.nearest != kNoPoint ? &wa : nullptr;
                    const SampleWarp* b = wb.nearest != kNoPoint ? &wb : nullptr;
                    if (a && b && (b->position - here).lengthSqr() < (a->position - here).lengthSqr()) a = b;
                    const SampleWarp* w = a ? a : b;
                    warping->nearest[g] = w ? w->nearest : SampleGroups::kNone;
                    if (!w || here != w->position) continue;
                    // A crossing exactly at its warped sample is kept apart along its edge.
                    const bool atA = w == &wa;
                    const Vec3d pa = worldA(), pb = worldB();
                    const Vec3d& sample = atA ? pa : pb;
                    if (here == openvdb::Vec3s(float(sample.x()), float(sample.y()), float(sample.z()))) {
                        exactAtSample.local().push_back({g, apartFromSample(sample, atA ? pb : pa)});
                    }
                } else if (recordSamplePoints && (tpar == 0.0 || tpar == 1.0)) {
                    // The above end exactly at the isovalue: the point is that sample.
                    // (Snapping records none: a crossing exactly at a sample violates it.)
                    const bool atA = tpar == 0.0;
                    const Vec3d pa = worldA(), pb = worldB();
                    samplePoints.local().push_back({atA ? keyA() : keyB(), g, apartFromSample(atA ? pa : pb, atA ? pb : pa)});
                }
            }
        }
        if (!ownerVisited[o]) return; // a block that only owns points of its neighbours
        if (kRegion && owners.triangles[o] == 0) return; // none of its anchors in the box
        RegionRows rr;
        if (kRegion) rr = regionRows(origin);
        if (!warp) buildMasks(s);
        buildPossible(s);
        auto corner = [&](int kx, int ky, int kz, int slot) -> std::uint32_t {
            return inBlock(kx, ky, kz) ? s.ownGlobal[ownedId(kx, ky, kz, slot)] : neighbourPoint(s, o, kx, ky, kz, slot);
        };
        // Triangles, in the order of anchors (x, y, z), then cells, then the table.
        openvdb::Vec3I* out = mesh.triangles.data() + triBase;
        std::uint64_t* anchorOut = kRegion ? regionAnchors + triBase : nullptr;
        RowCase rc[kMaxCells];
        const size_t nc = cells.size();
        for (int ax = 0; ax < kBlock; ++ax) {
            for (int ay = 0; ay < kBlock; ++ay) {
                // The anchors that count (all of them, without a region).
                const std::uint32_t counted = kRegion ? kInteriorBits & rr.box(ax, ay) : kInteriorBits;
                if (!(s.possible[(ax + 1) * 12 + (ay + 1)] & counted)) continue;
                const int rowBase = (ax + 2) * kExt + (ay + 2);
                std::uint32_t any = 0;
                for (size_t c = 0; c < nc; ++c) {
                    classify<NV>(s, cells[c], rowBase, rc[c]);
                    rc[c].straddle &= counted;
                    any |= rc[c].straddle;
                }
                while (any) {
                    const int j = lowestBit(any);
                    any &= any - 1;
                    const int az = j - 1;
                    for (size_t c = 0; c < nc; ++c) {
                        if (!(rc[c].straddle >> j & 1)) continue;
                        const FastCell& cell = cells[c];
                        const unsigned k = caseIndex<NV>(s, cell, rc[c], j, ax, ay, true);
                        const CaseTable& table = *cell.table;
                        for (std::uint32_t t = table.caseOffsets[k]; t < table.caseOffsets[k + 1]; ++t) {
                            std::uint32_t v[3];
                            for (int q = 0; q < 3; ++q) {
                                const FastEdge& e = cell.edges[table.triangles[t][q]];
                                v[q] = corner(ax + e.ox, ay + e.oy, az + e.oz, e.slot);
                            }
                            // Tables wind towards the above side; volumeToMesh winds the
                            // other way, and we follow volumeToMesh.
                            *out++ = openvdb::Vec3I(v[0], v[2], v[1]);
                            if (kRegion) {
                                *anchorOut++ = regionAnchorKey(origin.x() + ax, origin.y() + ay, origin.z() + az);
                            }
                        }
                    }
                }
            }
        }
    }

    // -----------------------------------------------------------------------------------------

    void setOwners(std::vector<BlockKey> keys, std::vector<std::int64_t> candidate,
        std::vector<std::uint8_t> visited, bool allCandidates)
    {
        ownerKeys = std::move(keys);
        ownerCandidate = std::move(candidate);
        ownerVisited = std::move(visited);
        ownerNb.clear();
        ownerOfCandidate.clear();
        if (allCandidates) {
            ownerOfCandidate.assign(scan.size(), -1);
            for (size_t o = 0; o < ownerKeys.size(); ++o) {
                ownerOfCandidate[size_t(ownerCandidate[o])] = std::int32_t(o);
            }
        } else {
            ownerNb.build(ownerKeys);
        }
        owners.resize(ownerKeys.size(), purpose);
    }

    template<typename Fn>
    void forEachOwner(Fn&& fn)
    {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, ownerKeys.size(), 8),
            [&](const tbb::blocked_range<size_t>& r) {
                Accessor acc[2] = {Accessor(*scan.trees[0]), Accessor(*scan.trees[numLattices - 1])};
                for (size_t o = r.begin(); o < r.end(); ++o) fn(o, acc);
                progress->advance(r.size());
            });
    }

    std::uint64_t* passes = nullptr; ///< the caller's cellPassCounter()
    Progress* progress = nullptr;    ///< the call's: count [0.1, 0.5], recount [0.5, 0.55], generate [0.55, 1]
    std::string purpose;             ///< for refusals: "meshing with ... at isovalue ..."

    /// @param recount the rare second count (owners added): its own share of the progress
    void countAll(bool recount = false)
    {
        ++*passes;
        progress->beginStage(recount ? 0.5 : 0.1, recount ? 0.55 : 0.5, ownerKeys.size());
        auto run = [&](auto nvTag, auto regionTag) {
            constexpr int NV = decltype(nvTag)::value;
            constexpr bool kRegion = decltype(regionTag)::value;
            forEachOwner([&](size_t o, Accessor* acc) { count<NV, kRegion>(o, acc); });
        };
        withCellSize([&](auto nvTag) {
            if (hasRegion) run(nvTag, std::true_type());
            else run(nvTag, std::false_type());
        });
    }

    /// Call @a fn with std::integral_constant<int, NV> for the cells' vertex count.
    template<typename Fn>
    void withCellSize(Fn&& fn) const
    {
        switch (cells.front().nv) {
        case 4: fn(std::integral_constant<int, 4>()); break;
        case 6: fn(std::integral_constant<int, 6>()); break;
        case 8: fn(std::integral_constant<int, 8>()); break;
        default: OPENVDB_THROW(openvdb::ValueError, "unsupported cell size");
        }
    }

    void generateAll(PolygonMesh& mesh, const std::vector<size_t>& triBase)
    {
        ++*passes;
        progress->beginStage(0.55, 1.0, ownerKeys.size());
        auto run = [&](auto nvTag, auto regionTag, auto warpTag) {
            constexpr int NV = decltype(nvTag)::value;
            constexpr bool kRegion = decltype(regionTag)::value, kWarp = decltype(warpTag)::value;
            forEachOwner([&](size_t o, Accessor* acc) {
                if (ownerVisited[o] || owners.rows(o)[64] > 0) generate<NV, kRegion, kWarp>(o, acc, mesh, triBase[o]);
            });
        };
        withCellSize([&](auto nvTag) {
            if (hasRegion) run(nvTag, std::true_type(), std::false_type());
            else if (warping) run(nvTag, std::false_type(), std::true_type());
            else run(nvTag, std::false_type(), std::false_type());
        });
    }

    /// Blocks that own corners of visited blocks' triangles but are no owners yet. Such a block
    /// is never visited itself; it appears only where one lattice holds an active tile and the
    /// other differs in the tile's interior.
    std::vector<BlockKey> missingOwners() const
    {
        std::vector<BlockKey> missing;
        for (size_t o = 0; o < ownerKeys.size(); ++o) {
            std::uint32_t f = owners.foreignDirections[o];
            while (f) {
                const int d = lowestBit(f);
                f &= f - 1;
                if (neighbour(o, d) < 0) missing.push_back(ownerKeys[o] + directionOffset(d));
            }
        }
        std::sort(missing.begin(), missing.end());
        missing.erase(std::unique(missing.begin(), missing.end()), missing.end());
        return missing;
    }
};

/// Run @a fn in a task arena of @a threads workers (> 0), or in the caller's (0).
template<typename Fn>
void withThreads(int threads, Fn&& fn)
{
    if (threads > 0) {
        tbb::task_arena arena(threads);
        arena.execute(fn);
    } else {
        fn();
    }
}

/// The index box of a region's anchors clamped to the index range, and the blocks around it:
/// those whose cells the region can need (owners: their anchors lie within one index of the box)
/// and those whose leaves those read (one block further).
struct RegionBlocks {
    openvdb::CoordBBox box, owners, keep;
    explicit RegionBlocks(const openvdb::CoordBBox& region)
    {
        const Coord limit(kCoordBias);
        box = openvdb::CoordBBox(Coord::minComponent(Coord::maxComponent(region.min(), -limit), limit),
            Coord::minComponent(Coord::maxComponent(region.max(), -limit), limit));
        auto blockOf = [](const Coord& c) {
            return Coord(c.x() & ~(kBlock - 1), c.y() & ~(kBlock - 1), c.z() & ~(kBlock - 1));
        };
        owners = openvdb::CoordBBox(blockOf(box.min() - Coord(1)), blockOf(box.max() + Coord(1)));
        keep = openvdb::CoordBBox(owners.min() - Coord(kBlock), owners.max() + Coord(kBlock));
    }
};

/// The whole volume's extraction, or with @a region the part of it that region's cells make
/// (Region.h): the passes are the same, the count and generate passes run their region
/// instantiations, and the un-welded mesh goes to the region with its keys and records.
template<typename TreeT>
ExtractionResult extractImpl(const TreeT& primaryTree, const TreeT* secondaryTree,
    const openvdb::math::Transform& xform, double iso, Method method, const ExtractionOptions& options,
    RegionMesh* region = nullptr)
{
    if (!std::isfinite(iso)) {
        OPENVDB_THROW(openvdb::ValueError, "the isovalue must be finite");
    }
    if (!(options.snap >= 0.0 && options.snap < 0.5)) {
        OPENVDB_THROW(openvdb::ValueError, "snap must be at least 0 and below 0.5 (a fraction of an edge's length)");
    }
    const MethodCells& mc = methodCells(method);
    const std::vector<FastCell> cells = prepareFastCells(mc);
    using Accessor = typename BlockScan<TreeT>::Accessor;

    ExtractionResult result;
    PolygonMesh& mesh = result.mesh;
    ExtractionStats& st = result.stats;
    std::uint64_t* passes = &cellPassCounter(); // the caller's, whichever thread runs the passes
    auto run = [&] {
        std::ostringstream purpose;
        purpose << "meshing with " << methodName(method) << " at isovalue " << iso;
        std::unique_ptr<RegionBlocks> near;
        if (region) {
            near.reset(new RegionBlocks(region->region));
            purpose << " in the region " << region->region;
        }
        Progress progress(options.interrupter, purpose.str().c_str());
        BlockScan<TreeT> scan(primaryTree, secondaryTree, &iso, purpose.str(), progress, 0.0, 0.1,
            near ? &near->keep : nullptr);
        const size_t nc = scan.size();

        // Pass 1 (end): which candidates are visited.
        std::vector<std::uint8_t> visited(nc, 0);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, nc, 256), [&](const tbb::blocked_range<size_t>& r) {
            Accessor acc[2] = {Accessor(primaryTree), Accessor(secondaryTree ? *secondaryTree : primaryTree)};
            for (size_t c = r.begin(); c < r.end(); ++c) {
                visited[c] = scan.neighbourhoodRange(c, acc).straddles(iso) ? 1 : 0;
            }
        });
        scan.releaseRanges();
        std::vector<BlockKey> keys;
        std::vector<std::int64_t> cand;
        size_t considered = nc;
        if (near) {
            // A region's owners: the visited blocks whose anchors lie within one index of it.
            considered = 0;
            for (size_t c = 0; c < nc; ++c) {
                if (!near->owners.isInside(scan.origin(c))) continue;
                ++considered;
                if (!visited[c]) continue;
                keys.push_back(scan.keys[c]);
                cand.push_back(std::int64_t(c));
            }
        } else {
            for (size_t c = 0; c < nc; ++c) {
                if (!visited[c]) continue;
                keys.push_back(scan.keys[c]);
                cand.push_back(std::int64_t(c));
            }
        }
        st.blocksVisited = keys.size();
        st.blocksSkipped = considered - keys.size();

        Extractor<TreeT> ex(scan, xform, iso, options.boundary, cells);
        ex.countVisited = options.countVisitedCells;
        ex.recordSamplePoints = options.weldSamplePoints;
        // (Without it the count pass skips the cells it would only count; report none then.)
        ex.passes = passes;
        ex.progress = &progress;
        ex.purpose = purpose.str();
        if (near) {
            ex.hasRegion = true;
            ex.regionBox = near->box;
            ex.regionWeld = options.weldSamplePoints;
            ex.regionSnap = options.snap;
            ex.recordSamplePoints = false; // the region records its own (regionSamples)
        }
        ex.setOwners(keys, cand, std::vector<std::uint8_t>(keys.size(), 1), true);
        ex.countAll();
        const std::vector<BlockKey> missing = ex.missingOwners();
        if (!missing.empty()) {
            // Rare: add the missing owners in sorted order and count again.
            std::vector<BlockKey> all;
            std::vector<std::int64_t> allCand;
            std::vector<std::uint8_t> allVisited;
            size_t i = 0, j = 0;
            while (i < keys.size() || j < missing.size()) {
                if (j == missing.size() || (i < keys.size() && keys[i] < missing[j])) {
                    all.push_back(keys[i]);
                    allCand.push_back(cand[i]);
                    allVisited.push_back(1);
                    ++i;
                } else {
                    all.push_back(missing[j]);
                    const auto it = std::lower_bound(scan.keys.begin(), scan.keys.end(), missing[j]);
                    allCand.push_back(it != scan.keys.end() && *it == missing[j]
                                          ? std::int64_t(it - scan.keys.begin()) : -1);
                    allVisited.push_back(0);
                    ++j;
                }
            }
            ex.setOwners(std::move(all), std::move(allCand), std::move(allVisited), false);
            ex.countAll(true);
        }

        const size_t no = ex.ownerKeys.size();
        std::vector<size_t> triBase(no + 1, 0);
        for (size_t o = 0; o < no; ++o) {
            triBase[o + 1] = triBase[o] + ex.owners.triangles[o];
            if (options.countVisitedCells) st.cellsVisited += ex.owners.cellsVisited[o];
            st.cellsIntersected += ex.owners.cellsIntersected[o];
        }
        // The counts are exact: check the mesh against the memory bound before allocating it.
        std::uint64_t points = 0;
        for (size_t o = 0; o < no; ++o) points += ex.owners.rows(o)[64];
        {
            // A region keeps a key per point and per triangle too.
            const std::uint64_t bytes = saturatingAdd(
                saturatingMul(triBase.back(), sizeof(openvdb::Vec3I) + (region ? sizeof(std::uint64_t) : 0)),
                saturatingMul(points, sizeof(openvdb::Vec3s) + (region ? sizeof(std::uint64_t) : 0)));
            if (bytes > 0) {
                std::ostringstream what;
                what << purpose.str() << " (" << triBase.back() << " triangles, " << points << " points)";
                checkAllocation(bytes, what.str());
            }
        }
        ex.number();
        // Zero-filling the output is serial; do the two arrays side by side.
        tbb::parallel_invoke([&] { resizeForWriting(mesh.triangles, triBase.back()); },
            [&] { resizeForWriting(mesh.points, size_t(points)); });
        if (region) {
            resizeForWriting(region->pointKeys, size_t(points));
            resizeForWriting(region->triangleAnchors, triBase.back());
            ex.regionPointKeys = region->pointKeys.data();
            ex.regionAnchors = region->triangleAnchors.data();
        }
        progress.check();
        // Snapping decides each point's warp as the points are made, then welds (SampleSnap.h):
        // checked against the bound at most, before any is made (the weld checks its own tables).
        std::unique_ptr<WarpTargets> warps;
        if (options.snap > 0.0 && !region) {
            checkAllocation(saturatingMul(points, kWarpBytesPerPoint),
                purpose.str() + " (snapping " + std::to_string(points) + " points)");
            warps.reset(new WarpTargets);
            resizeForWriting(warps->nearest, size_t(points));
            ex.warping = warps.get();
            ex.snapFraction = options.snap;
        }
        ex.generateAll(mesh, triBase);
        if (region) {
            // Un-welded: the merge welds and snaps (mergeRegionMeshes()).
            std::vector<RegionSamplePoint>& records = region->samplePoints;
            records.clear();
            for (const auto& local : ex.regionSamples) records.insert(records.end(), local.begin(), local.end());
            std::sort(records.begin(), records.end(), [](const RegionSamplePoint& a, const RegionSamplePoint& b) {
                return a.point != b.point ? a.point < b.point : a.sample < b.sample;
            });
        } else if (warps) {
            size_t exact = 0;
            for (const auto& local : ex.exactAtSample) exact += local.size();
            warps->exact.reserve(exact);
            for (auto& local : ex.exactAtSample) {
                warps->exact.insert(warps->exact.end(), local.begin(), local.end());
                std::vector<WarpTargets::Apart>().swap(local);
            }
            std::sort(warps->exact.begin(), warps->exact.end(),
                [](const WarpTargets::Apart& a, const WarpTargets::Apart& b) { return a.point < b.point; });
            recordWeld(weldWarpedPoints(mesh, std::move(*warps)), st);
            warps.reset();
        } else if (options.weldSamplePoints) {
            std::vector<SamplePoint> atSamples;
            for (const auto& local : ex.samplePoints) atSamples.insert(atSamples.end(), local.begin(), local.end());
            recordWeld(weldPointsAtSamples(mesh, atSamples), st);
        }
        st.triangles = mesh.triangles.size();
        st.points = mesh.points.size();
    };
    withThreads(options.threads, run);
    return result;
}

/// The gradient normals, with the caller's thread count. (Not polled: a pass over the points,
/// a fraction of the extraction's time.)
template<typename Fn>
std::vector<openvdb::Vec3s> normalsIn(const ExtractionOptions& options, Fn&& fn)
{
    std::vector<openvdb::Vec3s> out;
    withThreads(options.threads, [&] { out = fn(); });
    return out;
}

} // namespace

template<typename TreeT>
ExtractionResult extractIsosurface(const BccGrid<TreeT>& grid, double isovalue, Method method,
    const ExtractionOptions& options)
{
    if (!isBccMethod(method)) {
        OPENVDB_THROW(openvdb::ValueError,
            std::string("method '") + methodName(method) +
                "' meshes Cartesian grids; a BCC volume takes mt, mo, mo3b, moavg, mmo or mmh");
    }
    const std::uint64_t passesBefore = cellPassCounter();
    ExtractionResult result = extractImpl(grid.primary().tree(), &grid.secondary().tree(),
        grid.primary().transform(), isovalue, method, options);
    result.stats.cellPasses = cellPassCounter() - passesBefore;
    if (options.gradientNormals) result.normals = normalsIn(options, [&] { return gradientNormals(grid, result.mesh); });
    return result;
}

template<typename GridT>
ExtractionResult marchingCubes(const GridT& grid, double isovalue, const ExtractionOptions& options)
{
    const std::uint64_t passesBefore = cellPassCounter();
    ExtractionResult result = extractImpl<typename GridT::TreeType>(
        grid.tree(), nullptr, grid.transform(), isovalue, Method::MC, options);
    result.stats.cellPasses = cellPassCounter() - passesBefore;
    if (options.gradientNormals) result.normals = normalsIn(options, [&] { return gradientNormals(grid, result.mesh); });
    return result;
}

namespace {

/// A region's extraction (Region.h): the whole volume's passes, restricted to its anchors.
template<typename TreeT>
RegionMesh regionImpl(const TreeT& primaryTree, const TreeT* secondaryTree, const openvdb::math::Transform& xform,
    const openvdb::CoordBBox& region, double isovalue, Method method, const ExtractionOptions& options)
{
    if (region.empty()) {
        std::ostringstream os;
        os << "the region " << region << " is empty: its minimum exceeds its maximum on some axis";
        OPENVDB_THROW(openvdb::ValueError, os.str());
    }
    if (options.gradientNormals) {
        OPENVDB_THROW(openvdb::ValueError,
            "a region's extraction makes no gradient normals: compute them on the merged mesh (gradientNormals())");
    }
    RegionMesh r;
    r.region = region;
    r.method = method;
    r.isovalue = isovalue;
    r.boundary = options.boundary;
    r.weldSamplePoints = options.weldSamplePoints;
    r.snap = options.snap;
    r.transform = xform.copy();
    const std::uint64_t passesBefore = cellPassCounter();
    ExtractionResult e = extractImpl(primaryTree, secondaryTree, xform, isovalue, method, options, &r);
    r.mesh = std::move(e.mesh);
    r.stats = e.stats;
    r.stats.cellPasses = cellPassCounter() - passesBefore;
    return r;
}

} // namespace

template<typename TreeT>
RegionMesh extractRegion(const BccGrid<TreeT>& grid, const openvdb::CoordBBox& region, double isovalue,
    Method method, const ExtractionOptions& options)
{
    if (!isBccMethod(method)) {
        OPENVDB_THROW(openvdb::ValueError,
            std::string("method '") + methodName(method) +
                "' meshes Cartesian grids; a BCC volume takes mt, mo, mo3b, moavg, mmo or mmh");
    }
    return regionImpl(grid.primary().tree(), &grid.secondary().tree(), grid.primary().transform(), region,
        isovalue, method, options);
}

template<typename GridT>
RegionMesh marchingCubesRegion(const GridT& grid, const openvdb::CoordBBox& region, double isovalue,
    const ExtractionOptions& options)
{
    return regionImpl<typename GridT::TreeType>(grid.tree(), nullptr, grid.transform(), region, isovalue,
        Method::MC, options);
}

template RegionMesh extractRegion(const BccGrid<openvdb::FloatTree>&, const openvdb::CoordBBox&, double,
    Method, const ExtractionOptions&);
template RegionMesh extractRegion(const BccGrid<openvdb::DoubleTree>&, const openvdb::CoordBBox&, double,
    Method, const ExtractionOptions&);
template RegionMesh marchingCubesRegion(const openvdb::FloatGrid&, const openvdb::CoordBBox&, double,
    const ExtractionOptions&);
template RegionMesh marchingCubesRegion(const openvdb::DoubleGrid&, const openvdb::CoordBBox&, double,
    const ExtractionOptions&);

template ExtractionResult extractIsosurface(const BccGrid<openvdb::FloatTree>&, double, Method,
    const ExtractionOptions&);
template ExtractionResult extractIsosurface(const BccGrid<openvdb::DoubleTree>&, double, Method,
    const ExtractionOptions&);
template ExtractionResult marchingCubes(const openvdb::FloatGrid&, double, const ExtractionOptions&);
template ExtractionResult marchingCubes(const openvdb::DoubleGrid&, double, const ExtractionOptions&);

} // namespace bccvdb

// VdbTreeCheck.cc: walks one grid's tree data as OpenVDB 10's readers read it.
#include "VdbTreeCheck.h"

#include <openvdb/io/Compression.h>
#include <openvdb/openvdb.h>

#include <blosc.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <map>
#include <type_traits>
#include <vector>

namespace bccvdb {
namespace detail {

namespace {

// The layout is that which OpenVDB 10's readers expect, for file format 222 and later:
// Tree::readTopology (TreeBase's buffer count, then RootNode::readTopology, which reads each
// InternalNode's and LeafNode's topology depth first), then Tree::readBuffers (RootNode,
// InternalNode and LeafNode::readBuffers, leaves in the same order), with every node's values
// read by io::readCompressedValues and its chunk by io::readData (io::bloscFromStream,
// io::unzipFromStream or a plain read). The stream is not seekable when bccvdb reads (see
// VdbIO.cc), so each leaf's value mask is read again with its buffer, and that mask is the one
// its values are read with.

using openvdb::Coord;
using openvdb::Index;
namespace vio = openvdb::io;

/// A node mask as util::NodeMask stores it: bit n is bit n % 64 of word n / 64.
template <Index Bits> struct MaskBits {
    static_assert(Bits % 64 == 0, "whole words");
    static constexpr uint64_t kBytes = Bits / 8;
    std::array<uint64_t, Bits / 64> words{};

    Index countOn() const
    {
        Index n = 0;
        for (uint64_t w : words)
            n += Index(__builtin_popcountll(w));
        return n;
    }
    bool overlaps(const MaskBits& other) const
    {
        for (size_t i = 0; i < words.size(); ++i) {
            if (words[i] & other.words[i]) return true;
        }
        return false;
    }
    /// Calls @a f with the position of every bit on, in increasing order (as NodeMask's OnIterator).
    template <typename F> void forEachOn(F&& f) const
    {
        for (size_t i = 0; i < words.size(); ++i) {
            for (uint64_t w = words[i]; w; w &= w - 1)
                f(Index(i * 64 + size_t(__builtin_ctzll(w))));
        }
    }
};

/// The global origin of child @a n of a node of type NodeT at @a origin
/// (InternalNode::offsetToGlobalCoord).
template <typename NodeT> Coord childOrigin(const Coord& origin, Index n)
{
    constexpr Index log2 = NodeT::LOG2DIM;
    constexpr Index shift = NodeT::ChildNodeType::TOTAL;
    const Coord local(int(n >> (2 * log2)), int((n >> log2) & ((1u << log2) - 1)),
        int(n & ((1u << log2) - 1)));
    return Coord(origin.x() + (local.x() << shift), origin.y() + (local.y() << shift),
        origin.z() + (local.z() << shift));
}

/// Index coordinates bccvdb reads lie within +-kIndexBound (see checkRootOrigin).
constexpr int kIndexBound = 1 << 29;

std::string coordText(const Coord& c)
{
    return "(" + std::to_string(c.x()) + ", " + std::to_string(c.y()) + ", " +
           std::to_string(c.z()) + ")";
}

template <typename TreeT> class TreeChecker
{
    using ValueT = typename TreeT::ValueType;
    using UpperT = typename TreeT::RootNodeType::ChildNodeType;
    using LowerT = typename UpperT::ChildNodeType;
    using LeafT = typename TreeT::LeafNodeType;
    static_assert(LeafT::TOTAL == 3 && LowerT::TOTAL == 7 && UpperT::TOTAL == 12, "a 5-4-3 tree");
    using UpperMask = MaskBits<UpperT::NUM_VALUES>;
    using LowerMask = MaskBits<LowerT::NUM_VALUES>;
    using LeafMask = MaskBits<LeafT::SIZE>;
    // Bool leaves store their values as a bit mask, and mask leaves store no values at all
    // (LeafNodeBool.h, LeafNodeMask.h); both store their origin with their buffers. Both trees'
    // other values are bools (a mask tree's ValueType is bool too).
    static constexpr bool kBoolValues = std::is_same<ValueT, bool>::value;
    static constexpr bool kMaskLeaves =
        std::is_same<typename LeafT::BuildType, openvdb::ValueMask>::value;
    static constexpr uint64_t kHalfBytes = sizeof(typename vio::RealToHalf<ValueT>::HalfT);
    static constexpr bool kReal = vio::RealToHalf<ValueT>::isReal;

    /// What the buffers' pass needs of the topology: where the leaves are.
    struct Upper {
        Coord origin;
        UpperMask children;
        std::vector<LowerMask> lowerChildren; // per child of this node, in mask order
    };

public:
    TreeChecker(Cursor& c, const StoredTree& tree, const std::string& where)
        : mC(c)
        , mTree(tree)
        , mWhere(where)
        , mMaskCompressed(tree.compression & vio::COMPRESS_ACTIVE_MASK)
        , mHalf(tree.halfFloat && kReal)
    {
    }

    TreeWalk run()
    {
        topology();
        buffers();
        TreeWalk w;
        w.nodes = mCounts;
        w.bounds = mBounds;
        w.activeBounds = mActive;
        w.leafColumns.assign(mColumns.begin(), mColumns.end());
        w.heapBytes = treeBytes<TreeT>(mCounts);
        w.valueType = openvdb::typeNameAsString<ValueT>();
        return w;
    }

private:
    /// "grid 1 of 2 ('x'): leaf (8, 0, 16)": the node being read, for messages.
    std::string node() const
    {
        return mWhere + ": " + mNodeKind + (mNodeKind[0] == 'r' ? "" : " " + coordText(mOrigin));
    }
    void at(const char* kind, const Coord& origin)
    {
        mNodeKind = kind;
        mOrigin = origin;
    }

    Coord coord(const char* field)
    {
        int32_t v[3];
        mC.read(v, sizeof(v), mWhere, field);
        return Coord(v[0], v[1], v[2]);
    }

    /// A value of the tree's type, stored whole (never as a half); a bool must be 0 or 1, or
    /// reading it would be undefined.
    void value(const char* field)
    {
        const uint64_t where = mC.pos();
        unsigned char bytes[sizeof(ValueT)];
        mC.read(bytes, sizeof(ValueT), mWhere, field);
        if (kBoolValues && bytes[0] > 1) {
            refuse(node(), ": the ", field, " at byte ", where, " is ", int(bytes[0]),
                ", not a bool (0 or 1)");
        }
    }

    void checkBools(const unsigned char* b, uint64_t n, uint64_t chunkAt)
    {
        for (uint64_t i = 0; i < n; ++i) {
            if (b[i] > 1) {
                refuse(node(), ": value ", i, " of the chunk at byte ", chunkAt, " is ",
                    int(b[i]), ", not a bool (0 or 1)");
            }
        }
    }

    template <typename MaskT> MaskT mask(const char* field)
    {
        MaskT m;
        mC.read(m.words.data(), MaskT::kBytes, mWhere, field);
        return m;
    }

    // ----- topology

    void topology()
    {
        at("root", Coord());
        const uint64_t bufferAt = mC.pos();
        const auto bufferCount = mC.get<int32_t>(mWhere, "tree's buffer count");
        if (bufferCount != 1) {
            refuse(mWhere, ": the tree's buffer count at byte ", bufferAt, " is ", bufferCount,
                ", not 1 (the only count OpenVDB writes)");
        }
        value("background value");
        const uint64_t countsAt = mC.pos();
        const auto tiles = mC.get<uint32_t>(mWhere, "root tile count");
        const auto children = mC.get<uint32_t>(mWhere, "root child count");
        constexpr uint64_t tileBytes = 12 + sizeof(ValueT) + 1;
        constexpr uint64_t childMinBytes = 12 + 2 * UpperMask::kBytes + 1;
        if (tiles * tileBytes + children * childMinBytes > mC.left()) {
            refuse(mWhere, ": the root's ", tiles, " tiles and ", children,
                " children (counts at byte ", countsAt, ") need at least ",
                tiles * tileBytes + children * childMinBytes, " bytes, more than ",
                mC.leftText());
        }
        // OpenVDB keys the root's table by these origins and reads the children's buffers in
        // the table's order: origins out of order, repeated or not on a node's corner would
        // put that reading out of step with the file's (or lose nodes), and OpenVDB writes
        // none of them.
        std::vector<Coord> tileOrigins;
        for (uint32_t i = 0; i < tiles; ++i) {
            const uint64_t originAt = mC.pos();
            const Coord o = coord("root tile origin");
            at("root tile", o);
            checkRootOrigin(o, originAt, tileOrigins.empty() ? nullptr : &tileOrigins.back());
            tileOrigins.push_back(o);
            value("root tile value");
            const uint64_t activeAt = mC.pos();
            const auto active = mC.get<unsigned char>(mWhere, "root tile's active flag");
            if (active > 1) {
                refuse(node(), ": the active flag at byte ", activeAt, " is ", int(active),
                    ", not a bool (0 or 1)");
            }
            if (active) {
                mBounds.expand(openvdb::CoordBBox::createCube(o, int(UpperT::DIM)));
                mActive.expand(openvdb::CoordBBox::createCube(o, int(UpperT::DIM)));
            }
        }
        for (uint32_t i = 0; i < children; ++i) {
            const uint64_t originAt = mC.pos();
            const Coord o = coord("root child origin");
            at("upper internal node", o);
            checkRootOrigin(o, originAt, mUppers.empty() ? nullptr : &mUppers.back().origin);
            if (std::binary_search(tileOrigins.begin(), tileOrigins.end(), o)) {
                refuse(node(), ": the origin at byte ", originAt, " is also a root tile's");
            }
            upperTopology(o);
        }
    }

    void checkRootOrigin(const Coord& o, uint64_t originAt, const Coord* previous)
    {
        constexpr int corner = int(UpperT::DIM) - 1;
        if ((o.x() & corner) || (o.y() & corner) || (o.z() & corner)) {
            refuse(node(), ": the origin at byte ", originAt, " is not a multiple of ",
                corner + 1);
        }
        // bccvdb's index arithmetic (the interleaved BCC layout doubles index differences,
        // neighbours are a step or two away) has room for indices within +-2^29, not up to
        // int32's ends, where a single flipped bit of an origin puts a node.
        const int lo = -kIndexBound, hi = kIndexBound - corner - 1;
        for (int k = 0; k < 3; ++k) {
            if (o[k] < lo || o[k] > hi) {
                refuse(node(), ": the origin at byte ", originAt, " is outside the index range ",
                    lo, " to ", kIndexBound - 1, " that bccvdb reads");
            }
        }
        if (previous && !(*previous < o)) {
            refuse(node(), ": the origin at byte ", originAt, " does not follow ",
                coordText(*previous), " (OpenVDB writes the root's nodes in order)");
        }
    }

    template <typename MaskT>
    void checkMasks(const MaskT& children, const MaskT& values, uint64_t masksAt)
    {
        // A slot is a child or a value: OpenVDB never writes both, and would read a value
        // from a child pointer.
        if (children.overlaps(values)) {
            refuse(node(), ": the child and value masks at byte ", masksAt,
                " both have a bit on");
        }
    }

    void upperTopology(const Coord& origin)
    {
        Upper u;
        u.origin = origin;
        const uint64_t masksAt = mC.pos();
        u.children = mask<UpperMask>("upper node child mask");
        const UpperMask values = mask<UpperMask>("upper node value mask");
        checkMasks(u.children, values, masksAt);
        compressedValues(UpperT::NUM_VALUES, values);
        values.forEachOn([&](Index n) {
            mBounds.expand(openvdb::CoordBBox::createCube(childOrigin<UpperT>(origin, n), int(LowerT::DIM)));
            mActive.expand(openvdb::CoordBBox::createCube(childOrigin<UpperT>(origin, n), int(LowerT::DIM)));
        });
        u.children.forEachOn([&](Index n) {
            const Coord lower = childOrigin<UpperT>(origin, n);
            at("lower internal node", lower);
            const uint64_t lowerAt = mC.pos();
            const LowerMask leaves = mask<LowerMask>("lower node child mask");
            const LowerMask lowerValues = mask<LowerMask>("lower node value mask");
            checkMasks(leaves, lowerValues, lowerAt);
            compressedValues(LowerT::NUM_VALUES, lowerValues);
            const Index leafCount = leaves.countOn();
            // Where the leaves and active tiles are, and the leaves per column.
            std::uint64_t perColumn[LowerT::DIM / LeafT::DIM] = {};
            leaves.forEachOn([&](Index m) {
                const Coord o = childOrigin<LowerT>(lower, m);
                mBounds.expand(openvdb::CoordBBox::createCube(o, int(LeafT::DIM)));
                ++perColumn[(o.x() - lower.x()) >> LeafT::TOTAL];
            });
            lowerValues.forEachOn([&](Index m) {
                mBounds.expand(openvdb::CoordBBox::createCube(childOrigin<LowerT>(lower, m), int(LeafT::DIM)));
                mActive.expand(openvdb::CoordBBox::createCube(childOrigin<LowerT>(lower, m), int(LeafT::DIM)));
            });
            for (Index k = 0; k < LowerT::DIM / LeafT::DIM; ++k) {
                if (perColumn[k]) mColumns[(lower.x() >> LeafT::TOTAL) + int(k)] += perColumn[k];
            }
            // LeafNode::readTopology: the value mask (or a mask leaf's values), nothing else.
            mC.skip(leafCount * LeafMask::kBytes, mWhere, "leaf value masks");
            mCounts.leaves += leafCount;
            ++mCounts.lowers;
            u.lowerChildren.push_back(leaves);
        });
        ++mCounts.uppers;
        mUppers.push_back(std::move(u));
    }

    // ----- buffers

    void buffers()
    {
        for (const Upper& u : mUppers) {
            size_t i = 0;
            u.children.forEachOn([&](Index n) {
                const Coord lower = childOrigin<UpperT>(u.origin, n);
                u.lowerChildren[i++].forEachOn(
                    [&](Index m) { leafBuffers(childOrigin<LowerT>(lower, m)); });
            });
        }
    }

    void leafBuffers(const Coord& origin)
    {
        at("leaf", origin);
        if constexpr (kBoolValues) {
            // Bool leaves: value mask, origin, values mask; mask leaves: values mask, origin.
            const bool isBool = !kMaskLeaves;
            mC.skip(LeafMask::kBytes, mWhere, isBool ? "leaf value mask" : "mask leaf's values");
            const uint64_t originAt = mC.pos();
            const Coord stored = coord("leaf origin");
            if (stored != origin) {
                refuse(node(), ": the origin stored at byte ", originAt, " is ",
                    coordText(stored), ", not where its parent puts it");
            }
            if (isBool) mC.skip(LeafMask::kBytes, mWhere, "bool leaf's values");
            mActive.expand(openvdb::CoordBBox::createCube(origin, int(LeafT::DIM)));
        } else {
            const LeafMask values = mask<LeafMask>("leaf value mask");
            expandByActiveVoxels(origin, values);
            compressedValues(LeafT::SIZE, values);
        }
    }

    /// mActive grown by the on bits of a leaf's value mask: word x holds (y, z) at bit 8y + z.
    void expandByActiveVoxels(const Coord& origin, const LeafMask& values)
    {
        uint64_t any = 0;
        int x0 = 8, x1 = -1;
        for (int x = 0; x < 8; ++x) {
            if (!values.words[size_t(x)]) continue;
            any |= values.words[size_t(x)];
            x0 = std::min(x0, x);
            x1 = x;
        }
        if (!any) return;
        int y0 = 8, y1 = -1;
        uint64_t zs = 0;
        for (int y = 0; y < 8; ++y) {
            const uint64_t row = (any >> (8 * y)) & 0xff;
            if (!row) continue;
            y0 = std::min(y0, y);
            y1 = y;
            zs |= row;
        }
        const int z0 = __builtin_ctzll(zs), z1 = 63 - __builtin_clzll(zs);
        mActive.expand(openvdb::CoordBBox(origin + Coord(x0, y0, z0), origin + Coord(x1, y1, z1)));
    }

    // ----- values, as io::readCompressedValues reads them

    template <typename MaskT> void compressedValues(Index count, const MaskT& valueMask)
    {
        const uint64_t flagAt = mC.pos();
        const auto flag = mC.get<int8_t>(mWhere, "mask-compression byte");
        if (flag < vio::NO_MASK_OR_INACTIVE_VALS || flag > vio::NO_MASK_AND_ALL_VALS) {
            refuse(node(), ": the mask-compression byte at byte ", flagAt, " is ", int(flag),
                ", not one of OpenVDB's (0 to 6)");
        }
        if (!mMaskCompressed && flag != vio::NO_MASK_AND_ALL_VALS) {
            refuse(node(), ": the mask-compression byte at byte ", flagAt, " is ", int(flag),
                ", but the grid is stored without active-mask compression (where it is 6)");
        }
        if (flag == vio::NO_MASK_AND_ONE_INACTIVE_VAL || flag == vio::MASK_AND_ONE_INACTIVE_VAL ||
            flag == vio::MASK_AND_TWO_INACTIVE_VALS) {
            value("inactive value");
            if (flag == vio::MASK_AND_TWO_INACTIVE_VALS) value("second inactive value");
        }
        if (flag == vio::MASK_AND_NO_INACTIVE_VALS || flag == vio::MASK_AND_ONE_INACTIVE_VAL ||
            flag == vio::MASK_AND_TWO_INACTIVE_VALS) {
            mC.skip(MaskT::kBytes, mWhere, "selection mask");
        }
        const bool activeOnly = mMaskCompressed && flag != vio::NO_MASK_AND_ALL_VALS;
        const uint64_t stored = activeOnly ? valueMask.countOn() : count;
        if (mHalf) {
            // io::HalfReader reads nothing at all for no values.
            if (stored > 0) chunk(stored * kHalfBytes, false);
        } else {
            chunk(stored * sizeof(ValueT), kBoolValues);
        }
    }

    /// One chunk of @a expected bytes as io::readData reads it; Blosc is tried before zip.
    void chunk(uint64_t expected, bool bools)
    {
        if (mTree.compression & vio::COMPRESS_BLOSC) {
            bloscChunk(expected, bools);
        } else if (mTree.compression & vio::COMPRESS_ZIP) {
            zipChunk(expected, bools);
        } else {
            storedValues(expected, bools, mC.pos());
        }
    }

    void storedValues(uint64_t bytes, bool bools, uint64_t chunkAt)
    {
        if (!bools) {
            mC.skip(bytes, mWhere, "node values");
            return;
        }
        std::vector<unsigned char> b(bytes);
        mC.read(b.data(), bytes, mWhere, "node values");
        checkBools(b.data(), bytes, chunkAt);
    }

    /// The 64-bit size field before a compressed chunk: negative (or zero) for values stored as
    /// they are, which OpenVDB copies into the node's buffer before it compares the size with
    /// the buffer's, so only the exact size is safe.
    int64_t chunkSize(const char* codec, uint64_t expected, uint64_t sizeAt)
    {
        const auto size = mC.get<int64_t>(mWhere, "chunk size");
        if (size <= 0 && size != -int64_t(expected)) {
            refuse(node(), ": the ", codec, " chunk size at byte ", sizeAt, " is ", size,
                " (values stored uncompressed), but the node's values take exactly ", expected,
                " bytes");
        }
        if (size > 0 && uint64_t(size) > mC.left()) {
            refuse(node(), ": the ", codec, " chunk size ", size, " at byte ", sizeAt,
                " is more than ", mC.leftText());
        }
        return size;
    }

    void bloscChunk(uint64_t expected, bool bools)
    {
        const uint64_t sizeAt = mC.pos();
        const int64_t size = chunkSize("Blosc", expected, sizeAt);
        if (size <= 0) return storedValues(expected, bools, sizeAt + 8);
        // Blosc never takes more than its header beyond what it packs.
        if (uint64_t(size) < BLOSC_MIN_HEADER_LENGTH ||
            uint64_t(size) > expected + BLOSC_MAX_OVERHEAD) {
            refuse(node(), ": the Blosc chunk size ", size, " at byte ", sizeAt,
                " is not between ", BLOSC_MIN_HEADER_LENGTH, " and ", expected + BLOSC_MAX_OVERHEAD,
                ", as a Blosc chunk of the node's ", expected, " bytes is");
        }
        std::vector<unsigned char> packed(static_cast<size_t>(size));
        mC.read(packed.data(), packed.size(), mWhere, "Blosc chunk");
        // OpenVDB hands Blosc the chunk with room for the node's bytes only; Blosc takes the
        // chunk's length and what it unpacks to from its own header.
        size_t nbytes = 0, cbytes = 0, blocksize = 0;
        blosc_cbuffer_sizes(packed.data(), &nbytes, &cbytes, &blocksize);
        if (cbytes != packed.size()) {
            refuse(node(), ": the Blosc chunk at byte ", sizeAt + 8, " says it is ", cbytes,
                " bytes long, but its size field says ", size);
        }
        if (nbytes != expected) {
            refuse(node(), ": the Blosc chunk at byte ", sizeAt + 8, " unpacks to ", nbytes,
                " bytes, but the node's values take exactly ", expected);
        }
        size_t validBytes = 0;
        if (blosc_cbuffer_validate(packed.data(), packed.size(), &validBytes) != 0 ||
            validBytes != expected) {
            refuse(node(), ": Blosc does not accept the chunk at byte ", sizeAt + 8);
        }
        if (!bools) return;
        std::vector<unsigned char> b(expected);
        if (expected > 0 && blosc_decompress_ctx(packed.data(), b.data(), b.size(), 1) !=
                                int(expected)) {
            refuse(node(), ": the Blosc chunk at byte ", sizeAt + 8, " does not unpack");
        }
        checkBools(b.data(), expected, sizeAt + 8);
    }

    void zipChunk(uint64_t expected, bool bools)
    {
        const uint64_t sizeAt = mC.pos();
        const int64_t size = chunkSize("zip", expected, sizeAt);
        if (size <= 0) return storedValues(expected, bools, sizeAt + 8);
        // io::zipToStream keeps a compressed chunk only when it is the smaller.
        if (uint64_t(size) >= expected) {
            refuse(node(), ": the zip chunk size ", size, " at byte ", sizeAt,
                " is not less than the node's ", expected, " bytes, as OpenVDB's are");
        }
        if (!bools) {
            mC.skip(uint64_t(size), mWhere, "zip chunk");
            return;
        }
        std::vector<unsigned char> packed(static_cast<size_t>(size));
        mC.read(packed.data(), packed.size(), mWhere, "zip chunk");
        std::vector<unsigned char> b(expected);
        uLongf unpacked = uLongf(expected);
        if (uncompress(b.data(), &unpacked, packed.data(), uLong(packed.size())) != Z_OK ||
            unpacked != expected) {
            refuse(node(), ": the zip chunk at byte ", sizeAt + 8, " does not unpack to ",
                expected, " bytes");
        }
        checkBools(b.data(), expected, sizeAt + 8);
    }

    Cursor& mC;
    const StoredTree& mTree;
    const std::string& mWhere;
    const bool mMaskCompressed;
    const bool mHalf; ///< values stored as halves (a floating-point tree saved as half float)
    std::vector<Upper> mUppers;
    TreeNodeCounts mCounts;
    const char* mNodeKind = "root";
    Coord mOrigin;
    openvdb::CoordBBox mBounds, mActive;
    std::map<int, std::uint64_t> mColumns;
};

/// The grid types whose trees TreeChecker walks: OpenVDB's registered grids, less points.
template <typename... Grids> struct GridTypeList {
    static bool has(const std::string& type) { return ((type == Grids::gridType()) || ...); }

    static TreeWalk walk(Cursor& c, const StoredTree& tree, const std::string& where)
    {
        TreeWalk w;
        const bool walked =
            ((tree.gridType == Grids::gridType() &&
                 (w = TreeChecker<typename Grids::TreeType>(c, tree, where).run(), true)) ||
                ...);
        if (!walked) {
            refuse(where, ": grid type '", printable(tree.gridType),
                "' is not one bccvdb reads (the 5-4-3 trees of bool, mask, float, double, int32, "
                "int64, vec3i, vec3s and vec3d values)");
        }
        return w;
    }
};

using CheckedGridTypes = GridTypeList<openvdb::BoolGrid, openvdb::MaskGrid, openvdb::FloatGrid,
    openvdb::DoubleGrid, openvdb::Int32Grid, openvdb::Int64Grid, openvdb::Vec3IGrid,
    openvdb::Vec3SGrid, openvdb::Vec3DGrid>;

} // namespace

bool isCheckedGridType(const std::string& gridType) { return CheckedGridTypes::has(gridType); }

TreeWalk checkTree(Cursor& c, const StoredTree& tree, const std::string& where)
{
    return CheckedGridTypes::walk(c, tree, where);
}

} // namespace detail
} // namespace bccvdb

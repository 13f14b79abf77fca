// vdb_bcc_mpi: vdb_bcc's `-read F.vdb -mesh ... -write OUT.ply` on many processes (MPI; issue 14,
// part 3; docs/regions.md, "Many machines"). Rank 0 checks the file and hands what it found to
// the others; the volume's anchors are cut into slabs along x balanced by their leaves
// (SlabPartition.h); each rank reads its slab and a margin from the shared file, finds where
// near its slab's start the mesh can be cut (RegionColumns.h), meshes the stretch from there to
// where the next rank cuts (in pieces, each written into vertex records at once), exchanges the
// global indices of the points its triangles share with its neighbours, and writes its records
// into one PLY file with MPI-IO at offsets from an exclusive scan of the ranks' record bytes.
// The file is byte for byte the one `vdb_bcc -read F.vdb -mesh ... -write OUT.ply` writes. An error on any rank ends every rank
// with the same one-line message and a non-zero exit, and leaves nothing under the target name.
//
//     mpirun -np 4 vdb_bcc_mpi [-limit max_memory=8G] -read big.vdb [grid=NAME]
//         -mesh [method=mmh iso=0 weld=on snap=0 normals=gradient boundary=active threads=0]
//         -write out.ply [format=binary]
//
// BCCVDB_MPI_PIECE_BLOCKS=N (6 or more): the spacing, in blocks, of the planes where a rank's
// pieces may end (by default about an eighth of its stretch, at least 16); for the tests.
#include "ToolArgs.h"
#include "vdb_bcc_actions.h"

#include <bccvdb/core/ErrorMessage.h>
#include <bccvdb/core/Gradient.h>
#include <bccvdb/core/Interrupt.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/extract/Region.h>
#include <bccvdb/extract/RegionColumns.h>
#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/io/PlyStreamWriter.h>
#include <bccvdb/io/VdbSlabReader.h>
#include <bccvdb/outofcore/SlabPartition.h>

#include <openvdb/openvdb.h>

#include <tbb/global_control.h>

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

namespace {

using namespace bccvdb;
using namespace bccvdb::tool;

/// A failure every rank agreed on (Ranks::collectively()): the first failing rank's message.
struct AgreedFailure {
    std::string message; ///< "error: ..." or a usage message, as vdb_bcc words it
    int exitCode = 1;
    int rank = 0;
};

/// MPI_COMM_WORLD, and the one way the ranks run a step that can fail: every rank runs it, and
/// if it failed on any, every rank throws the same AgreedFailure, so that no rank waits for
/// others in a collective call they never reach.
struct Ranks {
    int rank = 0, size = 1;
    Ranks()
    {
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        MPI_Comm_size(MPI_COMM_WORLD, &size);
    }

    template <typename F> void collectively(F&& step) const
    {
        std::string message;
        int code = 0;
        try {
            step();
        } catch (const UsageError& e) {
            message = e.what();
            code = 2;
        } catch (const InterruptedError&) {
            message = "interrupted";
            code = 130;
        } catch (const openvdb::Exception& e) {
            message = "error: " + errorMessage(e);
            code = 1;
        } catch (const std::bad_alloc&) {
            message = "error: out of memory";
            code = 1;
        } catch (const std::exception& e) {
            message = std::string("error: ") + e.what();
            code = 1;
        }
        int mine = code != 0 ? rank : size, first = size;
        MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
        if (first == size) return;
        int length = int(message.size());
        MPI_Bcast(&code, 1, MPI_INT, first, MPI_COMM_WORLD);
        MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD);
        message.resize(size_t(length));
        MPI_Bcast(message.data(), length, MPI_CHAR, first, MPI_COMM_WORLD);
        throw AgreedFailure{message, code, first};
    }

    /// @a bytes of rank @a root on every rank.
    void broadcast(std::string& bytes, int root) const
    {
        std::uint64_t n = bytes.size();
        MPI_Bcast(&n, 1, MPI_UINT64_T, root, MPI_COMM_WORLD);
        bytes.resize(size_t(n));
        MPI_Bcast(bytes.data(), int(n), MPI_CHAR, root, MPI_COMM_WORLD);
    }
    std::uint64_t exclusiveSum(std::uint64_t v) const
    {
        std::uint64_t below = 0;
        MPI_Exscan(&v, &below, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
        return rank == 0 ? 0 : below;
    }
    std::uint64_t sum(std::uint64_t v) const
    {
        std::uint64_t s = 0;
        MPI_Allreduce(&v, &s, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
        return s;
    }
    double most(double v) const
    {
        double m = 0;
        MPI_Allreduce(&v, &m, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
        return m;
    }
    template <typename T> std::vector<T> gather(T v, MPI_Datatype type) const
    {
        std::vector<T> all(static_cast<size_t>(size));
        MPI_Allgather(&v, 1, type, all.data(), 1, type, MPI_COMM_WORLD);
        return all;
    }
};

/// What the command line asks for.
struct Job {
    std::optional<Action> limit, mesh;
    std::string input, grid, output;
    bool binary = true;
};

/// The vdb_bcc actions this tool runs, with vdb_bcc's declarations, so that each option is
/// checked as vdb_bcc checks it; the options that need a whole volume in one process, or another
/// file type, are refused after parsing.
Job parseJob(const std::vector<std::string>& args)
{
    std::vector<ActionSpec> specs;
    for (const ActionSpec& s : actionSpecs()) {
        if (s.name == "limit" || s.name == "read" || s.name == "mesh" || s.name == "write") specs.push_back(s);
    }
    const std::vector<Action> actions = parseArguments(args, specs);
    const char* usage = "give -read FILE.vdb -mesh [options] -write FILE.ply, in that order (-limit first if at all)";
    Job job;
    size_t i = 0;
    if (i < actions.size() && actions[i].name == "limit") job.limit = actions[i++];
    if (actions.size() != i + 3 || actions[i].name != "read" || actions[i + 1].name != "mesh" ||
        actions[i + 2].name != "write") {
        throw UsageError(usage);
    }
    const Action &read = actions[i], &mesh = actions[i + 1], &write = actions[i + 2];
    if (read.files.size() != 1 || lowerExtension(read.files[0]) != ".vdb") throw UsageError("-read takes one .vdb file here");
    for (const auto& o : read.options) {
        if (o.first != "grid" && o.first != "file") throw UsageError("-read " + o.first + "= is vdb_bcc's, not vdb_bcc_mpi's (only grid=)");
    }
    if (mesh.has("chunk")) throw UsageError("-mesh chunk=: vdb_bcc_mpi chooses the slabs itself (by the ranks' leaves)");
    if (mesh.get("normals", "gradient") == "mesh") {
        throw UsageError("-mesh normals=mesh needs the whole mesh in one process (use normals=gradient or none)");
    }
    if (mesh.get("method", "mmh") == "mc") throw UsageError("-mesh method=mc meshes Cartesian grids; vdb_bcc_mpi meshes BCC volumes");
    if (write.files.size() != 1 || lowerExtension(write.files[0]) != ".ply") {
        throw UsageError("-write takes one .ply file here (each rank writes its records at its own offset)");
    }
    for (const auto& o : write.options) {
        if (o.first != "format" && o.first != "file") throw UsageError("-write " + o.first + "= is for volumes; a mesh takes format=");
    }
    job.input = read.files[0];
    job.grid = read.get("grid");
    job.mesh = mesh;
    job.output = write.files[0];
    job.binary = write.get("format", "binary") != "ascii";
    return job;
}

/// Seconds since @a t0.
double since(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// How far a slab's region reads beyond it (Region.h).
constexpr int kReadHalo = kRegionReadHalo;
/// Planes after a rank's nominal start where it looks for a cut plane before giving up (then
/// the rank before it meshes on to the next rank's cut).
constexpr int kCutWindow = 64;
/// How far beyond a plane the slabs reach to judge it (RegionColumns.h).
constexpr int kCutReach = kRegionCutReach;

/// The fewest blocks between planes where a rank's pieces may end: a plane's slab cuts (8c - 8,
/// 8c, 8c + 8, 8c + 32) must come before the next plane's, and before the stretch's end.
constexpr std::int64_t kMinPieceBlocks = 6;

/// Blocks between the planes where a rank's pieces may end: 0, about an eighth of its stretch;
/// BCCVDB_MPI_PIECE_BLOCKS=N (kMinPieceBlocks or more) sets it, so that the tests make many
/// pieces of small volumes.
std::int64_t pieceBlocksFromEnvironment()
{
    const char* text = std::getenv("BCCVDB_MPI_PIECE_BLOCKS");
    if (!text || !*text) return 0;
    char* end = nullptr;
    const long n = std::strtol(text, &end, 10);
    if (*end != '\0' || n < kMinPieceBlocks || n > (1L << 20)) {
        throw UsageError("BCCVDB_MPI_PIECE_BLOCKS must be a number of blocks from " + std::to_string(kMinPieceBlocks) +
                         " on, not '" + std::string(text) + "'");
    }
    return n;
}

/// One rank's work: the samples it read, the slabs it holds, and what it took.
struct RankWork {
    std::shared_ptr<const BccFloatGrid> read; ///< the samples of its last read
    std::int64_t readFrom = 0, readTo = -1;   ///< the anchors whose slabs that read can mesh
    std::vector<RegionMesh> slabs;            ///< consecutive along x
    double readSeconds = 0, extractSeconds = 0, mergeSeconds = 0, encodeSeconds = 0;
    std::uint64_t pieces = 0; ///< of its stretch, meshed one after the other
};

/// What a rank makes of its stretch, piece by piece: its points as PLY vertex records, with
/// their keys; its triangles, each corner an index into the stretch's points or
/// MeshColumns::kForeignCorner (another rank's point, its key the next of foreignKeys); and the
/// stretch's figures, summed as the whole extraction counts them. Records and triangles stay
/// one buffer a piece (each sized once: a buffer grown piece by piece is copied, and its fresh
/// pages faulted in, over and over; that cost 3 s of 33 on the radius-1200 sphere).
struct RankStretch {
    std::vector<std::uint64_t> pointKeys; ///< ascending: each piece's follow the one before
    std::vector<std::string> vertexBytes;
    std::vector<std::vector<openvdb::Vec3I>> triangles;
    std::vector<std::uint64_t> foreignKeys;
    ExtractionStats stats;

    std::uint64_t triangleCount() const
    {
        std::uint64_t n = 0;
        for (const auto& t : triangles) n += t.size();
        return n;
    }
};

/// The bytes of @a pieces together.
std::uint64_t totalBytes(const std::vector<std::string>& pieces)
{
    std::uint64_t n = 0;
    for (const std::string& p : pieces) n += p.size();
    return n;
}

/// Append the piece @a m (the next stretch along x) to @a out: its vertex records are written
/// now, so that its points need not be kept.
void appendPiece(RankStretch& out, MeshColumns&& m, const std::vector<openvdb::Vec3s>& normals, bool binary)
{
    if (out.pointKeys.size() + m.pointKeys.size() >= MeshColumns::kForeignCorner) {
        throw openvdb::ValueError("a rank's stretch holds more than 2^32 - 1 points: run on more ranks");
    }
    const size_t record = normals.empty() ? 12 : 24;
    if (binary) checkAllocation(m.points.size() * record, "vertex records");
    out.vertexBytes.emplace_back();
    if (binary) out.vertexBytes.back().reserve(m.points.size() * record);
    appendPlyVertexBytes(out.vertexBytes.back(), m.points, normals, binary);
    std::vector<openvdb::Vec3s>().swap(m.points);
    const auto first = openvdb::Index32(out.pointKeys.size());
    out.pointKeys.insert(out.pointKeys.end(), m.pointKeys.begin(), m.pointKeys.end());
    for (openvdb::Vec3I& t : m.triangles) {
        for (int k = 0; k < 3; ++k) {
            if (t[k] != MeshColumns::kForeignCorner) t[k] += first;
        }
    }
    out.triangles.push_back(std::move(m.triangles));
    out.foreignKeys.insert(out.foreignKeys.end(), m.foreignKeys.begin(), m.foreignKeys.end());
    out.stats += m.stats;
}

/// Name the corners that are points of another piece of this rank's stretch by their index, in
/// place; the foreign corners left are other ranks' points.
void resolveOwnCorners(RankStretch& s)
{
    std::vector<std::uint64_t> others;
    size_t f = 0;
    for (auto& piece : s.triangles) {
        for (openvdb::Vec3I& t : piece) {
            for (int k = 0; k < 3; ++k) {
                if (t[k] != MeshColumns::kForeignCorner) continue;
                const std::uint64_t key = s.foreignKeys[f++];
                auto it = std::lower_bound(s.pointKeys.begin(), s.pointKeys.end(), key);
                if (it != s.pointKeys.end() && *it == key) {
                    t[k] = openvdb::Index32(it - s.pointKeys.begin());
                } else {
                    others.push_back(key);
                }
            }
        }
    }
    if (f != s.foreignKeys.size()) throw std::logic_error("foreign corners and their keys disagree");
    s.foreignKeys.swap(others);
}

/// Read the samples that slabs of anchors [@a x0, @a x1) need (their cells and blocks' scan
/// reach kReadHalo beyond), dropping the slabs and samples held.
void readFor(RankWork& w, const VdbSlabReader& file, const VdbSlabReader::Volume& v, std::int64_t x0, std::int64_t x1)
{
    w.slabs.clear();
    w.read.reset();
    const auto t0 = std::chrono::steady_clock::now();
    w.read = std::make_shared<const BccFloatGrid>(file.readSlab(v, int(x0) - kReadHalo, int(x1) + kReadHalo));
    w.readFrom = x0;
    w.readTo = x1;
    w.readSeconds += since(t0);
}

/// Append the region meshes of the slabs between consecutive @a cuts (anchor x), spanning
/// @a domain in y and z, from the samples read (which must hold them).
void extractSlabs(RankWork& w, const openvdb::CoordBBox& domain, const std::vector<std::int64_t>& cuts, double iso,
    Method method, const ExtractionOptions& opt)
{
    if (cuts.size() < 2) return;
    if (!w.read || cuts.front() < w.readFrom || cuts.back() > w.readTo) throw std::logic_error("slabs beyond the read");
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t i = 0; i + 1 < cuts.size(); ++i) {
        openvdb::CoordBBox box = domain;
        box.min().setX(int(cuts[i]));
        box.max().setX(int(cuts[i + 1]) - 1);
        w.slabs.push_back(extractRegion(*w.read, box, iso, method, opt));
    }
    w.extractSeconds += since(t0);
}

/// The slab cuts from @a x0 to @a x1 (clipped to the domain's anchors [d0, d1)): every block
/// plane in the @a fine ranges, no other.
std::vector<std::int64_t> slabCuts(std::int64_t x0, std::int64_t x1, std::int64_t d0, std::int64_t d1,
    const std::vector<std::pair<std::int64_t, std::int64_t>>& fine)
{
    x0 = std::max(x0, d0);
    x1 = std::min(x1, d1);
    std::vector<std::int64_t> cuts;
    if (x1 <= x0) return cuts;
    cuts.push_back(x0);
    for (const auto& [a, b] : fine) {
        for (std::int64_t x = (a + 7) & ~std::int64_t(7); x <= b; x += 8) {
            if (x > x0 && x < x1) cuts.push_back(x);
        }
    }
    cuts.push_back(x1);
    std::sort(cuts.begin(), cuts.end());
    cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
    return cuts;
}

/// MPI-IO's write of @a bytes at @a offset, in pieces an int counts.
void writeAt(MPI_File fh, std::uint64_t offset, const std::string& bytes, const std::string& path)
{
    const std::uint64_t piece = std::uint64_t(1) << 30;
    for (std::uint64_t done = 0; done < bytes.size(); done += piece) {
        const int n = int(std::min<std::uint64_t>(piece, bytes.size() - done));
        MPI_Status status;
        const int rc = MPI_File_write_at(fh, MPI_Offset(offset + done), bytes.data() + done, n, MPI_CHAR, &status);
        int written = 0;
        MPI_Get_count(&status, MPI_CHAR, &written);
        if (rc != MPI_SUCCESS || written != n) {
            char text[MPI_MAX_ERROR_STRING];
            int len = 0;
            MPI_Error_string(rc, text, &len);
            OPENVDB_THROW(openvdb::IoError, "cannot write '" << path << "': "
                                                             << (rc != MPI_SUCCESS ? std::string(text, size_t(len)) : "a short write"));
        }
    }
}

int run(const Ranks& ranks, const std::vector<std::string>& args)
{
    const auto t0 = std::chrono::steady_clock::now();
    Job job;
    std::int64_t pieceBlocks = 0;
    ranks.collectively([&] {
        job = parseJob(args);
        pieceBlocks = pieceBlocksFromEnvironment();
    });
    ToolState state; // -limit's and -mesh's options, as vdb_bcc reads them
    state.inputs = {job.input};
    if (job.limit) {
        ranks.collectively([&] {
            // Each rank's own bound; rank 0 says it.
            std::ostringstream quiet;
            std::streambuf* out = ranks.rank == 0 ? nullptr : std::cout.rdbuf(quiet.rdbuf());
            try {
                runAction(*job.limit, state);
            } catch (...) {
                if (out) std::cout.rdbuf(out);
                throw;
            }
            if (out) std::cout.rdbuf(out);
        });
    }

    // Rank 0 checks the file, and will write the PLY under a temporary name beside the target
    // (created now, so that a folder that cannot take it fails before any work).
    std::unique_ptr<VdbSlabReader> file;
    std::unique_ptr<AtomicFile> ply;
    std::string checked;
    ranks.collectively([&] {
        if (ranks.rank != 0) return;
        file = std::make_unique<VdbSlabReader>(job.input);
        file->volume(job.grid); // a missing or ambiguous volume, refused here
        checked = file->serialize();
        ply = std::make_unique<AtomicFile>(job.output, std::vector<std::string>{job.input});
    });
    ranks.broadcast(checked, 0);
    const double checkSeconds = since(t0);
    Method method = Method::MMH;
    double iso = 0;
    ExtractionOptions opt;
    const VdbSlabReader::Volume* v = nullptr;
    openvdb::CoordBBox domain;
    SlabPartition partition;
    std::unique_ptr<tbb::global_control> threads;
    // The ranks on one machine share its cores (a collective call: outside the step below).
    int perNode = 1;
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
    MPI_Comm_size(node, &perNode);
    MPI_Comm_free(&node);
    ranks.collectively([&] {
        if (ranks.rank != 0) file = std::make_unique<VdbSlabReader>(VdbSlabReader::deserialize(checked));
        v = &file->volume(job.grid);
        method = methodOption(*job.mesh, Method::MMH);
        iso = meshIsovalue(*job.mesh, v->name, v->gridClass);
        opt = meshExtractionOptions(*job.mesh, state);
        opt.gradientNormals = false; // per point of the stretch, below
        const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
        if (opt.threads == 0) opt.threads = std::max(1, hw / std::max(1, perNode));
        threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(opt.threads));
        domain = regionDomain(v->bounds[0], v->bounds[1], method);
        if (domain.empty()) OPENVDB_THROW(openvdb::ValueError, "'" << v->name << "' is empty");
        partition = partitionSlabs(*v, domain, ranks.size);
    });
    const bool normals = meshExtractionOptions(*job.mesh, state).gradientNormals;
    const std::vector<std::int64_t>& nominal = partition.begins;
    const std::int64_t d0 = std::int64_t(domain.min().x()) & ~std::int64_t(7), d1 = std::int64_t(domain.max().x()) + 1;
    const std::int64_t X0 = nominal[size_t(ranks.rank)], X1 = nominal[size_t(ranks.rank) + 1];
    const std::int64_t kNone = std::numeric_limits<std::int64_t>::max();

    // 1. Each rank reads its slab with margins and finds the first cut plane at or after its
    //    nominal start (within kCutWindow), from slabs a block wide near the start, so that the
    //    stretch can start at any plane there. The read reaches on to where the next rank can
    //    cut, so that step 2 meshes the stretch from it.
    RankWork w;
    std::int64_t myCut = kNone;
    float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
    ranks.collectively([&] {
        if (X1 <= X0) return; // no leaves here: nothing to look for
        readFor(w, *file, *v, std::max(X0 - kCutReach, d0), std::min(X1 + kCutWindow + 8, d1));
        extractSlabs(w, domain,
            slabCuts(X0 - kCutReach, std::min(X1 + kCutReach, X0 + kCutWindow + kCutReach + 8), d0, d1, {{X0 - 8, X0 + kCutWindow + 8}}),
            iso, method, opt);
        if (ranks.rank == 0 || w.slabs.empty()) return;
        // The planes the slabs can judge: 24 indices inside them, and before the next rank's
        // start. (>> 3: block indices round down, negative ones too.)
        const std::int64_t first = std::max(X0, std::int64_t(w.slabs.front().region.min().x()) + kCutReach) >> 3;
        const std::int64_t last = std::min({(X0 + kCutWindow) >> 3, (X1 >> 3) - 1,
            (std::int64_t(w.slabs.back().region.max().x()) + 1 - kCutReach) >> 3});
        const std::vector<std::int64_t> planes = regionCutPlanes(w.slabs, first, last);
        if (!planes.empty()) myCut = planes.front();
    });
    std::vector<std::int64_t> cut = ranks.gather(myCut, MPI_INT64_T);
    cut.push_back(nominal.back() >> 3);
    cut[0] = nominal.front() >> 3;
    for (int r = ranks.size - 1; r >= 1; --r) {
        if (cut[size_t(r)] == kNone) cut[size_t(r)] = cut[size_t(r) + 1]; // the rank before meshes on
    }
    const std::int64_t b = cut[size_t(ranks.rank)], e = cut[size_t(ranks.rank) + 1];

    // 2. The stretch [b, e), in pieces of about an eighth of it (at least 16 blocks) that end at
    //    cut planes, each made (meshColumns) as soon as the slabs reach past its end, its vertex
    //    records written at once: a rank holds its triangles, keys and records, and only one
    //    piece's slabs and merge at a time. Slabs are cut at b and e and at the planes where a
    //    piece may end, with a block-wide slab on each side of those (the only slabs two pieces
    //    share, copied); step 1's slabs serve where they follow on from b (a rank after this one
    //    that found no cut plane moves e further; then the read may not reach, and is redone).
    RankStretch s;
    ranks.collectively([&] {
        if (e <= b) {
            w.slabs.clear();
            w.read.reset();
            return;
        }
        const std::int64_t from = std::max(b * 8 - 8, d0), to = std::min(e * 8 + 8, d1);
        auto straddled = [&](std::int64_t x) {
            for (const RegionMesh& slab : w.slabs) {
                if (slab.region.min().x() < x && std::int64_t(slab.region.max().x()) + 1 > x) return true;
            }
            return false;
        };
        auto before = [&](std::int64_t x) { // the first slab at or past x
            return std::find_if(w.slabs.begin(), w.slabs.end(), [&](const RegionMesh& slab) { return slab.region.min().x() >= x; });
        };
        w.slabs.erase(w.slabs.begin(), before(from));
        w.slabs.erase(before(to), w.slabs.end());
        const bool reuse = !w.slabs.empty() && w.slabs.front().region.min().x() == from && !straddled(b * 8) &&
                           !straddled(e * 8) && w.read && from >= w.readFrom && to <= w.readTo;
        if (!reuse) {
            if (w.read && from >= w.readFrom && to <= w.readTo) {
                w.slabs.clear();
            } else {
                readFor(w, *file, *v, from, to);
            }
        }
        const std::int64_t held = w.slabs.empty() ? from : std::int64_t(w.slabs.back().region.max().x()) + 1;
        // Where a piece may end (block planes), and the slabs' cuts from the slabs held on.
        const std::int64_t q = pieceBlocks > 0 ? pieceBlocks : std::max<std::int64_t>(16, (e - b + 7) / 8);
        std::vector<std::int64_t> ends, cuts = {b * 8, e * 8, to};
        auto heldCut = [&](std::int64_t x) {
            return x == held || std::any_of(w.slabs.begin(), w.slabs.end(), [&](const RegionMesh& slab) { return slab.region.min().x() == x; });
        };
        for (std::int64_t c = b + q; c + kMinPieceBlocks <= e; c += q) {
            if (c * 8 + 8 <= held) {
                // Among step 1's block-wide slabs.
                if (heldCut(c * 8 - 8) && heldCut(c * 8) && heldCut(c * 8 + 8)) ends.push_back(c);
            } else if (c * 8 - 8 >= held) {
                ends.push_back(c);
                for (std::int64_t x : {c * 8 - 8, c * 8, c * 8 + 8, c * 8 + kCutReach + 8}) cuts.push_back(x);
            }
        }
        cuts.erase(std::remove_if(cuts.begin(), cuts.end(), [&](std::int64_t x) { return x <= held || x > to; }), cuts.end());
        cuts.push_back(held);
        std::sort(cuts.begin(), cuts.end());
        cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
        size_t cut = 1; // the slabs held end at cuts[cut - 1]
        auto extractThrough = [&](std::int64_t x) {
            for (; cut < cuts.size() && cuts[cut - 1] <= x; ++cut) extractSlabs(w, domain, {cuts[cut - 1], cuts[cut]}, iso, method, opt);
        };
        size_t next = 0;
        for (std::int64_t start = b; start < e;) {
            // The first plane where a piece may end that is a cut plane (the slabs reach 24
            // indices past it to tell), else e.
            std::int64_t end = e;
            while (next < ends.size() && end == e) {
                const std::int64_t c = ends[next++];
                extractThrough(c * 8 + kCutReach - 1);
                if (!regionCutPlanes(w.slabs, c, c).empty()) end = c;
            }
            if (end == e) extractThrough(to);
            // The piece's slabs: moved, except the two beside its end, which the next piece
            // meshes beside its start too.
            const auto tm = std::chrono::steady_clock::now();
            std::vector<RegionMesh> piece;
            size_t moved = 0;
            for (RegionMesh& slab : w.slabs) {
                if (slab.region.min().x() >= end * 8 + 8) break;
                if (end < e && std::int64_t(slab.region.max().x()) + 1 > end * 8 - 8) {
                    piece.push_back(slab);
                } else {
                    piece.push_back(std::move(slab));
                    ++moved;
                }
            }
            w.slabs.erase(w.slabs.begin(), w.slabs.begin() + std::ptrdiff_t(moved));
            MeshColumns m = meshColumns(std::move(piece), start, end, opt.threads);
            w.mergeSeconds += since(tm);
            const auto te = std::chrono::steady_clock::now();
            std::vector<openvdb::Vec3s> n;
            if (normals) {
                PolygonMesh points;
                points.points.swap(m.points);
                n = gradientNormals(*w.read, points);
                m.points.swap(points.points);
            }
            appendPiece(s, std::move(m), n, job.binary);
            w.encodeSeconds += since(te);
            ++w.pieces;
            start = end;
        }
        w.slabs.clear();
        resolveOwnCorners(s);
        if (w.read->activeSampleCount() > 0) std::tie(lo, hi) = w.read->valueRange();
        w.read.reset();
    });

    // 3. Global indices: this rank's points follow those of the ranks before; a corner of
    //    another rank's stretch is asked of it (Alltoallv of keys, and back of indices).
    const auto tx = std::chrono::steady_clock::now();
    const std::uint64_t firstPoint = ranks.exclusiveSum(s.pointKeys.size());
    const std::uint64_t points = ranks.sum(s.pointKeys.size()), triangles = ranks.sum(s.triangleCount());
    // Almost always a mistyped isovalue: said as vdb_bcc -mesh says it, before anything is written.
    float valueLo = 0, valueHi = 0;
    MPI_Allreduce(&lo, &valueLo, 1, MPI_FLOAT, MPI_MIN, MPI_COMM_WORLD);
    MPI_Allreduce(&hi, &valueHi, 1, MPI_FLOAT, MPI_MAX, MPI_COMM_WORLD);
    ranks.collectively([&] {
        if (triangles == 0 && valueLo <= valueHi && (iso <= valueLo || iso > valueHi)) {
            std::ostringstream os;
            os << "-mesh: isovalue " << iso << " lies outside the values [" << valueLo << ", " << valueHi << "] of '"
               << v->name << "': there is no surface";
            throw openvdb::ValueError(os.str());
        }
    });
    std::vector<std::vector<std::uint64_t>> asked(size_t(ranks.size));
    std::uint64_t exchanged = 0;
    ranks.collectively([&] {
        for (std::uint64_t key : s.foreignKeys) {
            const int owner = stretchOfPointKey(cut, key);
            if (owner < 0 || owner == ranks.rank) throw std::logic_error("a foreign corner outside the other ranks' stretches");
            asked[size_t(owner)].push_back(key);
        }
        for (auto& a : asked) {
            std::sort(a.begin(), a.end());
            a.erase(std::unique(a.begin(), a.end()), a.end());
        }
    });
    std::vector<int> sendCounts(size_t(ranks.size)), recvCounts(size_t(ranks.size)), sendAt(size_t(ranks.size)),
        recvAt(size_t(ranks.size));
    std::vector<std::uint64_t> sendKeys, recvKeys, answers, replies;
    ranks.collectively([&] {
        for (int r = 0; r < ranks.size; ++r) {
            sendAt[size_t(r)] = int(sendKeys.size());
            sendCounts[size_t(r)] = int(asked[size_t(r)].size());
            sendKeys.insert(sendKeys.end(), asked[size_t(r)].begin(), asked[size_t(r)].end());
        }
    });
    MPI_Alltoall(sendCounts.data(), 1, MPI_INT, recvCounts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    ranks.collectively([&] {
        std::uint64_t received = 0;
        for (int r = 0; r < ranks.size; ++r) {
            recvAt[size_t(r)] = int(received);
            received += std::uint64_t(recvCounts[size_t(r)]);
        }
        if (received > std::uint64_t(std::numeric_limits<int>::max())) {
            throw openvdb::ValueError("a rank is asked for more seam points than MPI can count: run on fewer ranks");
        }
        checkAllocation((2 * received + sendKeys.size()) * sizeof(std::uint64_t), "the seam points' indices");
        recvKeys.resize(size_t(received));
        answers.resize(size_t(received));
        replies.resize(sendKeys.size());
    });
    MPI_Alltoallv(sendKeys.data(), sendCounts.data(), sendAt.data(), MPI_UINT64_T, recvKeys.data(), recvCounts.data(),
        recvAt.data(), MPI_UINT64_T, MPI_COMM_WORLD);
    const std::uint64_t kMissing = std::numeric_limits<std::uint64_t>::max();
    for (size_t i = 0; i < recvKeys.size(); ++i) {
        auto it = std::lower_bound(s.pointKeys.begin(), s.pointKeys.end(), recvKeys[i]);
        answers[i] = it != s.pointKeys.end() && *it == recvKeys[i] ? firstPoint + std::uint64_t(it - s.pointKeys.begin()) : kMissing;
    }
    MPI_Alltoallv(answers.data(), recvCounts.data(), recvAt.data(), MPI_UINT64_T, replies.data(), sendCounts.data(),
        sendAt.data(), MPI_UINT64_T, MPI_COMM_WORLD);
    exchanged = (sendKeys.size() + recvKeys.size()) * 2 * sizeof(std::uint64_t);
    ranks.collectively([&] {
        if (points > std::uint64_t(std::numeric_limits<std::int32_t>::max())) {
            plyHeaderBytes(job.output, points, triangles, normals, job.binary); // refuses, naming the file
        }
        auto foreignIndex = [&](std::uint64_t key) -> std::uint64_t {
            const int owner = stretchOfPointKey(cut, key);
            const std::vector<std::uint64_t>& a = asked[size_t(owner)];
            const size_t k = size_t(std::lower_bound(a.begin(), a.end(), key) - a.begin());
            const std::uint64_t i = replies[size_t(sendAt[size_t(owner)]) + k];
            if (i == kMissing) throw std::logic_error("a corner's point is missing from its owner's stretch");
            return i;
        };
        // The corners as the whole file's indices, in place.
        size_t f = 0;
        for (auto& piece : s.triangles) {
            for (openvdb::Vec3I& tri : piece) {
                for (int k = 0; k < 3; ++k) {
                    const openvdb::Index32 c = tri[k];
                    tri[k] = openvdb::Index32(c != MeshColumns::kForeignCorner ? firstPoint + c : foreignIndex(s.foreignKeys[f++]));
                }
            }
        }
    });
    const double exchangeSeconds = since(tx);

    const double meshSeconds = since(t0); // up to the mesh in each rank's memory, as vdb_bcc -mesh times it

    // 4. One PLY file: rank 0's header, then every rank's vertex records, then every rank's face
    //    records, each at the offset the ranks before it leave.
    const auto tw = std::chrono::steady_clock::now();
    std::string header;
    const std::vector<std::string>& vertexBytes = s.vertexBytes;
    std::vector<std::string> faceBytes;
    ranks.collectively([&] {
        header = plyHeaderBytes(job.output, points, triangles, normals, job.binary);
        std::vector<std::uint64_t>().swap(s.pointKeys);
        // Each piece's triangles freed once encoded (binary records have fixed sizes: reserved
        // exactly).
        for (auto& piece : s.triangles) {
            faceBytes.emplace_back();
            if (job.binary) {
                checkAllocation(piece.size() * 13, "the face records of " + job.output);
                faceBytes.back().reserve(piece.size() * 13);
            }
            appendPlyTriangleBytes(faceBytes.back(), piece, job.binary);
            std::vector<openvdb::Vec3I>().swap(piece);
        }
    });
    const std::uint64_t vertexAt = ranks.exclusiveSum(totalBytes(vertexBytes)), vertexTotal = ranks.sum(totalBytes(vertexBytes));
    const std::uint64_t faceAt = ranks.exclusiveSum(totalBytes(faceBytes));
    std::string temp = ranks.rank == 0 ? ply->tempPath() : std::string();
    ranks.broadcast(temp, 0);
    // MPI_File_open is collective, and fails on every rank or none.
    MPI_File fh = MPI_FILE_NULL;
    const int openRc = MPI_File_open(MPI_COMM_WORLD, temp.c_str(), MPI_MODE_WRONLY, MPI_INFO_NULL, &fh);
    ranks.collectively([&] {
        if (openRc != MPI_SUCCESS) OPENVDB_THROW(openvdb::IoError, "cannot write '" << job.output << "': MPI-IO cannot open its temporary file");
    });
    // MPI_File_sync and MPI_File_close are collective too: every rank reaches them, whatever
    // its writes met, and only then do the ranks agree on what failed.
    std::string writeError;
    try {
        if (ranks.rank == 0) writeAt(fh, 0, header, job.output);
        std::uint64_t at = header.size() + vertexAt;
        for (const std::string& bytes : vertexBytes) {
            writeAt(fh, at, bytes, job.output);
            at += bytes.size();
        }
        at = header.size() + vertexTotal + faceAt;
        for (const std::string& bytes : faceBytes) {
            writeAt(fh, at, bytes, job.output);
            at += bytes.size();
        }
    } catch (const std::exception& failure) { // bad_alloc too: every rank must reach the sync
        writeError = errorMessage(failure);
    } catch (...) {
        writeError = "cannot write '" + job.output + "'";
    }
    const int syncRc = MPI_File_sync(fh);
    const int closeRc = MPI_File_close(&fh);
    ranks.collectively([&] {
        if (!writeError.empty()) throw openvdb::IoError(writeError);
        if (syncRc != MPI_SUCCESS || closeRc != MPI_SUCCESS) {
            OPENVDB_THROW(openvdb::IoError, "cannot write '" << job.output << "': MPI-IO's sync or close failed");
        }
    });
    ranks.collectively([&] {
        if (ranks.rank == 0) ply->commit();
    });
    const double writeSeconds = since(tw);

    // What it made, as vdb_bcc says it, and how the ranks shared the work.
    ExtractionStats st;
    st.points = points;
    st.triangles = triangles;
    st.cellsVisited = ranks.sum(s.stats.cellsVisited);
    st.cellsIntersected = ranks.sum(s.stats.cellsIntersected);
    st.weldedPoints = ranks.sum(s.stats.weldedPoints);
    st.weldedTriangles = ranks.sum(s.stats.weldedTriangles);
    st.pointsKeptApart = ranks.sum(s.stats.pointsKeptApart);
    const std::vector<double> work = ranks.gather(double(s.stats.cellsIntersected), MPI_DOUBLE);
    const std::uint64_t pieces = ranks.sum(w.pieces);
    const std::vector<double> sent = ranks.gather(double(exchanged), MPI_DOUBLE);
    const double readMost = ranks.most(w.readSeconds), extractMost = ranks.most(w.extractSeconds),
                 mergeMost = ranks.most(w.mergeSeconds), encodeMost = ranks.most(w.encodeSeconds),
                 exchangeMost = ranks.most(exchangeSeconds),
                 writeMost = ranks.most(writeSeconds);
    std::ostringstream isoText;
    isoText << iso;
    const std::string meshName = v->name + " " + methodName(method) + " iso=" + isoText.str();
    if (ranks.rank == 0) {
        printMeshStats(meshName, st, opt.snap, meshSeconds);
        double mean = 0, most = 0, bytesMost = 0;
        for (double x : work) {
            mean += x / double(work.size());
            most = std::max(most, x);
        }
        for (double x : sent) bytesMost = std::max(bytesMost, x);
        std::cout << "  mpi: " << ranks.size << (ranks.size == 1 ? " rank, " : " ranks, ") << opt.threads << " thread(s) each; ";
        if (cut.size() <= 2) std::cout << "one slab";
        else std::cout << "slabs cut at x =";
        for (size_t r = 1; r + 1 < cut.size(); ++r) std::cout << " " << cut[r] * 8;
        std::cout << std::fixed << std::setprecision(3) << "; balance (most/mean): leaves in the nominal slabs " << partition.imbalance()
                  << ", intersected cells in the stretches meshed " << (mean > 0 ? most / mean : 0.0) << "; seam bytes exchanged per rank at most "
                  << formatBytes(std::uint64_t(bytesMost)) << "; " << pieces << " piece(s) in all\n  seconds (slowest rank): checking " << checkSeconds
                  << ", reading " << readMost << ", extracting " << extractMost << ", merging " << mergeMost
                  << ", normals and vertex records " << encodeMost << ", exchanging " << exchangeMost << ", writing "
                  << writeMost << "\n";
        std::cout.unsetf(std::ios::fixed);
        std::cout << "wrote " << job.output << ": " << points << " points, " << triangles << " triangles"
                  << (normals ? ", normals" : "") << "\n";
    }
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    MPI_Init(&argc, &argv);
    int code = 0;
    {
        const Ranks ranks;
        openvdb::initialize();
        // A kill during the write leaves the old file and no temporary (rank 0 holds it).
        bccvdb::removeTemporariesOnInterrupt();
        try {
            code = run(ranks, std::vector<std::string>(argv + 1, argv + argc));
        } catch (const AgreedFailure& f) {
            if (ranks.rank == 0) {
                std::string where;
                if (ranks.size > 1) where = " (rank " + std::to_string(f.rank) + " of " + std::to_string(ranks.size) + ")";
                std::fprintf(stderr, "vdb_bcc_mpi: %s%s\n", f.message.c_str(), where.c_str());
            }
            code = f.exitCode;
        }
    }
    MPI_Finalize();
    return code;
}

// TestAtomicOutput.cc: interrupted writes. A child process writes a big mesh, .vdb or raw file
// over an existing one and is killed (SIGKILL, SIGTERM, SIGINT) in the middle, or runs out of
// disk (a small tmpfs when mounting is allowed, else RLIMIT_FSIZE): the old file must be intact
// every time, and no temporary file (AtomicFile's `.NAME.tmpXXXXXX`) may be left where the
// process had a chance to clean up.
#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/core/InterleavedLayout.h>
#include <bccvdb/io/MeshIO.h>
#include <bccvdb/io/RawIO.h>
#include <bccvdb/io/VdbIO.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <sched.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

using namespace bccvdb;
using bccvdb::testutil::readText;
using bccvdb::testutil::writeText;
namespace fs = std::filesystem;

namespace {

/// A temporary folder that also sees AtomicFile's hidden temporaries.
struct KillDir : testutil::TempDir {
    KillDir() : testutil::TempDir("kill") {}
    /// Names in the folder other than @a keep.
    std::set<std::string> others(const std::set<std::string>& keep) const
    {
        std::set<std::string> n = names();
        for (const std::string& k : keep) n.erase(k);
        return n;
    }
    /// The size of AtomicFile's temporary for @a target, or -1 while there is none.
    long long tempSize(const std::string& target) const
    {
        const std::string prefix = "." + target + ".tmp";
        for (const auto& e : fs::directory_iterator(path)) {
            const std::string s = e.path().filename().string();
            if (s.compare(0, prefix.size(), prefix) == 0) {
                std::error_code ec;
                const auto size = fs::file_size(e.path(), ec);
                return ec ? 0 : (long long)size;
            }
        }
        return -1;
    }
};

bool isTemporaryOf(const std::string& name, const std::string& target)
{
    const std::string prefix = "." + target + ".tmp";
    return name.size() == prefix.size() + 6 && name.compare(0, prefix.size(), prefix) == 0;
}

PolygonMesh bigMesh(int n)
{
    PolygonMesh m;
    m.points.reserve(size_t(n));
    m.triangles.reserve(size_t(n));
    for (int i = 0; i < n; ++i) {
        m.points.emplace_back(float(i) * 0.001f + 0.123456f, float(i % 977) * 1.000001f, -0.3f * float(i));
        m.triangles.emplace_back(i, (i + 1) % n, (i + 2) % n);
    }
    return m;
}

/// Run @a write in a child; once the child's temporary file holds at least @a bytes, send it
/// @a sig. @return false if the write finished before it could be interrupted.
bool interruptWrite(const KillDir& dir, const std::string& target, int sig, long long bytes,
    const std::function<void()>& write)
{
    const pid_t pid = ::fork();
    if (pid == 0) {
        try {
            write();
        } catch (...) {
            ::_exit(3);
        }
        ::_exit(0);
    }
    bool sent = false;
    const auto t0 = std::chrono::steady_clock::now();
    int status = 0;
    while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
        if (::waitpid(pid, &status, WNOHANG) == pid) return false; // finished first
        if (dir.tempSize(target) >= bytes) {
            ::kill(pid, sig);
            sent = true;
            break;
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (!sent) ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status)) << "the writer was not killed";
    if (WIFSIGNALED(status)) {
        EXPECT_EQ(WTERMSIG(status), sent ? sig : SIGKILL);
    }
    return sent;
}

/// The three writers. Their data is made in the parent (TBB's threads do not survive fork);
/// the child only writes. Each gets a few tries with a bigger output if it outruns the parent.
struct Writer {
    const char* target;
    std::function<std::function<void(const std::string&)>(int)> prepare; // size factor
};

std::vector<Writer> writers()
{
    return {
        {"mesh.ply",
            [](int f) {
                auto m = std::make_shared<PolygonMesh>(bigMesh(400000 * f));
                return [m](const std::string& p) { writeMesh(p, *m, MeshFormat::PlyAscii); };
            }},
        {"volume.vdb",
            [](int f) {
                std::vector<float> v(size_t(64) * 64 * 64 * size_t(f));
                for (size_t i = 0; i < v.size(); ++i) v[i] = float((i * 2654435761u) % 1000) * 0.37f;
                auto g = std::make_shared<BccFloatGrid>(interleavedToBcc(v.data(), 64, 64, 64 * f));
                return [g](const std::string& p) { writeVdb(p, {*g}); };
            }},
        {"volume.raw",
            [](int f) {
                auto v = std::make_shared<std::vector<float>>(size_t(1) << (22 + f), 0.5f);
                return [v](const std::string& p) {
                    writeRawArray(p, v->data(), v->size(), RawType::Float32);
                };
            }},
    };
}

/// Kill each writer with @a sig mid-write and check what is left.
void killEveryWriter(int sig, bool cleanupExpected, bool installHandler = true)
{
    for (const Writer& w : writers()) {
        KillDir dir;
        const std::string path = dir.file(w.target);
        writeText(path, std::string("the old ") + w.target);
        bool interrupted = false;
        for (int f = 1; f <= 4 && !interrupted; f *= 2) {
            const auto write = w.prepare(f);
            interrupted = interruptWrite(dir, w.target, sig, 1, [&] {
                if (installHandler) removeTemporariesOnInterrupt();
                write(path);
            });
            if (!interrupted) writeText(path, std::string("the old ") + w.target);
        }
        if (!interrupted) {
            ADD_FAILURE() << w.target << ": the write always finished before it could be killed";
            continue;
        }
        EXPECT_EQ(readText(path), std::string("the old ") + w.target)
            << w.target << ": the old file was damaged by signal " << sig;
        const std::set<std::string> left = dir.others({w.target});
        for (const std::string& n : left) {
            EXPECT_TRUE(isTemporaryOf(n, w.target)) << "unexpected file " << n;
        }
        if (cleanupExpected) {
            EXPECT_TRUE(left.empty()) << w.target << ": signal " << sig << " left "
                                      << (left.empty() ? "" : *left.begin());
        }
    }
}

} // namespace

TEST(AtomicOutput, SigkillMidWriteKeepsTheOldFileOfEveryWriter)
{
    // Nothing can run after SIGKILL: the temporary may stay behind, hidden and never under the
    // target's name. The old file must be exactly as it was.
    killEveryWriter(SIGKILL, false);
}

// SIGTERM and SIGINT can be caught: with removeTemporariesOnInterrupt() (what vdb_bcc's main
// calls) the temporary is removed too; without it, the old file is still intact.
TEST(AtomicOutput, SigtermMidWriteKeepsTheOldFileAndRemovesTheTemporary)
{
    killEveryWriter(SIGTERM, true);
}

TEST(AtomicOutput, SigintMidWriteKeepsTheOldFileAndRemovesTheTemporary)
{
    killEveryWriter(SIGINT, true);
}

TEST(AtomicOutput, SigtermWithoutTheHandlerStillKeepsTheOldFile)
{
    killEveryWriter(SIGTERM, false, false);
}

TEST(AtomicOutput, AWriteKilledInTheWriterBodyNeverShowsUnderTheTarget)
{
    // Deterministic: the child writes half a file, tells the parent, and waits to be killed.
    KillDir dir;
    const std::string path = dir.file("half.txt");
    writeText(path, "old");
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::close(fds[0]);
        writeFileAtomically(path, [&](AtomicFile& f) {
            f.write(std::string(3 << 20, 'x')); // past the buffer: on disk now
            const char c = 1;
            if (::write(fds[1], &c, 1) != 1) ::_exit(4);
            ::pause();
        });
        ::_exit(0);
    }
    ::close(fds[1]);
    char c = 0;
    ASSERT_EQ(::read(fds[0], &c, 1), 1);
    EXPECT_GE(dir.tempSize("half.txt"), 3 << 20);
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ::close(fds[0]);
    EXPECT_EQ(readText(path), "old");
}

namespace {

/// In a child: mount a 256 KiB tmpfs in a private mount namespace. Returns false where the
/// system does not allow it (no CAP_SYS_ADMIN), and the test then falls back to RLIMIT_FSIZE.
bool mountSmallTmpfs(const std::string& dir)
{
    if (::unshare(CLONE_NEWNS) != 0) return false;
    if (::mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) return false;
    return ::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=256k") == 0;
}

/// Child body: with a full disk (or file size limit), every writer must throw IoError naming
/// the target, keep the old file and remove its temporary. Exit codes say what failed.
struct FullDiskData {
    std::vector<float> big = std::vector<float>(size_t(1) << 19, 1.25f);
    PolygonMesh mesh = bigMesh(100000);
    BccFloatGrid volume;
    FullDiskData()
    {
        std::vector<float> noisy(size_t(64) * 64 * 64);
        for (size_t i = 0; i < noisy.size(); ++i) noisy[i] = float((i * 2654435761u) % 1009);
        volume = interleavedToBcc(noisy.data(), 64, 64, 64);
    }
};

int fullDiskChild(const std::string& dir, bool tmpfs, const FullDiskData& data)
{
    if (!tmpfs) {
        std::signal(SIGXFSZ, SIG_IGN);
        rlimit r{};
        ::getrlimit(RLIMIT_FSIZE, &r);
        r.rlim_cur = 128 << 10;
        if (::setrlimit(RLIMIT_FSIZE, &r) != 0) return 10;
    }
    const std::vector<float>& big = data.big;
    const PolygonMesh& mesh = data.mesh;
    const BccFloatGrid& volume = data.volume;
    int code = 0;
    auto check = [&](const std::string& name, const std::function<void(const std::string&)>& w,
                     int bit) {
        const std::string p = dir + "/" + name;
        writeText(p, "old " + name);
        try {
            w(p);
            code |= bit; // no error on a full disk
        } catch (const openvdb::IoError& e) {
            if (std::string(e.what()).find(p) == std::string::npos) code |= bit;
        } catch (...) {
            code |= bit;
        }
        if (readText(p) != "old " + name) code |= bit;
        for (const auto& e : fs::directory_iterator(dir)) {
            if (isTemporaryOf(e.path().filename().string(), name)) code |= bit;
        }
    };
    check("v.raw", [&](const std::string& p) { writeRawArray(p, big.data(), big.size(), RawType::Float32); }, 1);
    check("v.vdb", [&](const std::string& p) { writeVdb(p, {volume}); }, 2);
    check("m.ply", [&](const std::string& p) { writeMesh(p, mesh, MeshFormat::PlyBinary); }, 4);
    check("m.obj", [&](const std::string& p) { writeMesh(p, mesh, MeshFormat::Obj); }, 8);
    return code;
}

} // namespace

TEST(AtomicOutput, AFullDiskKeepsTheOldFilesAndLeavesNoTemporary)
{
    const FullDiskData data; // made here: TBB's threads do not survive fork
    for (int attempt = 0; attempt < 2; ++attempt) {
        KillDir dir;
        const pid_t pid = ::fork();
        if (pid == 0) {
            const bool tmpfs = attempt == 0 && mountSmallTmpfs(dir.path.string());
            if (attempt == 0 && !tmpfs) ::_exit(100); // not allowed here: try the limit
            ::_exit(fullDiskChild(dir.path.string(), tmpfs, data));
        }
        int status = 0;
        ::waitpid(pid, &status, 0);
        ASSERT_TRUE(WIFEXITED(status)) << "the writer crashed (signal "
                                       << (WIFSIGNALED(status) ? WTERMSIG(status) : 0) << ")";
        if (WEXITSTATUS(status) == 100) continue;
        const int code = WEXITSTATUS(status);
        EXPECT_EQ(code & 1, 0) << "raw writer on a full disk (" << (attempt ? "RLIMIT_FSIZE" : "tmpfs") << ")";
        EXPECT_EQ(code & 2, 0) << "vdb writer on a full disk";
        EXPECT_EQ(code & 4, 0) << "PLY writer on a full disk";
        EXPECT_EQ(code & 8, 0) << "OBJ writer on a full disk";
        EXPECT_EQ(code & 16, 0);
        for (const std::string& n : dir.others({})) {
            EXPECT_NE(n[0], '.') << "temporary file " << n << " left behind";
        }
    }
}

#ifdef BCCVDB_TOOL
TEST(AtomicOutput, TheToolOverAFileSizeLimitFailsCleanly)
{
    // As a user hitting `ulimit -f` with SIGXFSZ ignored: one error line, exit 1, old file kept.
    KillDir dir;
    const std::string out = dir.file("out.vdb");
    writeText(out, "old");
    const std::string cmd = "sh -c \"trap '' XFSZ; ulimit -f 64; exec '" + std::string(BCCVDB_TOOL) +
                            "' -ml dim=48 bccdim=34 -write '" + out + "'\" >/dev/null 2>'" +
                            dir.file("err.txt") + "'";
    const int rc = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(rc));
    EXPECT_EQ(WEXITSTATUS(rc), 1);
    const std::string err = readText(dir.file("err.txt"));
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_NE(err.find(out), std::string::npos) << err;
    EXPECT_EQ(readText(out), "old");
    EXPECT_EQ(dir.others({"out.vdb", "err.txt"}), std::set<std::string>{});
}
#endif

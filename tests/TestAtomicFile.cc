// TestAtomicFile.cc: output appears whole or not at all: failed writes (thrown mid-way, full
// disk, missing or read-only folder) leave the old file intact and no temporary file behind,
// and no writer overwrites the file it reads.
#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/io/MeshIO.h>
#include <bccvdb/io/RawIO.h>
#include <bccvdb/io/VdbIO.h>

#include "TestUtil.h"

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

using namespace bccvdb;
using namespace bccvdb::testutil;
namespace fs = std::filesystem;

namespace {

/// Lowers the process's file size limit, so that writes past it fail with EFBIG as on a full
/// disk; SIGXFSZ is ignored meanwhile so that the failure is an error, not a signal.
struct FileSizeLimit {
    rlimit mOld;
    void (*mOldHandler)(int);
    explicit FileSizeLimit(rlim_t bytes)
    {
        ::getrlimit(RLIMIT_FSIZE, &mOld);
        mOldHandler = std::signal(SIGXFSZ, SIG_IGN);
        rlimit r = mOld;
        r.rlim_cur = bytes;
        ::setrlimit(RLIMIT_FSIZE, &r);
    }
    ~FileSizeLimit()
    {
        ::setrlimit(RLIMIT_FSIZE, &mOld);
        std::signal(SIGXFSZ, mOldHandler);
    }
};

} // namespace

TEST(AtomicFile, CommitReplacesTheTargetAndLeavesNoTemporary)
{
    TempDir dir("atomic");
    const std::string p = dir.file("out.txt");
    writeText(p, "old contents");
    {
        AtomicFile f(p);
        EXPECT_EQ(fs::path(f.tempPath()).parent_path(), dir.path);
        EXPECT_EQ(fs::path(f.tempPath()).filename().string().rfind(".out.txt.tmp", 0), 0u);
        f.write("new ");
        f.write(std::string(3 << 20, 'x')); // larger than the buffer
        f.write("end");
        EXPECT_EQ(readText(p), "old contents"); // nothing visible before commit
        EXPECT_EQ(dir.names().size(), 2u);
        f.commit();
        EXPECT_TRUE(f.committed());
    }
    EXPECT_EQ(readText(p), "new " + std::string(3 << 20, 'x') + "end");
    EXPECT_EQ(dir.names(), std::set<std::string>{"out.txt"});
}

TEST(AtomicFile, AnExceptionWhileWritingKeepsTheOldFileAndRemovesTheTemporary)
{
    TempDir dir("atomic");
    const std::string p = dir.file("keep.raw");
    writeText(p, "precious");
    EXPECT_THROW(writeFileAtomically(p,
                     [](AtomicFile& f) {
                         f.write(std::string(100000, 'y'));
                         throw std::runtime_error("injected failure half-way");
                     }),
        std::runtime_error);
    EXPECT_EQ(readText(p), "precious");
    EXPECT_EQ(dir.names(), std::set<std::string>{"keep.raw"});

    // A file that is never committed leaves nothing either.
    {
        AtomicFile f(dir.file("never.txt"));
        f.write("abc");
    }
    EXPECT_EQ(dir.names(), std::set<std::string>{"keep.raw"});
}

TEST(AtomicFile, AFullDiskKeepsTheOldFileForEveryWriter)
{
    TempDir dir("atomic");
    const std::string raw = dir.file("v.raw"), vdb = dir.file("v.vdb"), ply = dir.file("m.ply");
    for (const std::string& p : {raw, vdb, ply})
        writeText(p, "old " + p);

    const std::vector<float> big(1 << 20, 1.0f);
    BccFloatGrid volume = interleavedToBcc(big.data(), 128, 128, 64);
    PolygonMesh mesh;
    for (int i = 0; i < 100000; ++i) {
        mesh.points.emplace_back(float(i), 0.5f, -1.0f);
        mesh.triangles.emplace_back(i, (i + 1) % 100000, (i + 2) % 100000);
    }
    std::string mr, mv, mm;
    {
        FileSizeLimit limit(64 << 10);
        mr = messageOf<openvdb::IoError>(
            [&] { writeRawArray(raw, big.data(), big.size(), RawType::Float32); });
        mv = messageOf<openvdb::IoError>([&] { writeVdb(vdb, {volume}); });
        mm = messageOf<openvdb::IoError>([&] { writeMesh(ply, mesh); });
    }
    EXPECT_CONTAINS(mr, raw);
    EXPECT_CONTAINS(mr, "File too large");
    EXPECT_CONTAINS(mv, vdb);
    EXPECT_CONTAINS(mm, ply);
    EXPECT_CONTAINS(mm, "File too large");
    for (const std::string& p : {raw, vdb, ply})
        EXPECT_EQ(readText(p), "old " + p);
    EXPECT_EQ(dir.names(), (std::set<std::string>{"v.raw", "v.vdb", "m.ply"}));

    // Without the limit the same writes succeed.
    writeRawArray(raw, big.data(), big.size(), RawType::Float32);
    writeVdb(vdb, {volume});
    writeMesh(ply, mesh);
    EXPECT_EQ(fs::file_size(raw), big.size() * 4);
    EXPECT_EQ(readBccVolume(vdb).activeSampleCount(), volume.activeSampleCount());
    EXPECT_EQ(readMesh(ply).triangles.size(), mesh.triangles.size());
}

TEST(AtomicFile, AMissingFolderFailsNamingPathAndReason)
{
    TempDir dir("atomic");
    const std::string p = dir.file("no/such/folder/out.vdb");
    const std::string m = messageOf<openvdb::IoError>([&] { AtomicFile f(p); });
    EXPECT_CONTAINS(m, p);
    EXPECT_CONTAINS(m, "No such file or directory");
    EXPECT_EQ(m.find('\n'), std::string::npos);
    const std::vector<float> v(8, 1.0f);
    EXPECT_CONTAINS(
        messageOf<openvdb::IoError>([&] { writeRawArray(p, v.data(), v.size(), RawType::UInt8); }),
        p);
}

TEST(AtomicFile, AReadOnlyFolderFailsAndKeepsTheOldFile)
{
    TempDir dir("atomic");
    const fs::path sub = dir.path / "ro";
    fs::create_directory(sub);
    const std::string p = (sub / "out.raw").string();
    writeText(p, "old");
    const auto readOnly = fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                          fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec;
    fs::permissions(dir.path, readOnly | fs::perms::owner_write);
    fs::permissions(sub, readOnly);
    const std::vector<float> v(8, 1.0f);
    auto attempt = [&] {
        return messageOf<openvdb::IoError>(
            [&] { writeRawArray(p, v.data(), v.size(), RawType::UInt8); });
    };
    std::string m;
    if (::geteuid() != 0) {
        m = attempt();
    } else {
        // Root ignores folder permissions; try as user "nobody" in a child process instead.
        int fds[2];
        ASSERT_EQ(::pipe(fds), 0);
        const pid_t pid = ::fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            ::close(fds[0]);
            if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(2);
            const std::string cm = attempt();
            (void)!::write(fds[1], cm.data(), cm.size());
            ::_exit(0);
        }
        ::close(fds[1]);
        char buf[4096];
        ssize_t n;
        while ((n = ::read(fds[0], buf, sizeof(buf))) > 0)
            m.append(buf, size_t(n));
        ::close(fds[0]);
        int status = 0;
        ::waitpid(pid, &status, 0);
        ASSERT_TRUE(WIFEXITED(status));
        if (WEXITSTATUS(status) == 2) GTEST_SKIP() << "cannot switch to user nobody";
        ASSERT_EQ(WEXITSTATUS(status), 0);
    }
    EXPECT_CONTAINS(m, p);
    EXPECT_CONTAINS(m, "Permission denied");
    fs::permissions(sub, fs::perms::owner_all);
    EXPECT_EQ(readText(p), "old");
    std::set<std::string> left;
    for (const auto& e : fs::directory_iterator(sub))
        left.insert(e.path().filename().string());
    EXPECT_EQ(left, std::set<std::string>{"out.raw"});
}

TEST(AtomicFile, RefusesToWriteOverAnInputThroughAnyName)
{
    TempDir dir("atomic");
    const std::string in = dir.file("in.raw");
    writeText(in, "input data");
    const std::string hard = dir.file("hard.raw"), soft = dir.file("soft.raw");
    fs::create_hard_link(in, hard);
    fs::create_symlink(in, soft);
    const std::vector<float> v(4, 1.0f);
    for (const std::string& out : {in, hard, soft, dir.path.string() + "/./in.raw"}) {
        const std::string m = messageOf<openvdb::IoError>(
            [&] { writeRawArray(out, v.data(), v.size(), RawType::UInt8, {in}); });
        EXPECT_CONTAINS(m, "refusing to write '" + out + "'");
        EXPECT_CONTAINS(m, in);
    }
    EXPECT_CONTAINS(
        messageOf<openvdb::IoError>([&] { writeVdb(in, {}, {}, {}, {soft}); }), "refusing");
    PolygonMesh mesh;
    EXPECT_CONTAINS(
        messageOf<openvdb::IoError>([&] { writeMesh(hard, mesh, MeshFormat::Obj, {}, {in}); }),
        "refusing");
    EXPECT_EQ(readText(in), "input data");
    EXPECT_EQ(dir.names(), (std::set<std::string>{"in.raw", "hard.raw", "soft.raw"}));

    // Another output name is fine.
    writeRawArray(dir.file("out.raw"), v.data(), v.size(), RawType::UInt8, {in});
    EXPECT_EQ(fs::file_size(dir.file("out.raw")), 4u);
}

TEST(AtomicFile, KeepsThePermissionsOfTheFileItReplaces)
{
    TempDir dir("atomic");
    const std::string p = dir.file("mode.txt");
    writeText(p, "x");
    fs::permissions(p, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
    writeFileAtomically(p, [](AtomicFile& f) { f.write("y"); });
    EXPECT_EQ(fs::status(p).permissions(),
        fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);

    // A new file gets 0666 less the umask, as open(2) would give it (not mkstemp's 0600).
    const mode_t mask = ::umask(022);
    ::umask(mask);
    const std::string q = dir.file("new.txt");
    writeFileAtomically(q, [](AtomicFile& f) { f.write("z"); });
    struct stat st;
    ASSERT_EQ(::stat(q.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0666u & ~mask);
}

TEST(AtomicFile, ReplacesTheFileASymbolicLinkPointsTo)
{
    TempDir dir("atomic");
    const std::string real = dir.file("real.txt"), link = dir.file("link.txt");
    writeText(real, "old");
    fs::create_symlink(real, link);
    writeFileAtomically(link, [](AtomicFile& f) { f.write("new"); });
    EXPECT_TRUE(fs::is_symlink(link));
    EXPECT_EQ(readText(real), "new");
    EXPECT_EQ(dir.names(), (std::set<std::string>{"real.txt", "link.txt"}));
}

TEST(AtomicFile, RefusesATargetThatIsAFolder)
{
    TempDir dir("atomic");
    fs::create_directory(dir.path / "sub");
    const std::string p = dir.file("sub");
    const std::string m = messageOf<openvdb::IoError>([&] { AtomicFile f(p); });
    EXPECT_CONTAINS(m, p);
    EXPECT_CONTAINS(m, "folder");
    EXPECT_TRUE(fs::is_directory(p));
    EXPECT_EQ(dir.names(), std::set<std::string>{"sub"});
}

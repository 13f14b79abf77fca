// TestUtil.h: helpers the tests share: temporary folders, whole-file text I/O, checks on
// exception messages (and on refused .vdb files), two .vdb files compared grid by grid, and the
// list of BCC methods.
#pragma once

#include <bccvdb/core/Method.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/io/VdbIO.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <gtest/gtest.h>

#include <stdlib.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#define EXPECT_CONTAINS(text, part)                                                                \
    EXPECT_NE(std::string(text).find(part), std::string::npos)                                     \
        << "message: " << (text) << "\nshould contain: " << (part)

namespace bccvdb {
namespace testutil {

/// The message of the exception of type E that @a f throws (a test failure if none or another).
template <typename E, typename F> std::string messageOf(F&& f)
{
    try {
        f();
    } catch (const E& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "unexpected exception type: " << e.what();
        return {};
    }
    ADD_FAILURE() << "no exception thrown";
    return {};
}

/// Every method that meshes a BCC volume, in allMethods() order.
inline const std::vector<Method>& bccMethods()
{
    static const std::vector<Method> methods = [] {
        std::vector<Method> out;
        for (Method m : allMethods())
            if (isBccMethod(m)) out.push_back(m);
        return out;
    }();
    return methods;
}

/// Every grid of @a a's file is in @a b's, with the same metadata (values as text), background,
/// topology and every value and state, tiles included.
template <typename GridT> void expectSameVdbFiles(const std::string& a, const std::string& b)
{
    openvdb::io::File fa(a), fb(b);
    fa.open(false);
    fb.open(false);
    const openvdb::GridPtrVecPtr ga = fa.getGrids(), gb = fb.getGrids();
    ASSERT_EQ(ga->size(), gb->size());
    for (size_t i = 0; i < ga->size(); ++i) {
        const auto x = openvdb::gridPtrCast<GridT>((*ga)[i]);
        const auto y = openvdb::gridPtrCast<GridT>((*gb)[i]);
        ASSERT_TRUE(x && y) << i;
        EXPECT_EQ(x->getName(), y->getName());
        for (auto m = x->beginMeta(); m != x->endMeta(); ++m) {
            const openvdb::Metadata::Ptr other = (*y)[m->first];
            ASSERT_TRUE(other) << x->getName() << " lacks " << m->first;
            EXPECT_EQ(m->second->str(), other->str()) << x->getName() << " " << m->first;
        }
        EXPECT_EQ(x->metaCount(), y->metaCount()) << x->getName();
        EXPECT_EQ(x->transform(), y->transform());
        EXPECT_EQ(x->background(), y->background());
        EXPECT_TRUE(x->tree().hasSameTopology(y->tree())) << x->getName();
        EXPECT_EQ(x->tree().leafCount(), y->tree().leafCount());
        size_t values = 0, differ = 0;
        for (auto it = x->tree().cbeginValueAll(); it; ++it, ++values) {
            if (y->tree().getValue(it.getCoord()) != *it || y->tree().isValueOn(it.getCoord()) != it.isValueOn()) ++differ;
        }
        EXPECT_EQ(differ, 0u) << x->getName() << ": of " << values << " values and tiles";
        EXPECT_GT(values, 0u);
    }
}

/// A fresh folder under the system's temporary folder, removed with everything in it.
struct TempDir {
    std::filesystem::path path;
    explicit TempDir(const std::string& tag = "test")
    {
        std::string t = (std::filesystem::temp_directory_path() / ("bccvdb-" + tag + "-XXXXXX")).string();
        if (!::mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
        path = t;
    }
    ~TempDir()
    {
        std::error_code ec;
        // A test may have made the folder read-only; it must still go.
        std::filesystem::permissions(
            path, std::filesystem::perms::owner_all, std::filesystem::perm_options::add, ec);
        std::filesystem::remove_all(path, ec);
    }
    std::string file(const std::string& name) const { return (path / name).string(); }
    /// Names of everything in the folder, to see that nothing was left behind.
    std::set<std::string> names() const
    {
        std::set<std::string> n;
        for (const auto& e : std::filesystem::directory_iterator(path)) n.insert(e.path().filename().string());
        return n;
    }
};

inline std::string readText(const std::string& path)
{
    std::ifstream is(path, std::ios::binary);
    std::ostringstream os;
    os << is.rdbuf();
    return os.str();
}

inline void writeText(const std::string& path, const std::string& text)
{
    std::ofstream os(path, std::ios::binary);
    os << text;
}

/// Expects the figures a merge of region meshes promises to give as the whole extraction gives
/// them (Region.h, RegionStream.h): points and triangles, cells intersected and visited, the
/// weld's merged points, removed triangles and points kept apart.
inline void expectSameMeshStats(const ExtractionStats& got, const ExtractionStats& whole, const std::string& what)
{
    EXPECT_EQ(got.points, whole.points) << what;
    EXPECT_EQ(got.triangles, whole.triangles) << what;
    EXPECT_EQ(got.cellsIntersected, whole.cellsIntersected) << what;
    EXPECT_EQ(got.cellsVisited, whole.cellsVisited) << what;
    EXPECT_EQ(got.weldedPoints, whole.weldedPoints) << what;
    EXPECT_EQ(got.weldedTriangles, whole.weldedTriangles) << what;
    EXPECT_EQ(got.pointsKeptApart, whole.pointsKeptApart) << what;
}

/// Writes @a bytes to @a path and expects readVdb to refuse it with a one-line IoError that names
/// the path and @a part (the field, or the byte at fault). Returning at all is the point:
/// unchecked, such files make OpenVDB allocate gigabytes, or write past a buffer, before it fails.
inline void expectVdbRefused(const std::string& path, const std::string& bytes, const std::string& part)
{
    writeText(path, bytes);
    const std::string m = messageOf<openvdb::IoError>([&] { readVdb(path); });
    EXPECT_CONTAINS(m, path);
    EXPECT_CONTAINS(m, part);
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

/// @brief Where a real volume (e.g. "neghip_64x64x64_uint8.raw") is: the project's data/ (what
/// scripts/setup.sh obtains) or the shared data beside a development checkout; "" if neither
/// has it, and the test that needs it skips naming the file.
inline std::string realVolumePath(const std::string& file)
{
    for (const char* dir : {BCCVDB_PROJECT_DATA_DIR, BCCVDB_SHARED_DATA_DIR}) {
        const std::filesystem::path p = std::filesystem::path(dir) / file;
        if (std::filesystem::exists(p)) return p.string();
    }
    return {};
}

/// The folders realVolumePath looks in, for skip messages.
inline std::string realVolumeFolders()
{
    return std::string("looked in ") + BCCVDB_PROJECT_DATA_DIR + " and " + BCCVDB_SHARED_DATA_DIR;
}

#ifdef BCCVDB_TOOL
/// What a run of the vdb_bcc tool did.
struct ToolRun {
    int exitCode = -1; ///< the exit status, or 128 + the signal that killed it
    std::string out, err;
};

/// Run vdb_bcc with @a args (each passed as one word) in @a dir, capturing stdout and stderr
/// through files that are removed again, so the folder holds only what the tool wrote.
inline ToolRun runTool(const TempDir& dir, const std::vector<std::string>& args)
{
    std::string cmd = "cd '" + dir.path.string() + "' && '" + std::string(BCCVDB_TOOL) + "'";
    for (const std::string& a : args) cmd += " '" + a + "'";
    cmd += " >'" + dir.file(".stdout") + "' 2>'" + dir.file(".stderr") + "'";
    const int rc = std::system(cmd.c_str());
    ToolRun r;
    r.exitCode = WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + (WIFSIGNALED(rc) ? WTERMSIG(rc) : 0);
    r.out = readText(dir.file(".stdout"));
    r.err = readText(dir.file(".stderr"));
    std::filesystem::remove(dir.file(".stdout"));
    std::filesystem::remove(dir.file(".stderr"));
    return r;
}

/// The same with the arguments as one line of space-separated words (no quoting).
inline ToolRun runToolWords(const TempDir& dir, const std::string& words)
{
    std::vector<std::string> args;
    std::istringstream is(words);
    for (std::string w; is >> w;) args.push_back(w);
    return runTool(dir, args);
}
#endif // BCCVDB_TOOL

} // namespace testutil
} // namespace bccvdb

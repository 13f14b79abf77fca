// TestUtil.h: helpers the file-format tests share: temporary folders, whole-file text I/O and
// checks on exception messages.
#pragma once

#include <openvdb/openvdb.h>

#include <gtest/gtest.h>

#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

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

} // namespace testutil
} // namespace bccvdb

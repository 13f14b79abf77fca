// TestToolArgs.cc: vdb_bcc's command line follows vdb_tool's conventions and explains mistakes.
#include "ToolArgs.h"

#include <gtest/gtest.h>

using namespace bccvdb::tool;

namespace {
const std::vector<ActionSpec>& specs()
{
    static const std::vector<ActionSpec> s = {
        {"read", "read a file", {{"dims", "", {}, {}}, {"type", "", {}, {}}, {"lattice", "", {}, {}}}, true},
        {"mesh", "mesh", {{"method", "", {}, {}}, {"iso", "", {}, {}}}, false},
        {"write", "write", {}, true},
        {"tobcc", "resample", {{"filter", "", {}, {}}}, false},
    };
    return s;
}
std::string errorOf(const std::vector<std::string>& args)
{
    try {
        parseArguments(args, specs());
    } catch (const UsageError& e) {
        return e.what();
    }
    return "";
}
} // namespace

TEST(ToolArgs, ActionsOptionsAndFilesAreSplitAsVdbTool)
{
    const auto actions = parseArguments(
        {"-read", "fuel.raw", "dims=64,64,64", "type=uint8", "-tobcc", "-write", "out/fuel_bcc.vdb"},
        specs());
    ASSERT_EQ(actions.size(), 3u);
    EXPECT_EQ(actions[0].name, "read");
    ASSERT_EQ(actions[0].files.size(), 1u);
    EXPECT_EQ(actions[0].files[0], "fuel.raw");
    EXPECT_EQ(actions[0].get("dims"), "64,64,64");
    EXPECT_EQ(actions[1].name, "tobcc");
    EXPECT_TRUE(actions[1].options.empty());
    EXPECT_EQ(actions[2].files[0], "out/fuel_bcc.vdb");
}

TEST(ToolArgs, MistypedActionGetsDidYouMean)
{
    const std::string e = errorOf({"-mesj", "method=mmh"});
    EXPECT_NE(e.find("did you mean '-mesh'"), std::string::npos) << e;
    EXPECT_EQ(errorOf({"-zzzzzzzz"}).find("did you mean"), std::string::npos);
}

TEST(ToolArgs, UnknownOrRepeatedOptionIsRefused)
{
    EXPECT_NE(errorOf({"-mesh", "methd=mt"}).find("did you mean 'method'"), std::string::npos);
    EXPECT_NE(errorOf({"-mesh", "iso=1", "iso=2"}).find("given twice"), std::string::npos);
    EXPECT_NE(errorOf({"-mesh", "file.ply"}).find("takes no file"), std::string::npos);
    EXPECT_NE(errorOf({"iso=1"}).find("before any action"), std::string::npos);
}

TEST(ToolArgs, NumbersAreCheckedWithTheirActionAndKey)
{
    const auto actions = parseArguments({"-mesh", "iso=abc"}, specs());
    try {
        actions[0].getDouble("iso", 0.0);
        FAIL();
    } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("-mesh: iso=abc"), std::string::npos) << e.what();
    }
    EXPECT_EQ(parseIntList("64,64,32", "dims"), (std::vector<int>{64, 64, 32}));
    EXPECT_THROW(parseIntList("64,,32", "dims"), UsageError);
    EXPECT_THROW(parseIntList("64x64", "dims"), UsageError);
}

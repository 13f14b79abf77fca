// VdbEnvironment.cc: the one place the test program initialises OpenVDB (grid types for files,
// metadata types), as a GoogleTest environment set up before any test runs.
#include <openvdb/openvdb.h>

#include <gtest/gtest.h>

namespace {

class VdbEnvironment : public ::testing::Environment
{
public:
    void SetUp() override { openvdb::initialize(); }
};

[[maybe_unused]] const ::testing::Environment* const sVdbEnvironment =
    ::testing::AddGlobalTestEnvironment(new VdbEnvironment);

} // namespace

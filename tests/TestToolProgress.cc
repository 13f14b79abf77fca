// vdb_bcc's progress bars and Ctrl-C, tried as a user sees them: under a pseudo-terminal (the
// bar is drawn on stderr, and ^C typed on the terminal stops the run cleanly), and in a pipe
// (nothing is drawn).
#include "TestUtil.h"

#include <gtest/gtest.h>

#ifdef BCCVDB_TOOL

#include <poll.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

extern char** environ;

using namespace bccvdb;

namespace {

struct TerminalRun {
    int exitCode = -1; ///< exit status, or 128 + the signal that killed it
    std::string output; ///< everything the terminal showed (stdout and stderr)
};

/// Run vdb_bcc in @a dir on a new pseudo-terminal; once the output contains @a interruptAfter
/// (when not empty), type ^C on the terminal.
TerminalRun runOnTerminal(const testutil::TempDir& dir, const std::vector<std::string>& args,
    const std::string& interruptAfter = {})
{
    TerminalRun run;
    // Everything the child needs is made before fork(): this process has other threads, so the
    // child may only call async-signal-safe functions (chdir, execve) until it has exec'd.
    std::string tool = BCCVDB_TOOL;
    std::vector<std::string> words = args;
    std::vector<char*> argv;
    argv.push_back(tool.data());
    for (std::string& a : words) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::vector<std::string> env;
    for (char** e = environ; *e; ++e) {
        if (std::strncmp(*e, "BCCVDB_PROGRESS_DELAY=", 22) != 0) env.emplace_back(*e);
    }
    env.emplace_back("BCCVDB_PROGRESS_DELAY=0"); // draw from the first poll on
    std::vector<char*> envp;
    for (std::string& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    const std::string folder = dir.path.string();
    int master = -1;
    const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
    if (pid < 0) return run;
    if (pid == 0) {
        if (::chdir(folder.c_str()) != 0) _exit(127);
        ::execve(tool.c_str(), argv.data(), envp.data());
        _exit(127);
    }
    bool typed = false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
    for (;;) {
        pollfd p{master, POLLIN, 0};
        if (::poll(&p, 1, 200) > 0) {
            char buf[4096];
            const ssize_t n = ::read(master, buf, sizeof buf);
            if (n <= 0) break; // the child closed the terminal (EIO on Linux)
            run.output.append(buf, size_t(n));
        }
        if (!typed && !interruptAfter.empty() && run.output.find(interruptAfter) != std::string::npos) {
            const char ctrlC = 0x03; // the terminal turns it into SIGINT for the foreground job
            typed = ::write(master, &ctrlC, 1) == 1;
        }
        if (std::chrono::steady_clock::now() > deadline) {
            ::kill(pid, SIGKILL);
            break;
        }
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    ::close(master);
    run.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    return run;
}

} // namespace

TEST(ToolProgress, DrawsABarOnATerminal)
{
    testutil::TempDir dir("progress");
    const TerminalRun r = runOnTerminal(dir, {"-sphere", "radius=60", "lattice=bcc", "-mesh", "method=mt"});
    ASSERT_EQ(r.exitCode, 0) << r.output;
    // The library's operation, a percentage, a bar and the times, redrawn in place.
    EXPECT_NE(r.output.find("meshing with mt at isovalue 0"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("%"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("elapsed"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("left"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\r\033[K"), std::string::npos) << "the line is redrawn and erased in place";
    EXPECT_NE(r.output.find("mesh "), std::string::npos) << "the usual summary still follows";
}

TEST(ToolProgress, StaysQuietInAPipe)
{
    testutil::TempDir dir("progress-pipe");
    ::setenv("BCCVDB_PROGRESS_DELAY", "0", 1);
    const testutil::ToolRun r = testutil::runToolWords(dir, "-sphere radius=60 lattice=bcc -mesh method=mt");
    ::unsetenv("BCCVDB_PROGRESS_DELAY");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.err.find('%'), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
}

TEST(ToolProgress, CtrlCStopsTheRunCleanly)
{
    testutil::TempDir dir("progress-interrupt");
    // ^C is typed when the meshing's bar first appears; the meshing and the write that follow
    // take far longer than the keystroke takes to arrive, so the interrupter stops one of them.
    const TerminalRun r = runOnTerminal(dir,
        {"-sphere", "radius=300", "lattice=bcc", "-mesh", "method=mt", "-write", "out.ply"}, "meshing with");
    EXPECT_EQ(r.exitCode, 130) << r.output;
    EXPECT_NE(r.output.find("vdb_bcc: interrupted"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("wrote"), std::string::npos) << r.output;
    EXPECT_TRUE(dir.names().empty()) << "an interrupted run left files behind";
}

#endif // BCCVDB_TOOL

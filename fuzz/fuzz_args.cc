// fuzz_args.cc: the command line: parseArguments with the tool's real action table, then every
// parser an option's text meets (numbers, integer lists, dimensions, sample types, methods,
// memory sizes, raw file names). Only UsageError may come out of parsing, only the documented
// exceptions out of the value parsers, and a parsed command line written out again must parse
// to the same actions.
//
// Input: arguments separated by NUL bytes (a seed is `-read\0a.raw\0dims=1,2,3`).
#include "FuzzUtil.h"

#include "ToolArgs.h"
#include "vdb_bcc_actions.h"

#include <bccvdb/core/Method.h>
#include <bccvdb/io/RawIO.h>
#include <bccvdb/core/MemoryBudget.h>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace bccvdb;
using namespace bccvdb::tool;

namespace {

std::vector<std::string> split(const std::uint8_t* data, size_t size)
{
    std::vector<std::string> args;
    std::string cur;
    for (size_t i = 0; i < size; ++i) {
        if (data[i] == 0) {
            args.push_back(cur);
            cur.clear();
        } else {
            cur += char(data[i]);
        }
    }
    if (!cur.empty() || size == 0) args.push_back(cur);
    return args;
}

// Messages quote the arguments as given, line breaks included (docs/RELIABILITY.md, "Open"):
// the one-line rule is checked where the arguments have none.
bool sBreaks = false;

template<typename F>
void expectOnly(F&& f, bool valueErrorOk, bool usageErrorOk, const char* what)
{
    try {
        f();
    } catch (const UsageError& e) {
        FUZZ_CHECK(usageErrorOk, "%s threw UsageError: %s", what, e.what());
        fuzz::checkMessage(e, "", what, sBreaks);
    } catch (const openvdb::ValueError& e) {
        FUZZ_CHECK(valueErrorOk, "%s threw ValueError: %s", what, e.what());
        fuzz::checkMessage(e, "", what, sBreaks);
    }
}

void parseValues(const Action& a)
{
    for (const auto& kv : a.options) {
        const std::string& key = kv.first;
        const std::string& text = kv.second;
        expectOnly([&] {
            const double v = a.getDouble(key, 0.0);
            FUZZ_CHECK(std::isfinite(v), "getDouble gave %g for '%s'", v, text.c_str());
        }, false, true, "getDouble");
        expectOnly([&] { (void)a.getInt(key, 0); }, false, true, "getInt");
        expectOnly([&] { (void)parseIntList(text, key); }, false, true, "parseIntList");
        expectOnly([&] {
            const openvdb::Coord d = parseRawDims(text);
            FUZZ_CHECK(d.x() > 0 && d.y() > 0 && d.z() > 0, "parseRawDims gave non-positive dims");
        }, true, false, "parseRawDims");
        expectOnly([&] { (void)parseRawType(text); }, true, false, "parseRawType");
        expectOnly([&] { (void)parseMemorySize(text); }, true, false, "parseMemorySize");
        Method m;
        if (parseMethod(text, m)) {
            FUZZ_CHECK(text == methodName(m), "parseMethod('%s') gave '%s'", text.c_str(), methodName(m));
        }
    }
    for (const std::string& f : a.files) {
        if (auto fmt = rawFormatFromFileName(f)) {
            FUZZ_CHECK(fmt->dims.x() > 0 && fmt->dims.y() > 0 && fmt->dims.z() > 0,
                "rawFormatFromFileName gave non-positive dims for '%s'", f.c_str());
        }
    }
}

std::vector<std::string> writeOut(const std::vector<Action>& actions)
{
    std::vector<std::string> args;
    for (const Action& a : actions) {
        args.push_back("-" + a.name);
        for (const auto& [k, v] : a.options) args.push_back(k + "=" + v);
        for (const std::string& f : a.files) args.push_back(f);
    }
    return args;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size)
{
    if (size > 4096) return 0;
    fuzz::initOnce();
    const std::vector<std::string> args = split(data, size);
    sBreaks = std::any_of(data, data + size, [](std::uint8_t c) { return c == '\n' || c == '\r'; });
    const std::vector<ActionSpec>& specs = actionSpecs();
    std::vector<std::string> names;
    for (const ActionSpec& s : specs) names.push_back(s.name);

    // Suggestions are real names, and distances behave as distances.
    for (const std::string& a : args) {
        const std::string guess = closestMatch(a, names);
        FUZZ_CHECK(guess.empty() || std::find(names.begin(), names.end(), guess) != names.end(),
            "suggested '%s', which is no action", guess.c_str());
        if (a.size() < 64 && args.size() > 1) {
            const std::string& b = args[0];
            if (b.size() < 64) {
                const int d = editDistance(a, b);
                FUZZ_CHECK(d == editDistance(b, a), "edit distance not symmetric");
                FUZZ_CHECK(d <= int(std::max(a.size(), b.size())), "edit distance too large");
                FUZZ_CHECK((d == 0) == (a == b), "edit distance 0 for different words");
            }
        }
    }

    std::vector<Action> actions;
    try {
        actions = parseArguments(args, specs);
    } catch (const UsageError& e) {
        fuzz::checkMessage(e, "", "parseArguments", sBreaks);
        const std::string m = e.what();
        // An argument that itself holds the phrase would be quoted in the message: then the
        // suggestion cannot be told apart from the quote, and is not checked.
        const bool quoted = std::any_of(args.begin(), args.end(),
            [](const std::string& x) { return x.find("did you mean") != std::string::npos; });
        const size_t at = m.find("did you mean '");
        if (at != std::string::npos && !quoted) {
            // A suggested action, option or option value exists.
            std::string s = m.substr(at + 14);
            s = s.substr(0, s.find('\''));
            bool known = false;
            for (const ActionSpec& sp : specs) {
                known |= "-" + sp.name == s;
                for (const auto& o : sp.options) {
                    known |= o.key == s;
                    known |= std::find(o.choices.begin(), o.choices.end(), s) != o.choices.end();
                }
            }
            FUZZ_CHECK(known, "suggestion '%s' is no action, option or value", s.c_str());
        }
        return 0;
    }
    for (const Action& a : actions) {
        const auto it = std::find_if(specs.begin(), specs.end(),
            [&](const ActionSpec& s) { return s.name == a.name; });
        FUZZ_CHECK(it != specs.end(), "parsed unknown action '%s'", a.name.c_str());
        FUZZ_CHECK(it->takesFile || a.files.empty(), "-%s got files", a.name.c_str());
        for (const auto& o : a.options) {
            const bool declared = std::any_of(it->options.begin(), it->options.end(),
                [&](const auto& d) { return d.key == o.first; });
            FUZZ_CHECK(declared, "-%s got undeclared option '%s'", a.name.c_str(), o.first.c_str());
        }
        parseValues(a);
    }
    const std::vector<Action> again = parseArguments(writeOut(actions), specs);
    FUZZ_CHECK(again.size() == actions.size(), "written out, %zu actions became %zu",
        actions.size(), again.size());
    for (size_t i = 0; i < again.size(); ++i) {
        FUZZ_CHECK(again[i].name == actions[i].name && again[i].options == actions[i].options &&
                       again[i].files == actions[i].files,
            "action %zu changed when written out and parsed again", i);
    }
    return 0;
}

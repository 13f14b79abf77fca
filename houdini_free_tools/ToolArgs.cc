// ToolArgs.cc: vdb_tool-style argument parsing with suggestions for mistyped names.
#include "ToolArgs.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace bccvdb {
namespace tool {

std::string Action::get(const std::string& key, const std::string& fallback) const
{
    auto it = options.find(key);
    return it == options.end() ? fallback : it->second;
}

double Action::getDouble(const std::string& key, double fallback) const
{
    auto it = options.find(key);
    if (it == options.end()) return fallback;
    const std::string& text = it->second;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
        throw UsageError("-" + name + ": " + key + "=" + text + " is not a finite number");
    }
    return v;
}

int Action::getInt(const std::string& key, int fallback) const
{
    auto it = options.find(key);
    if (it == options.end()) return fallback;
    const std::string& text = it->second;
    char* end = nullptr;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || end != text.c_str() + text.size() || v < -2147483647L || v > 2147483647L) {
        throw UsageError("-" + name + ": " + key + "=" + text + " is not an integer");
    }
    return int(v);
}

int editDistance(const std::string& a, const std::string& b)
{
    std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) prev[j] = int(j);
    for (size_t i = 1; i <= a.size(); ++i) {
        cur[0] = int(i);
        for (size_t j = 1; j <= b.size(); ++j) {
            const int sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
        }
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

std::string closestMatch(const std::string& word, const std::vector<std::string>& candidates)
{
    std::string best;
    int bestDistance = 1 << 30;
    for (const auto& c : candidates) {
        const int d = editDistance(word, c);
        if (d < bestDistance) {
            bestDistance = d;
            best = c;
        }
    }
    // Suggest only what is plausibly a typo: at most a third of the word wrong (and 1 for short).
    const int limit = std::max<int>(1, int(word.size()) / 3);
    return bestDistance <= limit ? best : std::string();
}

namespace {

/// The one check of every option value: its choices, or its own check.
void checkValue(const ActionSpec& action, const OptionSpec& option, const std::string& value)
{
    const std::string said = "-" + action.name + ": " + option.key + "=" + value;
    if (!option.choices.empty()) {
        if (std::find(option.choices.begin(), option.choices.end(), value) != option.choices.end()) return;
        std::string list;
        for (const std::string& c : option.choices) list += (list.empty() ? "" : ", ") + c;
        const std::string guess = closestMatch(value, option.choices);
        throw UsageError(said + " is not one of " + list + (guess.empty() ? "" : "; did you mean '" + guess + "'?"));
    }
    if (!option.check) return;
    try {
        option.check(value);
    } catch (const UsageError& e) {
        throw UsageError(said + " " + e.what()); // "is not an integer"
    } catch (const std::exception& e) {
        // Library parsers throw openvdb exceptions, whose text starts with their type's name.
        std::string why = e.what();
        const size_t colon = why.find("Error: ");
        if (colon != std::string::npos && colon < 16) why = why.substr(colon + 7);
        throw UsageError(said + ": " + why);
    }
}

bool isActionToken(const std::string& s)
{
    return s.size() >= 2 && s[0] == '-' && (std::isalpha(static_cast<unsigned char>(s[1])) ||
                                               (s[1] == '-' && s.size() > 2));
}

} // namespace

std::vector<Action> parseArguments(const std::vector<std::string>& args,
    const std::vector<ActionSpec>& specs)
{
    std::vector<std::string> names;
    for (const auto& s : specs) names.push_back(s.name);

    std::vector<Action> out;
    const ActionSpec* current = nullptr;
    for (const std::string& arg : args) {
        if (isActionToken(arg)) {
            std::string name = arg.substr(arg[1] == '-' ? 2 : 1);
            auto it = std::find_if(specs.begin(), specs.end(),
                [&](const ActionSpec& s) { return s.name == name; });
            if (it == specs.end()) {
                const std::string guess = closestMatch(name, names);
                throw UsageError("unknown action '" + arg + "'" +
                                 (guess.empty() ? std::string() : "; did you mean '-" + guess + "'?") +
                                 " (-help lists the actions)");
            }
            current = &*it;
            out.push_back(Action{name, {}, {}});
            continue;
        }
        if (!current) {
            throw UsageError("'" + arg + "' comes before any action; actions start with '-' (try -help)");
        }
        const size_t eq = arg.find('=');
        if (eq != std::string::npos && eq > 0 && arg.find('/') > eq) {
            const std::string key = arg.substr(0, eq);
            std::vector<std::string> keys;
            for (const auto& o : current->options) keys.push_back(o.key);
            if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
                const std::string guess = closestMatch(key, keys);
                std::ostringstream os;
                os << "-" << current->name << " has no option '" << key << "'";
                if (!guess.empty()) os << "; did you mean '" << guess << "'?";
                else if (!keys.empty()) {
                    os << " (options:";
                    for (const auto& k : keys) os << " " << k;
                    os << ")";
                }
                throw UsageError(os.str());
            }
            if (out.back().options.count(key)) {
                throw UsageError("-" + current->name + ": option '" + key + "' given twice");
            }
            const std::string value = arg.substr(eq + 1);
            checkValue(*current, *std::find_if(current->options.begin(), current->options.end(),
                                     [&](const OptionSpec& o) { return o.key == key; }),
                value);
            out.back().options[key] = value;
            continue;
        }
        if (!current->takesFile) {
            throw UsageError("-" + current->name + " takes no file argument, but got '" + arg + "'");
        }
        out.back().files.push_back(arg);
    }
    return out;
}

OptionSpec choiceOption(const std::string& key, const std::string& help, std::vector<std::string> choices)
{
    return OptionSpec{key, help, std::move(choices), {}};
}

OptionSpec integerOption(const std::string& key, const std::string& help)
{
    return OptionSpec{key, help, {}, [](const std::string& text) {
                          char* end = nullptr;
                          const long v = std::strtol(text.c_str(), &end, 10);
                          if (text.empty() || end != text.c_str() + text.size() || v < -2147483647L ||
                              v > 2147483647L) {
                              throw UsageError("is not an integer");
                          }
                      }};
}

OptionSpec numberOption(const std::string& key, const std::string& help)
{
    return OptionSpec{key, help, {}, [](const std::string& text) {
                          char* end = nullptr;
                          const double v = std::strtod(text.c_str(), &end);
                          if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
                              throw UsageError("is not a finite number");
                          }
                      }};
}

OptionSpec checkedOption(const std::string& key, const std::string& help,
    std::function<void(const std::string&)> check)
{
    return OptionSpec{key, help, {}, std::move(check)};
}

std::vector<int> parseIntList(const std::string& text, const std::string& what)
{
    std::vector<int> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        char* end = nullptr;
        const long v = std::strtol(item.c_str(), &end, 10);
        if (item.empty() || end != item.c_str() + item.size() || v < -2147483647L || v > 2147483647L) {
            throw UsageError(what + ": '" + text + "' is not a comma-separated list of integers");
        }
        out.push_back(int(v));
    }
    if (out.empty()) throw UsageError(what + ": empty list");
    return out;
}

} // namespace tool
} // namespace bccvdb

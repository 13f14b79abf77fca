// ToolArgs.h: command-line parsing for vdb_bcc, following OpenVDB's vdb_tool conventions:
// an argument starting with '-' and a letter is an action, `key=value` is an option of the
// action before it, and any other argument is a file (the action's `file` option).
#pragma once

#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace bccvdb {
namespace tool {

/// @brief One option of an action and the values it takes. parseArguments() checks every value
/// against its declaration, the same way for every action, so that no action meets a value it
/// cannot use, or ignores one on a path that does not read it.
struct OptionSpec {
    std::string key;
    std::string help;                 ///< "meaning (default)"
    std::vector<std::string> choices; ///< the values, when the option takes a closed set
    /// Otherwise a check that throws for a bad value (numbers, sizes, lists); none for free
    /// text (file and folder names).
    std::function<void(const std::string&)> check;
};

/// An option that takes one of @a choices (the library's names, e.g. methodName()).
OptionSpec choiceOption(const std::string& key, const std::string& help, std::vector<std::string> choices);
/// An option that takes an integer, or a finite number.
OptionSpec integerOption(const std::string& key, const std::string& help);
OptionSpec numberOption(const std::string& key, const std::string& help);
/// An option checked by @a check, which throws (any exception; its message is reported).
OptionSpec checkedOption(const std::string& key, const std::string& help,
    std::function<void(const std::string&)> check);

/// @brief The declaration of one action: its name, what it does, and the options it accepts.
struct ActionSpec {
    std::string name;                 ///< without the leading '-'
    std::string help;                 ///< one line
    std::vector<OptionSpec> options;
    bool takesFile = false;           ///< accepts bare arguments as file=
};

/// @brief One parsed action with its options.
struct Action {
    std::string name;
    std::map<std::string, std::string> options;
    std::vector<std::string> files;

    bool has(const std::string& key) const { return options.count(key) != 0; }
    std::string get(const std::string& key, const std::string& fallback = "") const;
    /// Parse an option as a number; throws UsageError naming the action, key and text.
    double getDouble(const std::string& key, double fallback) const;
    int getInt(const std::string& key, int fallback) const;
};

/// Thrown for every malformed command line; the message is one line for the user.
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// @brief Parse argv against the action specs.
/// @throw UsageError for an unknown action (with a "did you mean" suggestion), an unknown option,
///        a value its option does not take (naming the choices, with a "did you mean"), a file
///        argument where the action takes none, or an option before any action.
std::vector<Action> parseArguments(const std::vector<std::string>& args,
    const std::vector<ActionSpec>& specs);

/// Levenshtein distance, for suggestions.
int editDistance(const std::string& a, const std::string& b);
/// The closest candidate to @a word, or "" when none is reasonably close.
std::string closestMatch(const std::string& word, const std::vector<std::string>& candidates);

/// Parse "1,2,3" into integers; throws UsageError with @a what in the message.
std::vector<int> parseIntList(const std::string& text, const std::string& what);

} // namespace tool
} // namespace bccvdb

// Vocabulary.h: the command-line names of an enumeration (methods, resampling filters, boundary
// rules, boundary conventions), read from the same table that writes them, so that a name is
// parsed, listed in help and suggested in a "did you mean" from one place.
#pragma once

#include <string>
#include <vector>

namespace bccvdb {

/// @brief The value among @a all whose @a name is @a text (exact, case-sensitive comparison).
/// @param name  the enumeration's naming function, EnumT → a string (e.g. methodName)
/// @return false, leaving @a out alone, when no value has that name
template <typename EnumT, typename NameFn>
bool parseName(const std::vector<EnumT>& all, NameFn&& name, const std::string& text, EnumT& out)
{
    for (EnumT e : all) {
        if (text == name(e)) {
            out = e;
            return true;
        }
    }
    return false;
}

/// The names of @a all, in order.
template <typename EnumT, typename NameFn>
std::vector<std::string> namesOf(const std::vector<EnumT>& all, NameFn&& name)
{
    std::vector<std::string> out;
    for (EnumT e : all) out.push_back(name(e));
    return out;
}

} // namespace bccvdb

// Method.cc: names of the isosurfacing methods.
#include <bccvdb/core/Method.h>

#include <bccvdb/core/Vocabulary.h>

namespace bccvdb {

const std::vector<Method>& allMethods()
{
    static const std::vector<Method> methods = {Method::MT, Method::MO, Method::MO3B,
        Method::MOAVG, Method::MMO, Method::MMH, Method::MC};
    return methods;
}

const char* methodName(Method m)
{
    switch (m) {
    case Method::MT: return "mt";
    case Method::MO: return "mo";
    case Method::MO3B: return "mo3b";
    case Method::MOAVG: return "moavg";
    case Method::MMO: return "mmo";
    case Method::MMH: return "mmh";
    case Method::MC: return "mc";
    }
    return "?";
}

bool parseMethod(const std::string& name, Method& out)
{
    return parseName(allMethods(), methodName, name, out);
}

} // namespace bccvdb

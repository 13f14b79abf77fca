// Method.cc: names of the isosurfacing methods.
#include <bccvdb/core/Method.h>

#include <bccvdb/core/Vocabulary.h>

namespace bccvdb {

namespace {

/// One row per method: adding a method is a row here, its enum value in Method.h and its cells
/// in the case-table generator (CaseTables.cc).
struct MethodRow {
    Method method;
    const char* name;
    bool bcc; ///< meshes a BCC volume (else a Cartesian grid)
};

constexpr MethodRow kMethods[] = {
    {Method::MT, "mt", true},
    {Method::MO, "mo", true},
    {Method::MO3B, "mo3b", true},
    {Method::MOAVG, "moavg", true},
    {Method::MMO, "mmo", true},
    {Method::MMH, "mmh", true},
    {Method::MC, "mc", false},
};

const MethodRow* rowOf(Method m)
{
    for (const MethodRow& r : kMethods) {
        if (r.method == m) return &r;
    }
    return nullptr;
}

} // namespace

const std::vector<Method>& allMethods()
{
    static const std::vector<Method> methods = [] {
        std::vector<Method> v;
        for (const MethodRow& r : kMethods) v.push_back(r.method);
        return v;
    }();
    return methods;
}

const char* methodName(Method m)
{
    const MethodRow* r = rowOf(m);
    return r ? r->name : "?";
}

bool isBccMethod(Method m)
{
    const MethodRow* r = rowOf(m);
    return r && r->bcc;
}

bool parseMethod(const std::string& name, Method& out)
{
    return parseName(allMethods(), methodName, name, out);
}

} // namespace bccvdb

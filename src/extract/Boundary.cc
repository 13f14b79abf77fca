// Boundary.cc: the names of the boundary rules (Extract.h), the one table every caller parses.
#include <bccvdb/extract/Extract.h>

#include <bccvdb/core/Vocabulary.h>

namespace bccvdb {

const std::vector<Boundary>& allBoundaries()
{
    static const std::vector<Boundary> all = {Boundary::Active, Boundary::AllActive, Boundary::AllPrimaryActive};
    return all;
}

const char* boundaryName(Boundary b)
{
    switch (b) {
    case Boundary::Active: return "active";
    case Boundary::AllActive: return "allactive";
    case Boundary::AllPrimaryActive: return "primary";
    }
    return "?";
}

bool parseBoundary(const std::string& name, Boundary& out)
{
    return parseName(allBoundaries(), boundaryName, name, out);
}

} // namespace bccvdb

// Method.h: the isosurfacing methods bccvdb offers, with their command-line names.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bccvdb {

/// @brief Isosurface extraction methods (paper Sections 4–7, plus Marching Cubes).
enum class Method : std::uint8_t {
    MT,    ///< Marching Tetrahedra on the Delaunay tetrahedra of the BCC lattice
    MO,    ///< Marching Octahedra, always case 3A
    MO3B,  ///< Marching Octahedra, always case 3B
    MOAVG, ///< Marching Octahedra, 3A/3B chosen by the mean of the six values (centre vertex)
    MMO,   ///< Modified Marching Octahedra: the tetrahedral topology on octahedra
    MMH,   ///< Modified Marching Hexahedra: the tetrahedral topology on hexahedra
    MC     ///< Marching Cubes on a Cartesian grid (crack-free table)
};

/// Every method, in the order above. (All functions here are thread-safe and never throw.)
const std::vector<Method>& allMethods();
/// Command-line name: "mt", "mo", "mo3b", "moavg", "mmo", "mmh", "mc" ("?" for a value outside
/// the enum).
const char* methodName(Method m);
/// Parse a command-line name (exact, case-sensitive); returns false, leaving @a out alone, for an
/// unknown one.
bool parseMethod(const std::string& name, Method& out);
/// True for every method that meshes a BCC volume (all but MC, which meshes Cartesian grids):
/// extractIsosurface takes these, marchingCubes is MC.
bool isBccMethod(Method m);

} // namespace bccvdb

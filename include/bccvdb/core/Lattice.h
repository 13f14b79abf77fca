// Lattice.h: names for the two cubic lattices that make up a body-centred cubic (BCC) lattice,
// and a sample address (lattice + index) shared by every part of bccvdb.
#pragma once

#include <openvdb/Types.h>

#include <cstdint>
#include <string>

namespace bccvdb {

/// @brief The two interleaved cubic lattices of a BCC lattice.
/// Primary sample (i,j,k) lies at world origin + T·(i,j,k); secondary sample (i,j,k) lies at
/// origin + T·(i+½, j+½, k+½), where T is the lattice spacing.
enum class Lattice : std::uint8_t { Primary = 0, Secondary = 1 };

/// The other lattice of the pair.
inline Lattice other(Lattice l) { return l == Lattice::Primary ? Lattice::Secondary : Lattice::Primary; }

/// "primary" or "secondary": the grid-name suffix and the `bcc_lattice` metadata value.
inline const char* latticeName(Lattice l) { return l == Lattice::Primary ? "primary" : "secondary"; }

/// @brief One BCC sample: which lattice, and its integer index on that lattice.
struct Sample {
    Lattice lattice = Lattice::Primary;
    openvdb::Coord ijk{0, 0, 0}; ///< index on its own lattice (lattice index units)

    Sample() = default;
    Sample(Lattice l, const openvdb::Coord& c) : lattice(l), ijk(c) {}

    /// Position in primary index space (secondary samples are offset by ½ on every axis); the
    /// world position is the primary transform's indexToWorld() of it (BccGrid::worldPosition).
    openvdb::Vec3d indexPosition() const
    {
        const double h = lattice == Lattice::Secondary ? 0.5 : 0.0;
        return openvdb::Vec3d(ijk.x() + h, ijk.y() + h, ijk.z() + h);
    }
    bool operator==(const Sample& o) const { return lattice == o.lattice && ijk == o.ijk; }
    bool operator!=(const Sample& o) const { return !(*this == o); }
};

} // namespace bccvdb

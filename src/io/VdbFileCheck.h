// VdbFileCheck.h (internal): a bounds check of a .vdb file's layout, run before OpenVDB reads it.
// OpenVDB allocates (and fills) whatever a count or length field of the file says before it
// finds out that the file is too short for it, so one damaged byte in a kilobyte file can cost
// seconds and gigabytes. This walks the parts of the file that carry such fields and refuses any
// count, length or offset that cannot fit in the bytes that remain.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

namespace bccvdb {
namespace detail {

/// @brief What is wrong with the layout of the .vdb file held by @a is, or an empty string if
///        every count, length and offset checked fits in the file.
/// @details Checks the header (magic number, versions, grid-offsets flag, UUID), the file
///          metadata, the grid count, and for each grid its descriptor (names, grid type, the
///          offsets of its parts) and the start of the grid itself (compression flags, metadata,
///          the transform's type name). Tree topology and buffers are not examined, so a passed
///          check does not promise that OpenVDB will read the file; it promises that OpenVDB's
///          reading of these parts cannot ask for more than the file holds.
///          Files written without grid offsets (by io::Stream) cannot be walked past their first
///          grid without parsing its tree: for those only the header, the file metadata and the
///          first grid's descriptor and start are checked.
///          Needs openvdb::initialize() (metadata types are looked up in OpenVDB's registry).
/// @param is  the file, read from byte 0 with seeks; its position and state are left undefined
/// @param fileBytes  the file's size in bytes
/// @return one line naming the part and field at fault and the byte it was read at
std::string vdbLayoutProblem(std::istream& is, std::uint64_t fileBytes);

} // namespace detail
} // namespace bccvdb

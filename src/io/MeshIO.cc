// MeshIO.cc: PLY / OBJ / STL writers (through AtomicFile) and PLY / OBJ readers.
#include <bccvdb/io/MeshIO.h>
#include <bccvdb/io/PlyStreamWriter.h>

#include <bccvdb/io/AtomicFile.h>

#include "PosixFile.h"

#include <openvdb/Exceptions.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string_view>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace bccvdb {

namespace {

using openvdb::Vec3s;

std::string lower(std::string s)
{
    std::transform(
        s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

// ---------------------------------------------------------------- writing

/// Accumulates output bytes and hands them to the AtomicFile in large blocks, reporting each
/// block to @a progress (whose stage counts bytes); or, made on a string, appends them to it (the
/// PLY record bytes of PlyStreamWriter.h's functions).
class ByteSink
{
public:
    ByteSink(AtomicFile& file, Progress& progress)
        : mFile(&file), mProgress(&progress)
    {
        mBuf.reserve(kBlock + 256);
    }
    explicit ByteSink(std::string& text) : mText(&text) {}
    ~ByteSink() = default;
    void put(const void* p, size_t n)
    {
        const char* c = static_cast<const char*>(p);
        if (mText) {
            mText->append(c, n);
            return;
        }
        mBuf.insert(mBuf.end(), c, c + n);
        if (mBuf.size() >= kBlock) flush();
    }
    void text(std::string_view s) { put(s.data(), s.size()); }
    void u8(std::uint8_t v) { put(&v, 1); }
    void u16(std::uint16_t v)
    {
        const unsigned char b[2] = {
            static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8)};
        put(b, 2);
    }
    void u32(std::uint32_t v)
    {
        unsigned char b[4];
        for (int k = 0; k < 4; ++k)
            b[k] = static_cast<unsigned char>(v >> (8 * k));
        put(b, 4);
    }
    void f32(float f)
    {
        std::uint32_t u;
        std::memcpy(&u, &f, 4);
        u32(u);
    }
    /// Shortest decimal that reads back as the same float, then @a sep.
    void number(float f, char sep)
    {
        char b[40];
        auto r = std::to_chars(b, b + sizeof(b) - 1, f);
        *r.ptr++ = sep;
        put(b, size_t(r.ptr - b));
    }
    void integer(std::uint64_t v, char sep)
    {
        char b[32];
        auto r = std::to_chars(b, b + sizeof(b) - 1, v);
        *r.ptr++ = sep;
        put(b, size_t(r.ptr - b));
    }
    void flush()
    {
        if (mText) return;
        if (!mBuf.empty()) mFile->write(mBuf.data(), mBuf.size());
        mProgress->advance(mBuf.size());
        mBuf.clear();
    }

private:
    static constexpr size_t kBlock = size_t(1) << 20;
    AtomicFile* mFile = nullptr;
    Progress* mProgress = nullptr;
    std::string* mText = nullptr;
    std::vector<char> mBuf;
};

void validateMesh(
    const std::string& path, const PolygonMesh& mesh, const std::vector<Vec3s>& normals)
{
    const size_t n = mesh.points.size();
    if (!normals.empty() && normals.size() != n) {
        OPENVDB_THROW(openvdb::ValueError, "cannot write mesh '" << path << "': " << normals.size()
                                                                 << " normals given for " << n
                                                                 << " points");
    }
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
        for (int c = 0; c < 3; ++c) {
            if (mesh.triangles[f][c] >= n) {
                OPENVDB_THROW(openvdb::ValueError,
                    "cannot write mesh '" << path << "': triangle " << f << " refers to point "
                                          << mesh.triangles[f][c] << ", but there are " << n
                                          << " points");
            }
        }
    }
    for (size_t f = 0; f < mesh.quads.size(); ++f) {
        for (int c = 0; c < 4; ++c) {
            if (mesh.quads[f][c] >= n) {
                OPENVDB_THROW(openvdb::ValueError, "cannot write mesh '"
                                                       << path << "': quad " << f
                                                       << " refers to point " << mesh.quads[f][c]
                                                       << ", but there are " << n << " points");
            }
        }
    }
}

/// Corner @a c of a face of @a corners corners in the file's order: PLY, OBJ and STL expect
/// counter-clockwise faces seen from outside, bccvdb's meshes are clockwise (as volumeToMesh's),
/// so a file gets (0, 2, 1) and (0, 3, 2, 1); reading reverses it back (reverseWinding).
inline int fileCorner(int corners, int c)
{
    return c == 0 ? 0 : corners - c;
}

/// The PLY header for @a points points and @a faces faces.
std::string plyHeader(std::uint64_t points, std::uint64_t faces, bool withNormals, bool binary)
{
    std::ostringstream h;
    h << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\n"
      << "comment written by bccvdb\n"
      << "element vertex " << points << "\n"
      << "property float x\nproperty float y\nproperty float z\n";
    if (withNormals) h << "property float nx\nproperty float ny\nproperty float nz\n";
    h << "element face " << faces << "\n"
      << "property list uchar int vertex_indices\nend_header\n";
    return h.str();
}

/// PLY's vertex records for @a points (and @a normals, when not empty: one per point).
void writePlyVertices(ByteSink& out, const std::vector<Vec3s>& points, const std::vector<Vec3s>& normals, bool binary)
{
    const bool withNormals = !normals.empty();
    for (size_t i = 0; i < points.size(); ++i) {
        const Vec3s& p = points[i];
        if (binary) {
            for (int a = 0; a < 3; ++a)
                out.f32(p[a]);
            if (withNormals)
                for (int a = 0; a < 3; ++a)
                    out.f32(normals[i][a]);
        } else {
            out.number(p[0], ' ');
            out.number(p[1], ' ');
            out.number(p[2], withNormals ? ' ' : '\n');
            if (withNormals) {
                out.number(normals[i][0], ' ');
                out.number(normals[i][1], ' ');
                out.number(normals[i][2], '\n');
            }
        }
    }
}

/// PLY's face records (in the file's winding, fileCorner()).
template <typename Face> void writePlyFaces(ByteSink& out, const std::vector<Face>& faces, bool binary)
{
    constexpr int corners = int(Face::size);
    for (const Face& f : faces) {
        if (binary) {
            out.u8(std::uint8_t(corners));
            for (int c = 0; c < corners; ++c)
                out.u32(f[fileCorner(corners, c)]);
        } else {
            out.integer(std::uint64_t(corners), ' ');
            for (int c = 0; c < corners; ++c)
                out.integer(f[fileCorner(corners, c)], c + 1 < corners ? ' ' : '\n');
        }
    }
}

void checkPlyPoints(std::uint64_t points, const std::string& path)
{
    if (points > std::uint64_t(std::numeric_limits<std::int32_t>::max())) {
        OPENVDB_THROW(openvdb::ValueError, "cannot write mesh '"
                                               << path << "' as PLY: " << points
                                               << " points do not fit in int indices");
    }
}

void writePly(ByteSink& out, const PolygonMesh& mesh, const std::vector<Vec3s>& normals,
    bool binary, const std::string& path)
{
    checkPlyPoints(mesh.points.size(), path);
    out.text(plyHeader(mesh.points.size(), mesh.triangles.size() + mesh.quads.size(), !normals.empty(), binary));
    writePlyVertices(out, mesh.points, normals, binary);
    writePlyFaces(out, mesh.triangles, binary);
    writePlyFaces(out, mesh.quads, binary);
}

void writeObj(ByteSink& out, const PolygonMesh& mesh, const std::vector<Vec3s>& normals)
{
    out.text("# written by bccvdb\n");
    for (const Vec3s& p : mesh.points) {
        out.text("v ");
        out.number(p[0], ' ');
        out.number(p[1], ' ');
        out.number(p[2], '\n');
    }
    for (const Vec3s& n : normals) {
        out.text("vn ");
        out.number(n[0], ' ');
        out.number(n[1], ' ');
        out.number(n[2], '\n');
    }
    const bool withNormals = !normals.empty();
    auto face = [&](const auto& f, int corners) {
        out.text("f ");
        for (int c = 0; c < corners; ++c) {
            const std::uint64_t i = std::uint64_t(f[fileCorner(corners, c)]) + 1; // OBJ counts from 1
            if (withNormals) {
                out.integer(i, '/');
                out.text("/");
            }
            out.integer(i, c + 1 < corners ? ' ' : '\n');
        }
    };
    for (const auto& t : mesh.triangles)
        face(t, 3);
    for (const auto& q : mesh.quads)
        face(q, 4);
}

void writeStl(ByteSink& out, const PolygonMesh& mesh, const std::string& path)
{
    const std::uint64_t count = mesh.triangleCount();
    if (count > std::numeric_limits<std::uint32_t>::max()) {
        OPENVDB_THROW(openvdb::ValueError, "cannot write mesh '"
                                               << path << "' as STL: " << count
                                               << " triangles exceed the format's 32-bit count");
    }
    // The header must not start with "solid", which marks ASCII STL.
    char header[80];
    std::memset(header, ' ', sizeof(header));
    const char* tag = "binary STL written by bccvdb";
    std::memcpy(header, tag, std::strlen(tag));
    out.put(header, sizeof(header));
    out.u32(std::uint32_t(count));
    auto tri = [&](openvdb::Index a, openvdb::Index b, openvdb::Index c) {
        const Vec3s& pa = mesh.points[a];
        const Vec3s& pb = mesh.points[b];
        const Vec3s& pc = mesh.points[c];
        // In double: the squared length of a float cross product overflows for large meshes.
        const openvdb::Vec3d e1 = openvdb::Vec3d(pb) - openvdb::Vec3d(pa);
        const openvdb::Vec3d e2 = openvdb::Vec3d(pc) - openvdb::Vec3d(pa);
        openvdb::Vec3d n = e1.cross(e2);
        const double len = n.length();
        n = len > 0.0 && std::isfinite(len) ? n / len : openvdb::Vec3d(0.0);
        for (int k = 0; k < 3; ++k)
            out.f32(float(n[k]));
        for (const Vec3s* p : {&pa, &pb, &pc}) {
            for (int k = 0; k < 3; ++k)
                out.f32((*p)[k]);
        }
        out.u16(0);
    };
    for (const auto& t : mesh.triangles)
        tri(t[0], t[2], t[1]); // the file's winding (fileCorner)
    for (const auto& q : mesh.quads) {
        tri(q[0], q[3], q[2]); // the quad (0, 3, 2, 1) split as (0, 1, 2) and (0, 2, 3)
        tri(q[0], q[2], q[1]);
    }
}

// ---------------------------------------------------------------- reading

[[noreturn]] void bad(const std::string& path, const std::string& why)
{
    OPENVDB_THROW(openvdb::IoError, "cannot read mesh '" << path << "': " << why);
}

std::string readWholeFile(const std::string& path)
{
    io_detail::ReadableFile file(path, "cannot read mesh");
    std::string data;
    data.resize(size_t(file.size()));
    data.resize(size_t(file.read(data.data(), data.size())));
    return data;
}

/// Adds a face of @a n corners: a triangle, a quad, or a fan of triangles.
void addFace(PolygonMesh& mesh, const std::vector<openvdb::Index>& c)
{
    if (c.size() == 3) {
        mesh.triangles.emplace_back(c[0], c[1], c[2]);
    } else if (c.size() == 4) {
        mesh.quads.emplace_back(c[0], c[1], c[2], c[3]);
    } else {
        for (size_t k = 1; k + 1 < c.size(); ++k)
            mesh.triangles.emplace_back(c[0], c[k], c[k + 1]);
    }
}

void checkIndices(const std::string& path, const PolygonMesh& mesh)
{
    const size_t n = mesh.points.size();
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
        for (int c = 0; c < 3; ++c) {
            if (mesh.triangles[f][c] >= n) {
                bad(path, "a face refers to vertex " + std::to_string(mesh.triangles[f][c]) +
                              ", but there are " + std::to_string(n) + " vertices");
            }
        }
    }
    for (size_t f = 0; f < mesh.quads.size(); ++f) {
        for (int c = 0; c < 4; ++c) {
            if (mesh.quads[f][c] >= n) {
                bad(path, "a face refers to vertex " + std::to_string(mesh.quads[f][c]) +
                              ", but there are " + std::to_string(n) + " vertices");
            }
        }
    }
}

enum class PlyEncoding { Ascii, BinaryLE, BinaryBE };

struct PlyType {
    int bytes = 0;
    bool isFloat = false;
    bool isSigned = false;
};

bool plyType(const std::string& name, PlyType& t)
{
    static const struct {
        const char* name;
        PlyType type;
    } table[] = {{"char", {1, false, true}}, {"int8", {1, false, true}},
        {"uchar", {1, false, false}}, {"uint8", {1, false, false}}, {"short", {2, false, true}},
        {"int16", {2, false, true}}, {"ushort", {2, false, false}}, {"uint16", {2, false, false}},
        {"int", {4, false, true}}, {"int32", {4, false, true}}, {"uint", {4, false, false}},
        {"uint32", {4, false, false}}, {"float", {4, true, true}}, {"float32", {4, true, true}},
        {"double", {8, true, true}}, {"float64", {8, true, true}}};
    for (const auto& e : table) {
        if (name == e.name) {
            t = e.type;
            return true;
        }
    }
    return false;
}

struct PlyProperty {
    std::string name;
    PlyType type;
    bool isList = false;
    PlyType countType;
};

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> props;
};

/// Reads the body of a PLY file value by value, in either encoding.
class PlyBody
{
public:
    PlyBody(const std::string& path, const std::string& data, size_t pos, PlyEncoding enc)
        : mPath(path)
        , mData(data)
        , mPos(pos)
        , mEnc(enc)
    {
    }
    size_t remaining() const { return mData.size() - mPos; }

    double read(const PlyType& t, const char* what)
    {
        if (mEnc == PlyEncoding::Ascii) return readAscii(what);
        if (remaining() < size_t(t.bytes)) {
            bad(mPath, std::string("the file ends early, in ") + what);
        }
        unsigned char b[8];
        std::memcpy(b, mData.data() + mPos, size_t(t.bytes));
        mPos += size_t(t.bytes);
        if (mEnc == PlyEncoding::BinaryBE) std::reverse(b, b + t.bytes);
        std::uint64_t u = 0;
        for (int k = 0; k < t.bytes; ++k)
            u |= std::uint64_t(b[k]) << (8 * k);
        if (t.isFloat) {
            if (t.bytes == 4) {
                float f;
                const std::uint32_t u32 = std::uint32_t(u);
                std::memcpy(&f, &u32, 4);
                return f;
            }
            double d;
            std::memcpy(&d, &u, 8);
            return d;
        }
        if (t.isSigned) {
            const int shift = 64 - 8 * t.bytes;
            return double(std::int64_t(u << shift) >> shift);
        }
        return double(u);
    }

private:
    double readAscii(const char* what)
    {
        const char* p = mData.data() + mPos;
        const char* end = mData.data() + mData.size();
        while (p < end && std::isspace(static_cast<unsigned char>(*p)))
            ++p;
        if (p == end) bad(mPath, std::string("the file ends early, in ") + what);
        if (*p == '+') ++p; // from_chars does not take a leading '+'
        double v = 0.0;
        const auto r = std::from_chars(p, end, v);
        if (r.ec != std::errc() ||
            (r.ptr < end && !std::isspace(static_cast<unsigned char>(*r.ptr)))) {
            const char* e = p;
            while (e < end && !std::isspace(static_cast<unsigned char>(*e)) && e - p < 40)
                ++e;
            bad(mPath,
                std::string("bad number '") + std::string(p, size_t(e - p)) + "' in " + what);
        }
        mPos = size_t(r.ptr - mData.data());
        return v;
    }

    const std::string& mPath;
    const std::string& mData;
    size_t mPos;
    PlyEncoding mEnc;
};

/// What a PLY header says: the body's encoding, its elements in order, and where it starts.
struct PlyHeader {
    PlyEncoding encoding = PlyEncoding::Ascii;
    std::vector<PlyElement> elements;
    size_t bodyStart = 0; ///< the byte after the end_header line
};

/// Parses a PLY header: lines up to and including "end_header".
class PlyHeaderParser
{
public:
    PlyHeaderParser(const std::string& path, const std::string& data)
        : mPath(path)
        , mData(data)
    {
    }

    PlyHeader parse()
    {
        size_t& pos = mHeader.bodyStart;
        bool ended = false;
        while (pos < mData.size()) {
            size_t eol = mData.find('\n', pos);
            if (eol == std::string::npos) bad(mPath, "the header has no end_header line");
            mLine = mData.substr(pos, eol - pos);
            pos = eol + 1;
            ++mLineNo;
            if (!mLine.empty() && mLine.back() == '\r') mLine.pop_back();
            std::istringstream ls(mLine);
            std::string key;
            ls >> key;
            if (mLineNo == 1) {
                if (key != "ply") bad(mPath, "not a PLY file (no 'ply' first line)");
                continue;
            }
            if (key.empty() || key == "comment" || key == "obj_info") continue;
            if (key == "format") {
                parseFormat(ls);
            } else if (key == "element") {
                parseElement(ls);
            } else if (key == "property") {
                parseProperty(ls);
            } else if (key == "end_header") {
                ended = true;
                break;
            } else {
                headerError("unknown keyword '" + key + "'");
            }
        }
        if (!ended) bad(mPath, "the header has no end_header line");
        if (!mHaveFormat) bad(mPath, "the header has no format line");
        return std::move(mHeader);
    }

private:
    /// "format ascii|binary_little_endian|binary_big_endian VERSION"
    void parseFormat(std::istringstream& ls)
    {
        std::string f, version;
        ls >> f >> version;
        if (f == "ascii")
            mHeader.encoding = PlyEncoding::Ascii;
        else if (f == "binary_little_endian")
            mHeader.encoding = PlyEncoding::BinaryLE;
        else if (f == "binary_big_endian")
            mHeader.encoding = PlyEncoding::BinaryBE;
        else
            headerError("unknown format '" + f + "'");
        mHaveFormat = true;
    }

    /// "element NAME COUNT"
    void parseElement(std::istringstream& ls)
    {
        PlyElement e;
        long long count = -1;
        ls >> e.name >> count;
        if (!ls || count < 0) headerError("expected 'element NAME COUNT'");
        e.count = std::uint64_t(count);
        mHeader.elements.push_back(e);
    }

    /// "property TYPE NAME" or "property list COUNTTYPE ITEMTYPE NAME", for the last element.
    void parseProperty(std::istringstream& ls)
    {
        if (mHeader.elements.empty()) headerError("a property before any element");
        PlyProperty p;
        std::string t;
        ls >> t;
        if (t == "list") {
            std::string ct, it;
            ls >> ct >> it >> p.name;
            if (!plyType(ct, p.countType) || p.countType.isFloat || !plyType(it, p.type)) {
                headerError("bad list property types");
            }
            p.isList = true;
        } else {
            ls >> p.name;
            if (!plyType(t, p.type)) headerError("unknown property type '" + t + "'");
        }
        if (p.name.empty()) headerError("a property without a name");
        mHeader.elements.back().props.push_back(p);
    }

    [[noreturn]] void headerError(const std::string& why) const
    {
        bad(mPath, "header line " + std::to_string(mLineNo) + " ('" + mLine + "'): " + why);
    }

    const std::string& mPath;
    const std::string& mData;
    PlyHeader mHeader;
    bool mHaveFormat = false;
    int mLineNo = 0;
    std::string mLine; ///< the current line, without its line end
};

/// Reads the elements of a PLY body, in header order, into a mesh: the vertex element's
/// positions (and normals, if it has nx, ny, nz), the face element's vertex index lists;
/// everything else is read past.
class PlyElementReader
{
public:
    PlyElementReader(const std::string& path, const std::string& data, const PlyHeader& header,
        PolygonMesh& mesh)
        : mPath(path)
        , mBody(path, data, header.bodyStart, header.encoding)
        , mMesh(mesh)
    {
    }

    void read(const PlyElement& e)
    {
        const bool isVertex = e.name == "vertex";
        const bool isFace = e.name == "face";
        int xyz[3] = {-1, -1, -1}, nxyz[3] = {-1, -1, -1};
        if (isVertex) findVertexProperties(e, xyz, nxyz);
        const int list = isFace ? findFaceList(e) : -1;
        if (isVertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)) {
            bad(mPath, "element vertex lacks one of the properties x, y, z");
        }
        if (isFace && list < 0) bad(mPath, "element face has no list property vertex_indices");
        const bool withNormals = isVertex && nxyz[0] >= 0 && nxyz[1] >= 0 && nxyz[2] >= 0;
        // Every item takes at least one byte (binary) or two characters (ASCII): a count beyond
        // that is a damaged header, not a reason to allocate.
        if (!e.props.empty() && e.count > mBody.remaining()) {
            bad(mPath, "element " + e.name + " announces " + std::to_string(e.count) +
                           " items, more than the file can hold");
        }
        if (isVertex) {
            readVertices(e, xyz, withNormals ? nxyz : nullptr);
        } else if (isFace) {
            readFaces(e, list);
        } else {
            skipElement(e);
        }
    }

    /// The normals read with the (last) vertex element, if it had them; else none.
    std::vector<Vec3s> takeNormals()
    {
        return mHaveNormals ? std::move(mNormals) : std::vector<Vec3s>();
    }

private:
    /// The (last) scalar properties named x, y, z and nx, ny, nz, or -1.
    static void findVertexProperties(const PlyElement& e, int xyz[3], int nxyz[3])
    {
        for (int i = 0; i < int(e.props.size()); ++i) {
            const std::string& n = e.props[i].name;
            if (e.props[i].isList) continue;
            for (int a = 0; a < 3; ++a) {
                if (n == std::string(1, char('x' + a))) xyz[a] = i;
                if (n == std::string("n") + char('x' + a)) nxyz[a] = i;
            }
        }
    }

    /// The (last) list property named vertex_indices or vertex_index, or -1.
    static int findFaceList(const PlyElement& e)
    {
        int list = -1;
        for (int i = 0; i < int(e.props.size()); ++i) {
            const std::string& n = e.props[i].name;
            if (e.props[i].isList && (n == "vertex_indices" || n == "vertex_index")) list = i;
        }
        return list;
    }

    /// One point per item from properties @a xyz, and one normal from @a nxyz unless null.
    void readVertices(const PlyElement& e, const int xyz[3], const int* nxyz)
    {
        mMesh.points.reserve(size_t(e.count));
        if (nxyz) mNormals.reserve(size_t(e.count));
        mHaveNormals = nxyz != nullptr;
        const std::string what = "element " + e.name;
        std::vector<double> vals(e.props.size());
        for (std::uint64_t item = 0; item < e.count; ++item) {
            for (size_t i = 0; i < e.props.size(); ++i) {
                const PlyProperty& p = e.props[i];
                if (p.isList) {
                    skipList(p, what, item);
                } else {
                    vals[i] = mBody.read(p.type, what.c_str());
                }
            }
            mMesh.points.emplace_back(
                float(vals[xyz[0]]), float(vals[xyz[1]]), float(vals[xyz[2]]));
            if (nxyz) {
                mNormals.emplace_back(
                    float(vals[nxyz[0]]), float(vals[nxyz[1]]), float(vals[nxyz[2]]));
            }
        }
    }

    /// One face per item from list property @a list; other properties are read past (all of
    /// them for @a list = -1).
    void readFaces(const PlyElement& e, int list)
    {
        // An element without properties takes no bytes, however many items it claims: do not
        // loop over a count that the file never had to back (an unoptimised build would hang).
        if (e.props.empty()) return;
        const std::string what = "element " + e.name;
        for (std::uint64_t item = 0; item < e.count; ++item) {
            for (size_t i = 0; i < e.props.size(); ++i) {
                const PlyProperty& p = e.props[i];
                if (!p.isList) {
                    mBody.read(p.type, what.c_str());
                } else if (int(i) == list) {
                    readFace(p, what, item);
                } else {
                    skipList(p, what, item);
                }
            }
        }
    }

    /// Reads past every item of an element the mesh does not use.
    void skipElement(const PlyElement& e) { readFaces(e, -1); }

    /// The length of list property @a p of item @a item: a whole number no larger than what
    /// the rest of the file could hold.
    std::uint64_t readListLength(const PlyProperty& p, const std::string& what, std::uint64_t item)
    {
        const double n = mBody.read(p.countType, what.c_str());
        if (n < 0 || n != std::floor(n) || n > double(mBody.remaining())) {
            bad(mPath, what + " item " + std::to_string(item) + " has a list of " +
                           std::to_string(n) + " entries");
        }
        return std::uint64_t(n);
    }

    void skipList(const PlyProperty& p, const std::string& what, std::uint64_t item)
    {
        const std::uint64_t n = readListLength(p, what, item);
        for (std::uint64_t k = 0; k < n; ++k) mBody.read(p.type, what.c_str());
    }

    /// Face @a item: its list of vertex indices (each a whole number that fits an Index, at
    /// least three of them), added as a triangle, a quad or a fan of triangles.
    void readFace(const PlyProperty& p, const std::string& what, std::uint64_t item)
    {
        const std::uint64_t n = readListLength(p, what, item);
        mCorners.clear();
        for (std::uint64_t k = 0; k < n; ++k) {
            const double v = mBody.read(p.type, what.c_str());
            if (v < 0 || v != std::floor(v) ||
                v > double(std::numeric_limits<openvdb::Index>::max())) {
                bad(mPath, "face " + std::to_string(item) + " has a bad vertex index " +
                               std::to_string(v));
            }
            mCorners.push_back(openvdb::Index(v));
        }
        if (mCorners.size() < 3) {
            bad(mPath, "face " + std::to_string(item) + " has " + std::to_string(mCorners.size()) +
                           " corners");
        }
        addFace(mMesh, mCorners);
    }

    const std::string& mPath;
    PlyBody mBody;
    PolygonMesh& mMesh;
    std::vector<Vec3s> mNormals;
    bool mHaveNormals = false;
    std::vector<openvdb::Index> mCorners; ///< reused from face to face
};

PolygonMesh readPly(const std::string& path, const std::string& data, std::vector<Vec3s>* normals)
{
    const PlyHeader header = PlyHeaderParser(path, data).parse();
    PolygonMesh mesh;
    PlyElementReader reader(path, data, header, mesh);
    for (const PlyElement& e : header.elements) reader.read(e);
    checkIndices(path, mesh);
    if (normals) *normals = reader.takeNormals();
    return mesh;
}

PolygonMesh readObj(const std::string& path, const std::string& data, std::vector<Vec3s>* normals)
{
    PolygonMesh mesh;
    std::vector<Vec3s> vn;
    std::vector<long long> normalOf; // per point: index into vn, or -1
    bool anyNormalRef = false;
    std::vector<openvdb::Index> corners;
    size_t pos = 0;
    int lineNo = 0;
    // A file that is neither PLY nor OBJ (an STL, an image, ...) has content but no statement of
    // OBJ's: refused, rather than read as an empty mesh.
    static const char* const kObjStatements[] = {"v", "vn", "vt", "vp", "f", "l", "p", "o", "g", "s",
        "usemtl", "mtllib", "cstype", "deg", "curv", "surf", "parm", "end", "lod"};
    int firstContentLine = 0;
    bool anyStatement = false;
    while (pos < data.size()) {
        size_t eol = data.find('\n', pos);
        if (eol == std::string::npos) eol = data.size();
        std::string_view line(data.data() + pos, eol - pos);
        pos = eol + 1;
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        auto lineError = [&](const std::string& why) {
            bad(path, "line " + std::to_string(lineNo) + ": " + why);
        };
        // Split into whitespace-separated tokens.
        std::vector<std::string_view> tok;
        for (size_t i = 0; i < line.size();) {
            while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i])))
                ++i;
            size_t j = i;
            while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j])))
                ++j;
            if (j > i) tok.push_back(line.substr(i, j - i));
            i = j;
        }
        if (tok.empty() || tok[0][0] == '#') continue;
        if (!firstContentLine) firstContentLine = lineNo;
        for (const char* k : kObjStatements) anyStatement = anyStatement || tok[0] == k;
        auto number = [&](std::string_view s) {
            float v = 0.0f;
            const char* b = s.data();
            if (!s.empty() && *b == '+') ++b;
            const auto r = std::from_chars(b, s.data() + s.size(), v);
            if (r.ec != std::errc() || r.ptr != s.data() + s.size()) {
                lineError("bad number '" + std::string(s) + "'");
            }
            return v;
        };
        if (tok[0] == "v" || tok[0] == "vn") {
            if (tok.size() < 4) lineError("'" + std::string(tok[0]) + "' needs three numbers");
            const Vec3s v(number(tok[1]), number(tok[2]), number(tok[3]));
            if (tok[0] == "v") {
                mesh.points.push_back(v);
                normalOf.push_back(-1);
            } else {
                vn.push_back(v);
            }
        } else if (tok[0] == "f") {
            if (tok.size() < 4) lineError("a face needs at least three corners");
            corners.clear();
            for (size_t c = 1; c < tok.size(); ++c) {
                // v, v/t, v/t/n or v//n
                const std::string_view t = tok[c];
                const size_t s1 = t.find('/');
                auto index = [&](std::string_view s, size_t count, const char* kind) -> size_t {
                    long long i = 0;
                    const auto r = std::from_chars(s.data(), s.data() + s.size(), i);
                    if (r.ec != std::errc() || r.ptr != s.data() + s.size() || i == 0) {
                        lineError(std::string("bad ") + kind + " index '" + std::string(s) + "'");
                    }
                    const long long k = i > 0 ? i - 1 : (long long)count + i;
                    if (k < 0 || k >= (long long)count) {
                        lineError(std::string(kind) + " index " + std::to_string(i) +
                                  " is out of range (" + std::to_string(count) + " so far)");
                    }
                    return size_t(k);
                };
                const size_t v = index(t.substr(0, s1), mesh.points.size(), "vertex");
                corners.push_back(openvdb::Index(v));
                if (s1 != std::string_view::npos) {
                    const size_t s2 = t.find('/', s1 + 1);
                    if (s2 != std::string_view::npos && s2 + 1 < t.size()) {
                        normalOf[v] = (long long)index(t.substr(s2 + 1), vn.size(), "normal");
                        anyNormalRef = true;
                    }
                }
            }
            addFace(mesh, corners);
        }
        // vt, l, o, g, s, usemtl, mtllib and the rest carry nothing a PolygonMesh holds.
    }
    if (firstContentLine && !anyStatement) {
        bad(path, "it is neither PLY nor OBJ (no OBJ statement from line " + std::to_string(firstContentLine) +
                      " on; STL is written, not read)");
    }
    if (normals) {
        normals->clear();
        if (anyNormalRef) {
            normals->resize(mesh.points.size(), Vec3s(0.0f));
            for (size_t i = 0; i < normalOf.size(); ++i) {
                if (normalOf[i] >= 0) (*normals)[i] = vn[size_t(normalOf[i])];
            }
        } else if (!vn.empty() && vn.size() == mesh.points.size()) {
            *normals = vn;
        }
    }
    return mesh;
}

} // namespace

namespace {

/// PLY, OBJ and STL expect counter-clockwise faces seen from outside; in memory bccvdb follows
/// volumeToMesh's (Houdini's) clockwise winding. Files get the reversed winding, and reading
/// reverses it back, so a round trip returns the mesh exactly.
void reverseWinding(PolygonMesh& mesh)
{
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
    for (auto& q : mesh.quads) std::swap(q[1], q[3]);
}

// ---------------------------------------------------------------- the formats

/// One row per format: adding a format is a writer (and a reader in readMesh) and a row here.
struct FormatRow {
    MeshFormat format;
    const char* name;      ///< meshFormatName
    const char* alias;     ///< another name parseMeshFormat accepts, or null
    const char* extension; ///< what meshFormatFromPath maps to this format, or null
    void (*write)(ByteSink&, const PolygonMesh&, const std::vector<Vec3s>& normals, const std::string& path);
    /// The file's size, for the progress of writing it: exact for the binary formats, typical
    /// for the text ones (about 10 characters per number).
    std::uint64_t (*expectedBytes)(const PolygonMesh&, bool withNormals);
};

std::uint64_t textBytes(const PolygonMesh& m, bool n)
{
    return 100 + m.points.size() * (n ? 6 : 3) * 11 + m.triangles.size() * 3 * 9 + m.quads.size() * 4 * 9;
}

const FormatRow kFormats[] = {
    {MeshFormat::PlyBinary, "ply-binary", "ply", ".ply",
        [](ByteSink& o, const PolygonMesh& m, const std::vector<Vec3s>& n, const std::string& p) { writePly(o, m, n, true, p); },
        [](const PolygonMesh& m, bool n) -> std::uint64_t {
            return 300 + m.points.size() * (n ? 24 : 12) + m.triangles.size() * 13 + m.quads.size() * 17;
        }},
    {MeshFormat::PlyAscii, "ply-ascii", nullptr, nullptr,
        [](ByteSink& o, const PolygonMesh& m, const std::vector<Vec3s>& n, const std::string& p) { writePly(o, m, n, false, p); },
        textBytes},
    {MeshFormat::Obj, "obj", nullptr, ".obj",
        [](ByteSink& o, const PolygonMesh& m, const std::vector<Vec3s>& n, const std::string&) { writeObj(o, m, n); },
        textBytes},
    {MeshFormat::Stl, "stl", nullptr, ".stl",
        [](ByteSink& o, const PolygonMesh& m, const std::vector<Vec3s>&, const std::string& p) { writeStl(o, m, p); },
        [](const PolygonMesh& m, bool) -> std::uint64_t { return 84 + (m.triangles.size() + 2 * m.quads.size()) * 50; }},
};

const FormatRow& formatRow(MeshFormat f)
{
    for (const FormatRow& r : kFormats) {
        if (r.format == f) return r;
    }
    OPENVDB_THROW(openvdb::ValueError, "unknown mesh format");
}

/// "a, b or c" of what each row offers.
std::string listOf(const char* FormatRow::*field, const char* prefix)
{
    std::vector<std::string> names;
    for (const FormatRow& r : kFormats) {
        if (r.*field) names.push_back(std::string(prefix) + r.*field);
    }
    std::string out;
    for (size_t i = 0; i < names.size(); ++i) out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
    return out;
}

} // namespace

MeshFormat meshFormatFromPath(const std::string& path)
{
    const std::string ext = lower(std::filesystem::path(path).extension().string());
    for (const FormatRow& r : kFormats) {
        if (r.extension && ext == r.extension) return r.format;
    }
    OPENVDB_THROW(openvdb::ValueError, "cannot tell the mesh format of '"
                                           << path << "' from its extension '" << ext << "' (expected "
                                           << listOf(&FormatRow::extension, "") << ")");
}

MeshFormat parseMeshFormat(const std::string& name)
{
    const std::string n = lower(name);
    for (const FormatRow& r : kFormats) {
        if (n == r.name || (r.alias && n == r.alias)) return r.format;
    }
    std::vector<std::string> all;
    for (const FormatRow& r : kFormats) {
        if (r.alias) all.push_back(r.alias);
        all.push_back(r.name);
    }
    std::string expected;
    for (size_t i = 0; i < all.size(); ++i) expected += (i == 0 ? "" : i + 1 == all.size() ? " or " : ", ") + all[i];
    OPENVDB_THROW(openvdb::ValueError, "unknown mesh format '" << name << "' (expected " << expected << ")");
}

const char* meshFormatName(MeshFormat format) { return formatRow(format).name; }

void writeMesh(const std::string& path, const PolygonMesh& meshIn, MeshFormat format,
    const std::vector<Vec3s>& normals, const std::vector<std::string>& inputs, Interrupter* interrupter)
{
    validateMesh(path, meshIn, normals);
    Progress progress(interrupter, ("writing " + path).c_str());
    progress.beginStage(0.0, 1.0, formatRow(format).expectedBytes(meshIn, !normals.empty()));
    // The writers reverse the winding as they go (fileCorner), so the mesh is not copied.
    const PolygonMesh& mesh = meshIn;
    AtomicFile file(path, inputs);
    ByteSink out(file, progress);
    formatRow(format).write(out, mesh, normals, path);
    out.flush();
    progress.finish();
    file.commit();
}

void writeMesh(const std::string& path, const PolygonMesh& mesh, const std::vector<Vec3s>& normals,
    const std::vector<std::string>& inputs, Interrupter* interrupter)
{
    writeMesh(path, mesh, meshFormatFromPath(path), normals, inputs, interrupter);
}

// ---------------------------------------------------------------- a PLY file written in pieces

struct PlyStreamWriter::Spool {
    AtomicFile file; ///< never committed: removed when done, or on an interrupt
    Progress progress{nullptr, nullptr};
    ByteSink sink{file, progress};
    std::uint64_t bytes = 0;
    explicit Spool(const std::string& path) : file(path) {}
};

PlyStreamWriter::PlyStreamWriter(const std::string& path, bool withNormals, bool binary,
    const std::vector<std::string>& inputs, Interrupter* interrupter)
    : mPath(path), mInputs(inputs), mNormals(withNormals), mBinary(binary), mInterrupter(interrupter)
{
    AtomicFile::checkNotAnInput(path, inputs);
    // Beside the target (the same file system, so no other disk fills up), hidden, and removed
    // however the writing ends.
    mVertices = std::make_unique<Spool>(path + ".vertices");
    mFaces = std::make_unique<Spool>(path + ".faces");
}

PlyStreamWriter::~PlyStreamWriter() = default;

void PlyStreamWriter::add(const std::vector<Vec3s>& points, const std::vector<Vec3s>& normals,
    const std::vector<openvdb::Vec3I>& triangles)
{
    if (mCommitted) OPENVDB_THROW(openvdb::ValueError, "cannot add to '" << mPath << "': it is written already");
    if (normals.size() != (mNormals ? points.size() : 0)) {
        OPENVDB_THROW(openvdb::ValueError, "cannot write mesh '" << mPath << "': " << normals.size()
                                                                 << " normals given for " << points.size() << " points");
    }
    const std::uint64_t total = mPoints + points.size();
    for (size_t f = 0; f < triangles.size(); ++f) {
        for (int c = 0; c < 3; ++c) {
            if (triangles[f][c] >= total) {
                OPENVDB_THROW(openvdb::ValueError, "cannot write mesh '" << mPath << "': triangle "
                                                       << mTriangles + f << " refers to point " << triangles[f][c]
                                                       << ", but there are " << total << " points so far");
            }
        }
    }
    checkPlyPoints(total, mPath);
    writePlyVertices(mVertices->sink, points, normals, mBinary);
    writePlyFaces(mFaces->sink, triangles, mBinary);
    mPoints = total;
    mTriangles += triangles.size();
}

void PlyStreamWriter::commit()
{
    if (mCommitted) return;
    mVertices->sink.flush();
    mFaces->sink.flush();
    Progress progress(mInterrupter, ("writing " + mPath).c_str());
    AtomicFile out(mPath, mInputs);
    const std::string header = plyHeader(mPoints, mTriangles, mNormals, mBinary);
    out.write(header);
    std::vector<char> buf(std::size_t(1) << 20);
    for (Spool* s : {mVertices.get(), mFaces.get()}) {
        s->file.flush();
        std::ifstream in(s->file.tempPath(), std::ios::binary);
        if (!in) OPENVDB_THROW(openvdb::IoError, "cannot write '" << mPath << "': its spool file cannot be read back");
        struct stat st;
        const std::uint64_t bytes = ::stat(s->file.tempPath().c_str(), &st) == 0 ? std::uint64_t(st.st_size) : 0;
        progress.beginStage(s == mVertices.get() ? 0.0 : 0.5, s == mVertices.get() ? 0.5 : 1.0, bytes);
        while (in) {
            in.read(buf.data(), std::streamsize(buf.size()));
            const std::streamsize got = in.gcount();
            if (got <= 0) break;
            out.write(buf.data(), size_t(got));
            progress.advance(std::uint64_t(got));
        }
        if (in.bad()) OPENVDB_THROW(openvdb::IoError, "cannot write '" << mPath << "': reading its spool file failed");
        s->file.discard();
    }
    progress.finish();
    out.commit();
    mCommitted = true;
}

std::string plyHeaderBytes(
    const std::string& path, std::uint64_t points, std::uint64_t faces, bool withNormals, bool binary)
{
    checkPlyPoints(points, path);
    return plyHeader(points, faces, withNormals, binary);
}

void appendPlyVertexBytes(std::string& out, const std::vector<Vec3s>& points, const std::vector<Vec3s>& normals, bool binary)
{
    if (!normals.empty() && normals.size() != points.size()) {
        OPENVDB_THROW(openvdb::ValueError, "PLY vertex records: " << normals.size() << " normals given for "
                                                                  << points.size() << " points");
    }
    ByteSink sink(out);
    writePlyVertices(sink, points, normals, binary);
}

void appendPlyTriangleBytes(std::string& out, const std::vector<openvdb::Vec3I>& triangles, bool binary)
{
    ByteSink sink(out);
    writePlyFaces(sink, triangles, binary);
}

PolygonMesh readMesh(const std::string& path, std::vector<Vec3s>* normals)
{
    const std::string data = readWholeFile(path);
    const bool ply =
        data.size() >= 4 && data.compare(0, 3, "ply") == 0 && (data[3] == '\n' || data[3] == '\r');
    PolygonMesh mesh = ply ? readPly(path, data, normals) : readObj(path, data, normals);
    reverseWinding(mesh);
    return mesh;
}

} // namespace bccvdb

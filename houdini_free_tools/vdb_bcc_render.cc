// vdb_bcc_render.cc: the -render action (a picture of the last mesh, as a PNG file), and the view
// options it shares with -compare's render= (vdb_bcc_render.h).
#include "vdb_bcc_render.h"
#include "vdb_bcc_actions.h"

#include <bccvdb/analysis/MeshError.h>
#include <bccvdb/render/PngIO.h>
#include <bccvdb/render/Render.h>

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <utility>

namespace bccvdb {
namespace tool {

namespace {

/// The whole of @a text as a finite number.
bool parseNumber(const std::string& text, double& out)
{
    char* end = nullptr;
    out = std::strtod(text.c_str(), &end);
    return !text.empty() && end == text.c_str() + text.size() && std::isfinite(out);
}

void checkElevation(const std::string& text)
{
    double e = 0.0;
    if (!parseNumber(text, e) || e < -90.0 || e > 90.0) {
        throw UsageError("must be an elevation in [-90, 90] degrees, got '" + text + "'");
    }
}

/// view=AZ,EL as two numbers. @throw UsageError
std::pair<double, double> parseView(const std::string& text)
{
    const size_t comma = text.find(',');
    double az = 0.0, el = 0.0;
    if (comma == std::string::npos || !parseNumber(text.substr(0, comma), az) ||
        !parseNumber(text.substr(comma + 1), el)) {
        throw UsageError("must be AZIMUTH,ELEVATION in degrees (e.g. 30,20), got '" + text + "'");
    }
    checkElevation(text.substr(comma + 1));
    return {az, el};
}

/// size=WxH. @throw UsageError
std::pair<int, int> parseSize(const std::string& text)
{
    const size_t x = text.find('x');
    auto side = [&](const std::string& s, int& out) {
        char* end = nullptr;
        const long v = std::strtol(s.c_str(), &end, 10);
        if (s.empty() || end != s.c_str() + s.size() || v < kMinRenderSide || v > kMaxRenderSide)
            return false;
        out = int(v);
        return true;
    };
    int w = 0, h = 0;
    if (x == std::string::npos || !side(text.substr(0, x), w) || !side(text.substr(x + 1), h)) {
        throw UsageError("must be WIDTHxHEIGHT with each side " + std::to_string(kMinRenderSide) +
                         " to " + std::to_string(kMaxRenderSide) + " pixels (e.g. 800x600), got '" +
                         text + "'");
    }
    return {w, h};
}

const char* const kRenderKeys[] = {
    "view", "azimuth", "elevation", "size", "wireframe", "shading", "projection"};

/// The normals -mesh kept beside the mesh (normals=gradient or mesh), or null: none were kept,
/// or they belong to an earlier mesh.
const std::vector<openvdb::Vec3s>* keptNormals(const ToolState& state)
{
    const bool kept = !state.normals.empty() && state.normals.size() == state.mesh->points.size();
    return kept ? &state.normals : nullptr;
}

void actionRender(const Action& a, ToolState& state)
{
    if (a.files.size() != 1) throw UsageError("-render takes exactly one file (out.png)");
    const std::string path = a.files[0];
    if (lowerExtension(path) != ".png")
        throw UsageError("-render: '" + path + "' is not a .png file");
    if (state.deferredMesh) {
        throw UsageError("-render " + path + ": the mesh of '" + state.deferredMesh->volume +
                         "' is made out of core, straight into a PLY file (-write FILE.ply); it is never in memory whole");
    }
    if (!state.mesh)
        throw UsageError("-render " + path + ": there is no mesh yet (use -mesh first)");
    const RenderOptions options = renderOptions(a, 800, 600);
    PolygonMesh& mesh = *state.mesh;
    const std::vector<openvdb::Vec3s>* normals = nullptr;
    std::vector<openvdb::Vec3s> own;
    std::ostringstream shading;
    shading << std::fixed << std::setprecision(2);
    if (options.shading == Shading::Flat) {
        shading << "flat";
    } else if ((normals = keptNormals(state))) {
        shading << "kept normals";
    } else {
        const auto t0 = std::chrono::steady_clock::now();
        own = meshVertexNormals(mesh);
        normals = &own;
        shading << "area-weighted normals (" << seconds(t0) << " s)";
    }
    // Embree reads 16 bytes at the last point: room for one more lets the renderer share the
    // points instead of copying them, and the old array is gone before the BVH is built.
    if (mesh.points.capacity() == mesh.points.size()) mesh.points.reserve(mesh.points.size() + 1);
    const ProgressLabel label(state, state.meshName);
    const auto t0 = std::chrono::steady_clock::now();
    const Image image = renderMesh(mesh, normals, options, state.interrupter);
    const double renderSeconds = seconds(t0);
    writePng(path, image, state.inputs);
    std::cout << "wrote " << path << ": " << image.width << "x" << image.height << ", "
              << mesh.triangleCount() << " triangles, " << shading.str()
              << (options.wireframe ? ", wireframe" : "") << ", rendered in " << std::fixed
              << std::setprecision(2) << renderSeconds << " s\n";
    std::cout.unsetf(std::ios::fixed);
}

const ActionRegistration registration{85,
    {"render", "render the last mesh to a PNG file (Embree ray casting; y up)", renderSpecs(),
        true},
    actionRender};

} // namespace

std::vector<OptionSpec> renderSpecs()
{
    return {checkedOption("view",
                "AZ,EL: azimuth about +y from +z towards +x, elevation, degrees (30,20)",
                [](const std::string& t) { parseView(t); }),
        numberOption("azimuth", "degrees, instead of view= (30)"),
        checkedOption("elevation", "degrees in [-90, 90], instead of view= (20)", checkElevation),
        checkedOption("size",
            "WxH pixels, " + std::to_string(kMinRenderSide) + " to " +
                std::to_string(kMaxRenderSide) + " per side (800x600; -compare: 480x480 per mesh)",
            [](const std::string& t) { parseSize(t); }),
        choiceOption("wireframe", "on | off: draw the faces' edges (off)", {"on", "off"}),
        choiceOption("shading",
            "normals | flat: per-point normals interpolated, or each face's plane (normals)",
            {"normals", "flat"}),
        choiceOption("projection", "perspective | orthographic (perspective)",
            {"perspective", "orthographic"})};
}

bool hasRenderOption(const Action& a)
{
    for (const char* key : kRenderKeys) {
        if (a.has(key)) return true;
    }
    return false;
}

RenderOptions renderOptions(const Action& a, int width, int height)
{
    RenderOptions o;
    o.width = width;
    o.height = height;
    if (a.has("view") && (a.has("azimuth") || a.has("elevation"))) {
        throw UsageError("-" + a.name + ": give view=AZ,EL or azimuth=/elevation=, not both");
    }
    if (a.has("view")) std::tie(o.azimuthDeg, o.elevationDeg) = parseView(a.get("view"));
    o.azimuthDeg = a.getDouble("azimuth", o.azimuthDeg);
    o.elevationDeg = a.getDouble("elevation", o.elevationDeg);
    if (a.has("size")) std::tie(o.width, o.height) = parseSize(a.get("size"));
    o.wireframe = a.get("wireframe", "off") == "on";
    o.shading = a.get("shading", "normals") == "flat" ? Shading::Flat : Shading::Normals;
    o.projection = a.get("projection", "perspective") == "orthographic" ? Projection::Orthographic
                                                                        : Projection::Perspective;
    return o;
}

} // namespace tool
} // namespace bccvdb

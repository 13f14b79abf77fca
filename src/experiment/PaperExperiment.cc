// PaperExperiment.cc: Tables 1–4 of the paper from one-pass isovalue sweeps.
#include <bccvdb/io/AtomicFile.h>
#include <bccvdb/experiment/PaperExperiment.h>
#include <bccvdb/core/Vocabulary.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>

namespace bccvdb {

const char* conventionName(BoundaryConvention c)
{
    switch (c) {
    case BoundaryConvention::Open: return "open";
    case BoundaryConvention::Closed: return "closed";
    case BoundaryConvention::Paper: return "paper";
    }
    return "?";
}

const std::vector<BoundaryConvention>& allConventions()
{
    static const std::vector<BoundaryConvention> all = {
        BoundaryConvention::Open, BoundaryConvention::Closed, BoundaryConvention::Paper};
    return all;
}

bool parseConvention(const std::string& name, BoundaryConvention& out)
{
    return parseName(allConventions(), conventionName, name, out);
}

Boundary bccBoundary(BoundaryConvention c)
{
    switch (c) {
    case BoundaryConvention::Open: return Boundary::AllActive;
    case BoundaryConvention::Closed: return Boundary::Active;
    case BoundaryConvention::Paper: return Boundary::AllPrimaryActive;
    }
    return Boundary::Active;
}

Boundary cartesianBoundary(BoundaryConvention c)
{
    return c == BoundaryConvention::Closed ? Boundary::Active : Boundary::AllActive;
}

const std::vector<Method>& experimentMethods()
{
    static const std::vector<Method> m = {Method::MC, Method::MT, Method::MMO, Method::MMH, Method::MO};
    return m;
}

MethodSummary summarise(const SweepCounts& method, const SweepCounts& mc)
{
    MethodSummary s;
    s.method = method.method;
    double perCell = 0, tris = 0, cells = 0, ratio = 0, ratio2 = 0;
    int n = 0;
    for (size_t k = 0; k < method.triangles.size() && k < mc.triangles.size(); ++k) {
        if (method.triangles[k] == 0 || mc.triangles[k] == 0) continue; // no surface: skipped
        const double r = double(method.triangles[k]) / double(mc.triangles[k]);
        perCell += double(method.triangles[k]) / double(method.cellsIntersected[k]);
        tris += double(method.triangles[k]);
        cells += double(method.cellsIntersected[k]);
        ratio += r;
        ratio2 += r * r;
        ++n;
    }
    s.isovalues = n;
    if (n > 0) {
        s.trianglesPerCell = perCell / n;
        s.meanTriangles = tris / n;
        s.meanCells = cells / n;
        s.ratioMean = ratio / n;
        // Population standard deviation over the isovalues, as a spread rather than an error.
        s.ratioStd = std::sqrt(std::max(0.0, ratio2 / n - s.ratioMean * s.ratioMean));
    }
    return s;
}

VolumeSweep sweepVolume(const ExperimentVolume& volume, BoundaryConvention convention,
    const std::vector<double>& isovalues, Interrupter* interrupter)
{
    const auto t0 = std::chrono::steady_clock::now();
    VolumeSweep out;
    out.volume = volume.name;
    out.convention = convention;
    ExtractionOptions cart, bcc;
    cart.boundary = cartesianBoundary(convention);
    bcc.boundary = bccBoundary(convention);
    cart.interrupter = bcc.interrupter = interrupter;
    for (Method m : experimentMethods()) {
        out.counts.push_back(m == Method::MC
                                 ? sweepIsovaluesCartesian(*volume.cartesian, isovalues, cart)
                                 : sweepIsovalues(volume.bcc, m, isovalues, bcc));
    }
    for (const SweepCounts& c : out.counts) out.summaries.push_back(summarise(c, out.counts[0]));
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

PaperFigures paperFigures(const std::string& volumeName, Method method)
{
    // NAME@... is NAME at another density (e.g. neghip@T=h): the same dataset of the paper.
    const std::string volume = volumeName.substr(0, volumeName.find('@'));
    // Tables 2, 3 and 4 of the paper, for the datasets we also have (M-Lobb and Neghip).
    struct Row {
        const char* volume;
        Method method;
        PaperFigures f;
    };
    static const Row rows[] = {
        {"mlobb", Method::MC, {2.07, 11398, 1.0, 0.0}},
        {"mlobb", Method::MT, {1.32, 18821, 1.66, 0.15}},
        {"mlobb", Method::MMO, {3.48, 15208, 1.34, 0.10}},
        {"mlobb", Method::MMH, {2.68, 8574, 0.75, 0.07}},
        {"neghip", Method::MC, {1.99, 20755, 1.0, 0.0}},
        {"neghip", Method::MT, {1.29, 85428, 4.00, 0.49}},
        {"neghip", Method::MMO, {3.20, 66037, 3.10, 0.38}},
        {"neghip", Method::MMH, {2.25, 36531, 1.74, 0.22}},
    };
    for (const Row& r : rows) {
        if (volume == r.volume && method == r.method) return r.f;
    }
    return {};
}

namespace {

std::string fixed(double v, int digits)
{
    std::ostringstream os;
    os << std::fixed << std::setprecision(digits) << v;
    return os.str();
}

std::string withPaper(const std::string& ours, double paper, int digits)
{
    return paper < 0 ? ours : ours + " (" + fixed(paper, digits) + ")";
}

std::string methodHeader(Method m)
{
    switch (m) {
    case Method::MC: return "MC (cubic)";
    case Method::MT: return "MT";
    case Method::MMO: return "MMO";
    case Method::MMH: return "MMH";
    case Method::MO: return "MO 3A";
    default: return methodName(m);
    }
}

std::string header(const char* first)
{
    std::string h = std::string("| ") + first;
    std::string rule = "|---";
    for (Method m : experimentMethods()) {
        h += " | " + methodHeader(m);
        rule += "|---";
    }
    return h + " |\n" + rule + "|\n";
}

} // namespace

std::string formatTables(const std::vector<ExperimentVolume>& volumes,
    const std::vector<VolumeSweep>& sweeps, BoundaryConvention convention)
{
    std::ostringstream md;
    md << "Boundary convention: **" << conventionName(convention) << "**. "
       << "Paper figures in parentheses where the paper has the dataset.\n\n";
    md << "**Table 1: datasets**\n\n| volume | Cartesian | BCC | BCC from |\n|---|---|---|---|\n";
    for (const auto& v : volumes) {
        md << "| " << v.name << " | " << v.cartesianDims << " | " << v.bccDims << " | "
           << v.bccSource << " |\n";
    }
    struct Table {
        const char* title;
        std::function<std::string(const MethodSummary&, const PaperFigures&)> cell;
    };
    const Table tables[] = {
        {"Table 2: triangles per intersected cell (mean over isovalues)",
            [](const MethodSummary& s, const PaperFigures& p) {
                return withPaper(fixed(s.trianglesPerCell, 2), p.trianglesPerCell, 2);
            }},
        {"Table 3: mean triangle count",
            [](const MethodSummary& s, const PaperFigures& p) {
                return withPaper(fixed(s.meanTriangles, 0), p.meanTriangles, 0);
            }},
        {"Table 4: triangles relative to MC at the same isovalue (mean ± std over isovalues)",
            [](const MethodSummary& s, const PaperFigures& p) {
                std::string ours = fixed(s.ratioMean, 2) + " ± " + fixed(s.ratioStd, 2);
                if (p.ratioMean < 0) return ours;
                return ours + " (" + fixed(p.ratioMean, 2) + " ± " + fixed(p.ratioStd, 2) + ")";
            }},
    };
    for (const Table& t : tables) {
        md << "\n**" << t.title << "**\n\n" << header("volume");
        for (const auto& sw : sweeps) {
            if (sw.convention != convention) continue;
            md << "| " << sw.volume;
            for (const auto& s : sw.summaries) md << " | " << t.cell(s, paperFigures(sw.volume, s.method));
            md << " |\n";
        }
    }
    return md.str();
}

std::string writeVolumeReport(const std::string& folder, const ExperimentVolume& volume,
    const std::vector<VolumeSweep>& sweeps)
{
    std::filesystem::create_directories(folder);
    std::ostringstream md;
    md << "# " << volume.name << "\n\nCartesian " << volume.cartesianDims << ", BCC "
       << volume.bccDims << " (" << volume.bccSource << ").\n";
    for (const VolumeSweep& sw : sweeps) {
        std::ostringstream csv;
        csv << "isovalue";
        for (const auto& c : sw.counts) {
            csv << ",cells_" << methodName(c.method) << ",triangles_" << methodName(c.method);
        }
        csv << "\n";
        const size_t K = sw.counts.empty() ? 0 : sw.counts[0].isovalues.size();
        for (size_t k = 0; k < K; ++k) {
            csv << sw.counts[0].isovalues[k];
            for (const auto& c : sw.counts) csv << "," << c.cellsIntersected[k] << "," << c.triangles[k];
            csv << "\n";
        }
        const std::string csvPath =
            folder + "/" + volume.name + "_" + conventionName(sw.convention) + ".csv";
        writeFileAtomically(csvPath, [&](AtomicFile& f) { f.write(csv.str()); });
        md << "\n## Boundary " << conventionName(sw.convention) << " (" << fixed(sw.seconds, 2)
           << " s)\n\n| method | isovalues | triangles/cell | mean cells | mean triangles | ratio to MC |\n"
           << "|---|---|---|---|---|---|\n";
        for (const auto& s : sw.summaries) {
            const PaperFigures p = paperFigures(volume.name, s.method);
            md << "| " << methodHeader(s.method) << " | " << s.isovalues << " | "
               << withPaper(fixed(s.trianglesPerCell, 2), p.trianglesPerCell, 2) << " | "
               << fixed(s.meanCells, 0) << " | "
               << withPaper(fixed(s.meanTriangles, 0), p.meanTriangles, 0) << " | "
               << fixed(s.ratioMean, 2) << " ± " << fixed(s.ratioStd, 2);
            if (p.ratioMean >= 0) md << " (" << fixed(p.ratioMean, 2) << " ± " << fixed(p.ratioStd, 2) << ")";
            md << " |\n";
        }
    }
    const std::string text = md.str();
    writeFileAtomically(folder + "/" + volume.name + ".md", [&](AtomicFile& f) { f.write(text); });
    return text;
}

} // namespace bccvdb

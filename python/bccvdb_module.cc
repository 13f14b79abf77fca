// bccvdb_module.cc: the Python module `bccvdb` (pybind11): BCC volumes and Cartesian grids
// from and to .vdb files and NumPy arrays, resampling between the lattices, isosurfaces as NumPy
// arrays, and isovalue sweeps. help(bccvdb) is the reference; README, Use it from elsewhere,
// has an example and says how to hand data to and from pyopenvdb.
//
// Conventions kept throughout:
// - A 3-D array is indexed a[x, y, z], as pyopenvdb's copyToArray/copyFromArray index theirs.
//   The library's dense layouts are x-fastest, which is NumPy's Fortran order: arrays come out
//   Fortran-ordered without a copy, and go in without one when they are already float32 and
//   Fortran-ordered (any other array is converted once, by NumPy).
// - Results are handed over without copying element by element: the library's vectors are
//   moved into the arrays' owners (a capsule), so a mesh costs what the C++ call costs.
// - Heavy calls run without the GIL, and stop on Ctrl-C (KeyboardInterrupt) through the
//   library's interrupter.
// - Errors raise ValueError, OSError or MemoryError with the one-line message vdb_bcc prints
//   (errorMessage()), KeyboardInterrupt when interrupted.
#include <bccvdb/core/BccGrid.h>
#include <bccvdb/core/ErrorMessage.h>
#include <bccvdb/core/InterleavedLayout.h>
#include <bccvdb/core/Interrupt.h>
#include <bccvdb/core/MemoryBudget.h>
#include <bccvdb/core/Method.h>
#include <bccvdb/core/Synthetic.h>
#include <bccvdb/core/TreeMemory.h>
#include <bccvdb/core/Vocabulary.h>
#include <bccvdb/extract/Extract.h>
#include <bccvdb/extract/Sweep.h>
#include <bccvdb/io/MeshIO.h>
#include <bccvdb/io/VdbIO.h>
#include <bccvdb/io/VdbSlabReader.h>
#include <bccvdb/outofcore/MeshVdbFile.h>
#include <bccvdb/outofcore/ResampleVdbFile.h>
#include <bccvdb/resample/Resample.h>

#include "ToolArgs.h" // closestMatch: the tool's "did you mean"

#include <openvdb/openvdb.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <signal.h>

#include <array>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace py = pybind11;

namespace bccvdb {
namespace python {
namespace {

using Volume = BccFloatGrid;
using VolumePtr = std::shared_ptr<Volume>;
using GridPtr = openvdb::FloatGrid::Ptr;
using Triple = std::array<double, 3>;

openvdb::Vec3d vec(const Triple& t)
{
    return openvdb::Vec3d(t[0], t[1], t[2]);
}
py::tuple tuple(const openvdb::Vec3d& v)
{
    return py::make_tuple(v.x(), v.y(), v.z());
}
py::tuple tuple(const openvdb::Coord& c)
{
    return py::make_tuple(c.x(), c.y(), c.z());
}

py::error_already_set valueError(const std::string& msg)
{
    PyErr_SetString(PyExc_ValueError, msg.c_str());
    return py::error_already_set();
}

// ---------------------------------------------------------------------------------------------
// Names, from the library's own tables (Method.h, Resample.h, Extract.h)

/// @brief The value of @a all called @a text, or ValueError in the tool's words: "method=mmx is
/// not one of mt, mo, ...; did you mean 'mmo'?".
template <typename EnumT, typename NameFn>
EnumT parseChoice(
    const char* key, const std::string& text, const std::vector<EnumT>& all, NameFn&& name)
{
    EnumT out{};
    if (parseName(all, name, text, out)) return out;
    const std::vector<std::string> names = namesOf(all, name);
    std::string list;
    for (const std::string& n : names)
        list += (list.empty() ? "" : ", ") + n;
    const std::string guess = tool::closestMatch(text, names);
    throw valueError(std::string(key) + "=" + text + " is not one of " + list +
                     (guess.empty() ? "" : "; did you mean '" + guess + "'?"));
}

Method parseMethodName(const std::string& text)
{
    return parseChoice("method", text, allMethods(), methodName);
}
Boundary parseBoundaryName(const std::string& text)
{
    return parseChoice("boundary", text, allBoundaries(), boundaryName);
}
ResampleFilter parseFilterName(const std::string& text)
{
    return parseChoice("filter", text, allResampleFilters(), resampleFilterName);
}

// ---------------------------------------------------------------------------------------------
// Ctrl-C during a call that runs without the GIL
//
// Python only runs its SIGINT handler between bytecodes, which a long C++ call never reaches.
// While one runs on the main thread (the only one Python delivers signals to), a handler of our
// own sets a flag the interrupter reads and forwards the signal to Python's C-level handler,
// which records it as usual; when the call has stopped, PyErr_CheckSignals() runs the Python
// handler (KeyboardInterrupt by default).

std::atomic<bool> sInterruptRequested{false};
struct sigaction sPythonSigint;

void onSigint(int sig, siginfo_t* info, void* context)
{
    sInterruptRequested.store(true);
    if (sPythonSigint.sa_flags & SA_SIGINFO) {
        sPythonSigint.sa_sigaction(sig, info, context);
    } else if (sPythonSigint.sa_handler != SIG_DFL && sPythonSigint.sa_handler != SIG_IGN) {
        sPythonSigint.sa_handler(sig);
    }
}

struct SigintInterrupter : Interrupter {
    bool wasInterrupted(int = -1) override
    {
        return sInterruptRequested.load(std::memory_order_relaxed);
    }
};

/// @brief Runs @a f(interrupter) without the GIL, stoppable by Ctrl-C when called on the main
/// thread; raises the Python handler's exception (KeyboardInterrupt) when it was stopped.
class HeavyCall
{
public:
    HeavyCall()
    {
        // A signal that came before the call is Python's to handle now.
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        static const unsigned long mainThread = py::module_::import("threading")
                                                    .attr("main_thread")()
                                                    .attr("ident")
                                                    .cast<unsigned long>();
        if (PyThread_get_thread_ident() != mainThread) return;
        struct sigaction current;
        if (sigaction(SIGINT, nullptr, &current) != 0) return;
        // Ctrl-C set to kill the process, or ignored, stays so.
        if (!(current.sa_flags & SA_SIGINFO) &&
            (current.sa_handler == SIG_DFL || current.sa_handler == SIG_IGN)) {
            return;
        }
        sPythonSigint = current;
        sInterruptRequested.store(false);
        struct sigaction ours = {};
        ours.sa_sigaction = onSigint;
        ours.sa_flags = SA_SIGINFO | SA_RESTART;
        sigemptyset(&ours.sa_mask);
        mInstalled = sigaction(SIGINT, &ours, nullptr) == 0;
    }
    ~HeavyCall() { restore(); }
    HeavyCall(const HeavyCall&) = delete;
    HeavyCall& operator=(const HeavyCall&) = delete;

    Interrupter* interrupter() { return mInstalled ? &mInterrupter : nullptr; }

    template <typename F> auto run(F&& f) -> decltype(f(static_cast<Interrupter*>(nullptr)))
    {
        try {
            py::gil_scoped_release release;
            return f(interrupter());
        } catch (const InterruptedError& e) {
            restore();
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            PyErr_SetString(PyExc_KeyboardInterrupt, errorMessage(e).c_str());
            throw py::error_already_set();
        }
    }

private:
    void restore()
    {
        if (mInstalled) sigaction(SIGINT, &sPythonSigint, nullptr);
        mInstalled = false;
    }

    bool mInstalled = false;
    SigintInterrupter mInterrupter;
};

/// Run @a f without the GIL (see HeavyCall).
template <typename F> auto heavy(F&& f)
{
    return HeavyCall().run(std::forward<F>(f));
}

// ---------------------------------------------------------------------------------------------
// NumPy without copies

/// @brief An array over @a v's elements, owning them (moved, not copied): @a shape and byte
/// @a strides as NumPy takes them. Elem is the NumPy element type that T is made of.
template <typename Elem, typename T>
py::array_t<Elem> adopt(
    std::vector<T>&& v, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides)
{
    static_assert(sizeof(T) % sizeof(Elem) == 0, "T is a whole number of Elem");
    if (v.empty()) return py::array_t<Elem>(shape, strides); // nothing to own
    auto* owned = new std::vector<T>(std::move(v));
    py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
    return py::array_t<Elem>(shape, strides, reinterpret_cast<const Elem*>(owned->data()), owner);
}

/// A 1-D array owning @a v.
template <typename T> py::array_t<T> adopt1(std::vector<T>&& v)
{
    const py::ssize_t n = py::ssize_t(v.size());
    return adopt<T>(std::move(v), {n}, {py::ssize_t(sizeof(T))});
}

/// An N×3 array (C order) owning @a v's triples (Vec3s, Vec3I).
template <typename Elem, typename T> py::array_t<Elem> adoptTriples(std::vector<T>&& v)
{
    static_assert(sizeof(T) == 3 * sizeof(Elem), "a packed triple");
    const py::ssize_t n = py::ssize_t(v.size());
    return adopt<Elem>(std::move(v), {n, 3}, {py::ssize_t(sizeof(T)), py::ssize_t(sizeof(Elem))});
}

/// An nx×ny×nz float32 array a[x, y, z] (Fortran order) owning @a v (x fastest).
py::array_t<float> adoptDense(std::vector<float>&& v, const openvdb::Coord& dim)
{
    const py::ssize_t f = sizeof(float), nx = dim.x(), ny = dim.y();
    return adopt<float>(std::move(v), {nx, ny, py::ssize_t(dim.z())}, {f, f * nx, f * nx * ny});
}

/// What from_array() and friends take: float32, Fortran order (x fastest), converted by NumPy
/// only when it is not already so.
using DenseIn = py::array_t<float, py::array::f_style | py::array::forcecast>;

/// The dimensions of a 3-D array a[x, y, z], checked: ValueError names @a what and the shape.
openvdb::Coord denseDims(const DenseIn& a, const char* what)
{
    std::ostringstream shape;
    shape << "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i)
        shape << (i ? ", " : "") << a.shape(i);
    shape << (a.ndim() == 1 ? ",)" : ")");
    if (a.ndim() != 3) {
        throw valueError(std::string(what) +
                         " needs a 3-dimensional array a[x, y, z], not one of shape " +
                         shape.str());
    }
    for (int i = 0; i < 3; ++i) {
        if (a.shape(i) <= 0 || a.shape(i) > INT_MAX) {
            throw valueError(std::string(what) + ": an array of shape " + shape.str() +
                             " has no samples or more than 2^31 - 1 along an axis");
        }
    }
    return openvdb::Coord(int(a.shape(0)), int(a.shape(1)), int(a.shape(2)));
}

std::string dimsText(const openvdb::Coord& d)
{
    return std::to_string(d.x()) + "x" + std::to_string(d.y()) + "x" + std::to_string(d.z());
}

/// A dense copy of @a box of @a grid, checked against the memory bound first.
py::array_t<float> denseArray(
    const openvdb::FloatGrid& grid, const openvdb::CoordBBox& box, const std::string& what)
{
    if (box.empty()) throw valueError(what + ": there are no active samples to lay out");
    checkAllocation(saturatingMul(box.volume(), sizeof(float)),
        "a " + dimsText(box.dim()) + " array of " + what);
    std::vector<float> v = heavy([&](Interrupter*) { return gridToDense(grid, box); });
    return adoptDense(std::move(v), box.dim());
}

// ---------------------------------------------------------------------------------------------
// Results as Python objects

py::dict statsDict(const ExtractionStats& s, Method m, double iso, Boundary b, double seconds)
{
    py::dict d;
    d["method"] = methodName(m);
    d["isovalue"] = iso;
    d["boundary"] = boundaryName(b);
    d["triangles"] = s.triangles;
    d["points"] = s.points;
    d["cells_intersected"] = s.cellsIntersected;
    d["triangles_per_cell"] = s.trianglesPerCell();
    d["blocks_visited"] = s.blocksVisited;
    d["blocks_skipped"] = s.blocksSkipped;
    d["cell_passes"] = s.cellPasses;
    d["seconds"] = seconds;
    return d;
}

py::tuple meshTuple(ExtractionResult&& r, Method m, double iso, Boundary b, double seconds)
{
    py::dict stats = statsDict(r.stats, m, iso, b, seconds);
    return py::make_tuple(adoptTriples<float>(std::move(r.mesh.points)),
        adoptTriples<std::uint32_t>(std::move(r.mesh.triangles)), stats);
}

ExtractionOptions extractionOptions(const std::string& boundary, int threads)
{
    if (threads < 0) {
        throw valueError("threads=" + std::to_string(threads) +
                         " is not a thread count (0 for TBB's default, or a positive number)");
    }
    ExtractionOptions o;
    o.boundary = parseBoundaryName(boundary);
    o.threads = threads;
    return o;
}

double secondsSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

py::dict sweepDict(SweepCounts&& c)
{
    py::dict d;
    d["method"] = methodName(c.method);
    d["isovalues"] = adopt1(std::move(c.isovalues));
    d["triangles"] = adopt1(std::move(c.triangles));
    d["cells_intersected"] = adopt1(std::move(c.cellsIntersected));
    d["cells_visited"] = c.cellsVisited;
    d["blocks"] = c.blocks;
    d["blocks_visited"] = c.blocksVisited;
    return d;
}

ResampleOptions resampleOptions(const std::string& filter, double scale, double spacing)
{
    ResampleOptions o;
    o.filter = parseFilterName(filter);
    o.scale = scale;
    o.spacing = spacing;
    return o;
}

std::string reprVolume(const Volume& v)
{
    const InterleavedExtent e = interleavedExtent(v);
    std::ostringstream os;
    os << "<bccvdb.BccVolume '" << v.name() << "': " << e.nx << "x" << e.ny << "x" << e.nz
       << " (Eq. 7), " << v.activeSampleCount() << " active samples, spacing " << v.spacing()
       << ", origin " << v.origin() << ">";
    return os.str();
}

std::string reprGrid(const openvdb::FloatGrid& g)
{
    const openvdb::CoordBBox box = g.evalActiveVoxelBoundingBox();
    std::ostringstream os;
    os << "<bccvdb.Grid '" << g.getName()
       << "': " << (box.empty() ? std::string("empty") : dimsText(box.dim())) << ", "
       << g.activeVoxelCount() << " active voxels, voxel size " << g.voxelSize()[0] << ", origin "
       << g.transform().indexToWorld(openvdb::Vec3d(0.0)) << ">";
    return os.str();
}

/// The one line for an exception from the library, as the tool prints it, as a Python error:
/// memory refusals MemoryError, file errors OSError, bad values ValueError.
void translate(std::exception_ptr p)
{
    try {
        if (p) std::rethrow_exception(p);
    } catch (const NotEnoughMemoryError& e) {
        PyErr_SetString(PyExc_MemoryError, errorMessage(e).c_str());
    } catch (const InterruptedError& e) {
        PyErr_SetString(PyExc_KeyboardInterrupt, errorMessage(e).c_str());
    } catch (const openvdb::IoError& e) {
        PyErr_SetString(PyExc_OSError, errorMessage(e).c_str());
    } catch (const openvdb::ValueError& e) {
        PyErr_SetString(PyExc_ValueError, errorMessage(e).c_str());
    } catch (const openvdb::TypeError& e) {
        PyErr_SetString(PyExc_TypeError, errorMessage(e).c_str());
    } catch (const openvdb::IndexError& e) {
        PyErr_SetString(PyExc_IndexError, errorMessage(e).c_str());
    } catch (const openvdb::Exception& e) {
        PyErr_SetString(PyExc_RuntimeError, errorMessage(e).c_str());
    } catch (const std::bad_alloc& e) {
        PyErr_SetString(PyExc_MemoryError, errorMessage(e).c_str());
    }
}

} // namespace
} // namespace python
} // namespace bccvdb

// ---------------------------------------------------------------------------------------------
// The module

PYBIND11_MODULE(bccvdb, m)
{
    using namespace bccvdb;
    using namespace bccvdb::python;
    m.doc() =
        R"doc(Isosurfaces on body-centred cubic (BCC) lattices stored as pairs of OpenVDB grids.

A BccVolume is two sparse OpenVDB grids, the primary samples at origin + T*(i,j,k) and the
secondary samples at origin + T*(i+1/2,j+1/2,k+1/2); a Grid is an ordinary Cartesian float grid.
Both read from and write to .vdb files (read, write) and NumPy arrays (from_array, from_arrays,
from_interleaved, Grid.array, BccVolume.primary_array, ...). to_bcc and to_cartesian resample
between the lattices; mesh and marching_cubes extract isosurfaces as NumPy arrays; sweep counts
cells and triangles at many isovalues in one pass.

Arrays are indexed a[x, y, z], as pyopenvdb's copyToArray and copyFromArray index theirs.

pyopenvdb (Debian's python3-openvdb) and bccvdb do not share C++ objects. Hand data across
through a .vdb file (pyopenvdb.write(path, grids) then bccvdb.read(path), or the other way) or
through an array (grid.copyToArray(a) then bccvdb.from_array(a, spacing, origin); Grid.array()
then pyopenvdb's copyFromArray, which reads the memory as C order: pass it
numpy.ascontiguousarray(a)).

Heavy calls release the GIL and stop on Ctrl-C (KeyboardInterrupt). Errors raise ValueError
(bad input), OSError (files) or MemoryError (a step refused before it allocates: see
set_max_memory), with the one-line message the vdb_bcc tool prints.)doc";

    openvdb::initialize();
    // Arrays need NumPy: fail at import, in one line, rather than at the first array.
    try {
        py::module_::import("numpy");
    } catch (py::error_already_set&) {
        throw py::import_error("bccvdb needs NumPy (Debian's python3-numpy)");
    }
    py::register_exception_translator(&translate);

    // --- classes --------------------------------------------------------------------------

    // module_local: another module that binds OpenVDB's grid types (a pybind11 pyopenvdb) keeps
    // its own Python classes for them.
    py::class_<openvdb::FloatGrid, GridPtr> grid(m, "Grid", py::module_local(),
        R"doc(A Cartesian grid of float samples (an openvdb::FloatGrid).

Voxel (i,j,k) lies at origin + spacing*(i,j,k) for the usual uniform transform. Grids come from
read(), from_array(), to_cartesian(), marschner_lobb(lattice="cartesian") and
level_set_sphere(lattice="cartesian"); double and integer grids in files are read as float.)doc");
    grid.def_property(
            "name", [](const openvdb::FloatGrid& g) { return g.getName(); },
            [](openvdb::FloatGrid& g, const std::string& n) { g.setName(n); },
            "The grid's name, as written to .vdb files.")
        .def_property_readonly(
            "spacing",
            [](const openvdb::FloatGrid& g) {
                const openvdb::Vec3d h = g.voxelSize();
                if (h.x() != h.y() || h.x() != h.z()) {
                    std::ostringstream os;
                    os << "grid '" << g.getName() << "' has voxels of size " << h
                       << ", not cubes (see voxel_size)";
                    throw valueError(os.str());
                }
                return h.x();
            },
            "Voxel size h in world units (cubic voxels; ValueError otherwise, see voxel_size).")
        .def_property_readonly(
            "voxel_size", [](const openvdb::FloatGrid& g) { return tuple(g.voxelSize()); },
            "Voxel size along x, y and z in world units, as a tuple.")
        .def_property_readonly(
            "origin",
            [](const openvdb::FloatGrid& g) {
                return tuple(g.transform().indexToWorld(openvdb::Vec3d(0.0)));
            },
            "World position of voxel (0, 0, 0), as a tuple.")
        .def_property_readonly(
            "background", [](const openvdb::FloatGrid& g) { return g.background(); },
            "The value of every voxel not stored in the tree.")
        .def_property_readonly(
            "grid_class",
            [](const openvdb::FloatGrid& g) {
                return openvdb::GridBase::gridClassToString(g.getGridClass());
            },
            "OpenVDB's grid class: 'level set', 'fog volume', 'staggered' or 'unknown'.")
        .def_property_readonly(
            "active_voxel_count", [](const openvdb::FloatGrid& g) { return g.activeVoxelCount(); },
            "Number of active voxels.")
        .def_property_readonly(
            "index_box",
            [](const openvdb::FloatGrid& g) -> py::object {
                const openvdb::CoordBBox box = g.evalActiveVoxelBoundingBox();
                if (box.empty()) return py::none();
                return py::make_tuple(tuple(box.min()), tuple(box.max()));
            },
            "Index box of the active voxels, ((imin, jmin, kmin), (imax, jmax, kmax)) inclusive, "
            "or None when no voxel is active.")
        .def(
            "array",
            [](const openvdb::FloatGrid& g, std::optional<std::array<int, 3>> start,
                std::optional<std::array<int, 3>> shape) {
                openvdb::CoordBBox box = g.evalActiveVoxelBoundingBox();
                if (start || shape) {
                    const openvdb::Coord lo =
                        start ? openvdb::Coord((*start)[0], (*start)[1], (*start)[2]) : box.min();
                    if (!shape) throw valueError("Grid.array: give shape= with start=");
                    const openvdb::Coord n((*shape)[0], (*shape)[1], (*shape)[2]);
                    if (n.x() <= 0 || n.y() <= 0 || n.z() <= 0) {
                        throw valueError(
                            "Grid.array: shape=" + dimsText(n) + " is not a positive size");
                    }
                    box = openvdb::CoordBBox(lo, lo + n - openvdb::Coord(1));
                }
                return denseArray(g, box, "grid '" + g.getName() + "'");
            },
            py::arg("start") = py::none(), py::arg("shape") = py::none(),
            R"doc(The voxels as a float32 array a[x, y, z] (Fortran order, a copy; for pyopenvdb's copyFromArray, which takes C order, numpy.ascontiguousarray(a)).

By default the active voxels' index box (index_box): a[0, 0, 0] is voxel index_box[0], at world
position origin + spacing*index_box[0]. start=(i, j, k) and shape=(nx, ny, nz) pick another box.
Voxels that are not active read the value the tree holds there (the background, mostly).)doc")
        .def(
            "copy", [](const openvdb::FloatGrid& g) { return GridPtr(g.deepCopy()); },
            "A deep copy: changing it never changes this grid.")
        .def("__repr__", [](const openvdb::FloatGrid& g) { return reprGrid(g); });

    py::class_<Volume, VolumePtr> volume(m, "BccVolume", py::module_local(),
        R"doc(A volume sampled on the body-centred cubic lattice (a bccvdb::BccFloatGrid).

Two sparse grids of float samples: primary (i,j,k) at origin + T*(i,j,k) and secondary (i,j,k) at
origin + T*(i+1/2, j+1/2, k+1/2), T being the spacing. In .vdb files they are NAME.primary and
NAME.secondary. As arrays (the paper's Eq. 7): interleaved_array() holds the primary samples in
its even z planes and the secondary ones in its odd z planes; primary_array() and
secondary_array() are those planes alone.)doc");
    volume
        .def(py::init([](double spacing, const Triple& origin, float background,
                          const std::string& name) {
            auto v = std::make_shared<Volume>(spacing, vec(origin), background);
            v->setName(name);
            return v;
        }),
            py::arg("spacing") = 1.0, py::arg("origin") = Triple{0, 0, 0},
            py::arg("background") = 0.0f, py::arg("name") = "bcc",
            "An empty volume (no samples stored) with lattice spacing T, the world position of "
            "primary sample (0, 0, 0) and the value of every sample not stored.")
        .def_property(
            "name", [](const Volume& v) { return v.name(); },
            [](Volume& v, const std::string& n) { v.setName(n); },
            "The volume's name: its grids are NAME.primary and NAME.secondary in .vdb files.")
        .def_property_readonly("spacing", &Volume::spacing, "Lattice spacing T in world units.")
        .def_property_readonly(
            "origin", [](const Volume& v) { return tuple(v.origin()); },
            "World position of primary sample (0, 0, 0), as a tuple.")
        .def_property_readonly("background", &Volume::background,
            "The value of every sample not stored (the primary grid's background).")
        .def_property_readonly(
            "active_sample_count", [](const Volume& v) { return v.activeSampleCount(); },
            "Number of active samples on both lattices.")
        .def_property_readonly(
            "index_start", [](const Volume& v) { return tuple(interleavedExtent(v).start); },
            "Index of element [0, 0, 0] of the arrays below: primary (i, j, k) for the even "
            "planes, "
            "secondary (i, j, k) for the odd ones. (0, 0, 0) for an empty volume.")
        .def_property_readonly(
            "shape",
            [](const Volume& v) {
                const InterleavedExtent e = interleavedExtent(v);
                return py::make_tuple(e.nx, e.ny, e.nz);
            },
            "Shape (nx, ny, nz) of interleaved_array(): the smallest Eq. 7 array holding every "
            "active sample; nz counts both lattices' planes.")
        .def(
            "value_range",
            [](const Volume& v) {
                const auto r = heavy([&](Interrupter*) { return v.valueRange(); });
                return py::make_tuple(r.first, r.second);
            },
            "(min, max) over the active samples of both lattices; (0, 0) when none is active.")
        .def(
            "interleaved_array",
            [](const Volume& v) {
                const InterleavedExtent e = interleavedExtent(v);
                if (e.empty())
                    throw valueError("volume '" + v.name() + "' has no active samples to lay out");
                checkAllocation(saturatingMul(e.size(), sizeof(float)),
                    "a " + dimsText(openvdb::Coord(e.nx, e.ny, e.nz)) + " array of volume '" +
                        v.name() + "'");
                std::vector<float> a = heavy([&](Interrupter*) { return bccToInterleaved(v, e); });
                return adoptDense(std::move(a), openvdb::Coord(e.nx, e.ny, e.nz));
            },
            R"doc(Both lattices in one float32 array a[x, y, z] (the paper's Eq. 7, Fortran order, a copy).

Even planes z = 2k hold primary samples index_start + (x, y, k), odd planes z = 2k+1 secondary
samples index_start + (x, y, k). Element [x, y, z] lies at origin + T*(s + (x, y, z/2)) for even z
and origin + T*(s + (x+1/2, y+1/2, (z-1)/2 + 1/2)) for odd z, s = index_start. Samples that are
not active read the value the trees hold there. from_interleaved() makes the volume back.)doc")
        .def(
            "primary_array",
            [](const Volume& v) {
                return denseArray(v.primary(), interleavedExtent(v).indexBox(Lattice::Primary),
                    "the primary samples of '" + v.name() + "'");
            },
            "The primary samples as a float32 array a[x, y, k] (Fortran order, a copy): the even "
            "planes of interleaved_array(), a[x, y, k] being primary sample index_start + (x, y, "
            "k).")
        .def(
            "secondary_array",
            [](const Volume& v) {
                return denseArray(v.secondary(), interleavedExtent(v).indexBox(Lattice::Secondary),
                    "the secondary samples of '" + v.name() + "'");
            },
            "The secondary samples as a float32 array a[x, y, k] (Fortran order, a copy): the odd "
            "planes of interleaved_array(), a[x, y, k] being secondary sample index_start + (x, y, "
            "k).")
        .def(
            "copy", [](const Volume& v) { return std::make_shared<Volume>(v); },
            "A deep copy: changing it never changes this volume.")
        .def("__repr__", [](const Volume& v) { return reprVolume(v); });

    // --- names ----------------------------------------------------------------------------

    m.def(
        "methods", [] { return namesOf(allMethods(), methodName); },
        "The method names mesh() and sweep() take: 'mt', 'mo', 'mo3b', 'moavg', 'mmo', 'mmh' on "
        "BCC volumes, 'mc' (Marching Cubes) on Cartesian grids.");
    m.def(
        "filters", [] { return namesOf(allResampleFilters(), resampleFilterName); },
        "The resampling filter names to_bcc() and to_cartesian() take.");
    m.def(
        "boundaries", [] { return namesOf(allBoundaries(), boundaryName); },
        "The boundary rules mesh(), marching_cubes() and sweep() take: 'active' (a cell is meshed "
        "when one vertex is active), 'allactive' (all of them), 'primary' (all its primary "
        "vertices).");

    // --- files ----------------------------------------------------------------------------

    m.def(
        "read",
        [](const std::string& path) {
            // As vdb_bcc -read says it, before OpenVDB's longer message.
            if (!std::filesystem::exists(path))
                throw openvdb::IoError("cannot read " + path + ": no such file");
            VdbContents c = heavy([&](Interrupter*) { return readVdb(path); });
            py::list out;
            for (Volume& v : c.bcc)
                out.append(std::make_shared<Volume>(std::move(v)));
            for (const openvdb::GridBase::Ptr& g : c.cartesian) {
                // What bccvdb works on: scalar grids, as float. Vector, bool and point grids are
                // left out (pyopenvdb reads them).
                if (!g->isType<openvdb::FloatGrid>() && !g->isType<openvdb::DoubleGrid>() &&
                    !g->isType<openvdb::Int32Grid>() && !g->isType<openvdb::Int64Grid>()) {
                    continue;
                }
                out.append(toFloatGrid(g));
            }
            return out;
        },
        py::arg("path"),
        R"doc(Read a .vdb file: a list of its BCC volumes (BccVolume), then its scalar Cartesian grids (Grid).

A pair of grids is one BCC volume when they carry bccvdb's bcc_lattice metadata or are named
NAME.primary and NAME.secondary (as pyopenvdb writes them) with transforms half a voxel apart.
Double and integer samples are read as float; vector, bool and point grids are left out.
Raises OSError for a file that is missing, unreadable or not a .vdb file, ValueError for a
broken BCC pair.)doc");

    m.def(
        "write",
        [](const std::string& path, py::object items) {
            std::vector<py::object> list;
            if (py::isinstance<Volume>(items) || py::isinstance<openvdb::FloatGrid>(items)) {
                list.push_back(items);
            } else {
                for (py::handle h : items)
                    list.push_back(py::reinterpret_borrow<py::object>(h));
            }
            VdbOutput out;
            std::vector<VolumePtr> keep;
            for (const py::object& o : list) {
                if (py::isinstance<Volume>(o)) {
                    keep.push_back(o.cast<VolumePtr>());
                    out.bcc.push_back(keep.back().get());
                } else if (py::isinstance<openvdb::FloatGrid>(o)) {
                    out.cartesian.push_back(o.cast<GridPtr>());
                } else {
                    throw py::type_error(
                        "write() takes BccVolume and Grid objects, not " +
                        std::string(py::str(py::type::handle_of(o).attr("__name__"))));
                }
            }
            heavy([&](Interrupter* i) {
                writeVdb(path, out, {}, i);
                return 0;
            });
        },
        py::arg("path"), py::arg("items"),
        R"doc(Write BCC volumes and grids (one, or a list) to a .vdb file, atomically.

Each BccVolume becomes grids NAME.primary and NAME.secondary tagged as a BCC pair; grids are
written as they are. The old file stays as it was if anything fails. Raises ValueError for two
volumes of one name or a grid named like half of a BCC pair, OSError when writing fails.)doc");

    m.def(
        "write_mesh",
        [](const std::string& path,
            py::array_t<float, py::array::c_style | py::array::forcecast> points,
            py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> triangles,
            std::optional<py::array_t<float, py::array::c_style | py::array::forcecast>> normals) {
            auto isTriples = [](const py::array& a) { return a.ndim() == 2 && a.shape(1) == 3; };
            if (!isTriples(points)) throw valueError("write_mesh: points must be an N x 3 array");
            if (!isTriples(triangles))
                throw valueError("write_mesh: triangles must be an M x 3 array");
            if (normals && !isTriples(*normals))
                throw valueError("write_mesh: normals must be an N x 3 array");
            PolygonMesh mesh;
            mesh.points.resize(size_t(points.shape(0)));
            std::memcpy(static_cast<void*>(mesh.points.data()), points.data(),
                mesh.points.size() * sizeof(openvdb::Vec3s));
            const std::int64_t* t = triangles.data();
            mesh.triangles.resize(size_t(triangles.shape(0)));
            for (size_t i = 0; i < mesh.triangles.size(); ++i) {
                for (int c = 0; c < 3; ++c) {
                    const std::int64_t v = t[3 * i + c];
                    if (v < 0 || v > std::int64_t(UINT32_MAX)) {
                        throw valueError("write_mesh: triangle " + std::to_string(i) +
                                         " refers to point " + std::to_string(v) +
                                         ", which is not an index");
                    }
                    mesh.triangles[i][c] = std::uint32_t(v);
                }
            }
            std::vector<openvdb::Vec3s> n;
            if (normals) {
                n.resize(size_t(normals->shape(0)));
                std::memcpy(static_cast<void*>(n.data()), normals->data(),
                    n.size() * sizeof(openvdb::Vec3s));
            }
            heavy([&](Interrupter* i) {
                writeMesh(path, mesh, n, {}, i);
                return 0;
            });
        },
        py::arg("path"), py::arg("points"), py::arg("triangles"), py::arg("normals") = py::none(),
        R"doc(Write a triangle mesh to a PLY (binary), OBJ or STL file, chosen by the extension; atomically.

points: N x 3 world positions; triangles: M x 3 point indices in mesh()'s winding (the files get
the usual counter-clockwise-outward one); normals: optional N x 3 per-point normals (PLY, OBJ).)doc");

    m.def(
        "mesh_file",
        [](const std::string& vdbPath, const std::string& plyPath, double iso, const std::string& method,
            const std::string& volume, const std::string& boundary, int threads, double snap, bool normals,
            int slab) {
            if (!std::filesystem::exists(vdbPath))
                throw openvdb::IoError("cannot read " + vdbPath + ": no such file");
            const Method me = parseMethodName(method);
            OutOfCoreOptions o;
            o.extraction = extractionOptions(boundary, threads);
            o.extraction.snap = snap;
            o.extraction.gradientNormals = normals;
            o.slabWidth = slab;
            const auto t0 = std::chrono::steady_clock::now();
            const OutOfCoreResult r = heavy([&](Interrupter* i) {
                o.extraction.interrupter = i;
                const VdbSlabReader file(vdbPath);
                return meshVdbFileToPly(file, file.volume(volume), iso, me, plyPath, o);
            });
            py::dict d = statsDict(r.stats, me, iso, o.extraction.boundary,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            d["slabs"] = r.slabs;
            d["slab_width"] = r.slabWidth;
            d["reads"] = r.reads;
            d["most_slabs_held"] = r.mostSlabsHeld;
            d["most_held_bytes"] = r.mostHeldBytes;
            d["largest_read_bytes"] = r.mostSlabBytes;
            return d;
        },
        py::arg("vdb_path"), py::arg("ply_path"), py::arg("iso"), py::arg("method") = "mmh",
        py::arg("volume") = "", py::arg("boundary") = "active", py::arg("threads") = 0, py::arg("snap") = 0.0,
        py::arg("normals") = true, py::arg("slab") = 0,
        R"doc(Mesh a BCC volume of a .vdb file into a PLY file slab by slab, for volumes larger than memory.

Returns the statistics dict of mesh(), and 'slabs', 'slab_width', 'reads', 'most_slabs_held',
'most_held_bytes' and 'largest_read_bytes'. The file is checked once and read a slab of anchors
along x at a time (OpenVDB's clipped read); the PLY file is the one write_mesh() writes for
mesh() of the whole volume, byte for byte (with normals=True, the volume's gradient normals, as
vdb_bcc -mesh writes them). volume: the BCC volume's name (empty: the file's only one); slab:
anchors per slab (0: chosen from the memory bound, set_max_memory()). Snapping holds every slab
until the end (exact, not out of core). Nothing is under ply_path until it is all written.
Raises OSError for a missing or damaged file, MemoryError when a slab does not fit, ValueError
as mesh() does.)doc");

    m.def(
        "read_mesh",
        [](const std::string& path) {
            std::vector<openvdb::Vec3s> normals;
            PolygonMesh mesh = heavy([&](Interrupter*) { return readMesh(path, &normals); });
            // Quads (never bccvdb's own) as two triangles each, so that the result is triangles.
            for (const openvdb::Vec4I& q : mesh.quads) {
                mesh.triangles.emplace_back(q[0], q[1], q[2]);
                mesh.triangles.emplace_back(q[0], q[2], q[3]);
            }
            py::object n = normals.empty() ? py::object(py::none())
                                           : py::object(adoptTriples<float>(std::move(normals)));
            return py::make_tuple(adoptTriples<float>(std::move(mesh.points)),
                adoptTriples<std::uint32_t>(std::move(mesh.triangles)), n);
        },
        py::arg("path"),
        "Read a PLY or OBJ mesh: (points float32 N x 3, triangles uint32 M x 3, normals float32 "
        "N x 3 or None), faces in mesh()'s winding (write_mesh's files read back as written). "
        "Raises OSError for a file that is missing or malformed.");

    // --- arrays ---------------------------------------------------------------------------

    m.def(
        "from_array",
        [](DenseIn a, double spacing, const Triple& origin, float background,
            const std::string& name) {
            const openvdb::Coord d = denseDims(a, "from_array");
            checkAllocation(estimateDenseFloatGridBytes(
                                openvdb::CoordBBox(openvdb::Coord(0), d - openvdb::Coord(1))),
                "a grid from a " + dimsText(d) + " array");
            GridPtr g = heavy([&](Interrupter*) {
                return denseToGrid(a.data(), d.x(), d.y(), d.z(), spacing, vec(origin), background);
            });
            g->setName(name);
            return g;
        },
        py::arg("array"), py::arg("spacing") = 1.0, py::arg("origin") = Triple{0, 0, 0},
        py::arg("background") = 0.0f, py::arg("name") = "",
        R"doc(A Cartesian Grid from a 3-D array a[x, y, z]: element [i, j, k] becomes active voxel (i, j, k), at world position origin + spacing*(i, j, k).

Any numeric array is taken (converted to float32 once, unless it is float32 in Fortran order).
An array that pyopenvdb's grid.copyToArray(a, ijk=start) filled goes in with
origin = the world position of voxel start.)doc");

    m.def(
        "from_interleaved",
        [](DenseIn a, double spacing, const Triple& origin, float background,
            const std::string& name) {
            const openvdb::Coord d = denseDims(a, "from_interleaved");
            InterleavedExtent e;
            e.nx = d.x();
            e.ny = d.y();
            e.nz = d.z();
            checkAllocation(estimateDenseFloatGridBytes(e.indexBox(Lattice::Primary)) +
                                estimateDenseFloatGridBytes(e.indexBox(Lattice::Secondary)),
                "a BCC volume from a " + dimsText(d) + " interleaved array");
            auto v = heavy([&](Interrupter*) {
                return std::make_shared<Volume>(interleavedToBcc(
                    a.data(), d.x(), d.y(), d.z(), spacing, vec(origin), background));
            });
            v->setName(name);
            return v;
        },
        py::arg("array"), py::arg("spacing") = 1.0, py::arg("origin") = Triple{0, 0, 0},
        py::arg("background") = 0.0f, py::arg("name") = "bcc",
        R"doc(A BccVolume from one array a[x, y, z] in the paper's Eq. 7 layout: even planes z = 2k are primary samples (x, y, k), odd planes z = 2k+1 secondary samples (x, y, k).

Element [x, y, z] lies at origin + T*(x + (z mod 2)/2, y + (z mod 2)/2, z/2), T = spacing: planes
are T/2 apart. An odd number of planes is fine (the last is then primary). Every sample is active.)doc");

    m.def(
        "from_arrays",
        [](DenseIn p, DenseIn s, double spacing, const Triple& origin, float background,
            const std::string& name) {
            const openvdb::Coord dp = denseDims(p, "from_arrays (primary)");
            const openvdb::Coord ds = denseDims(s, "from_arrays (secondary)");
            // The shapes of an Eq. 7 volume, so that the arrays come back as they went in.
            if (dp.x() != ds.x() || dp.y() != ds.y() ||
                (ds.z() != dp.z() && ds.z() != dp.z() - 1)) {
                throw valueError("from_arrays: primary " + dimsText(dp) + " and secondary " +
                                 dimsText(ds) +
                                 " samples are not one BCC volume (same x and y sizes, and as many "
                                 "secondary planes as primary ones or one fewer)");
            }
            checkAllocation(estimateDenseFloatGridBytes(
                                openvdb::CoordBBox(openvdb::Coord(0), dp - openvdb::Coord(1))) +
                                estimateDenseFloatGridBytes(
                                    openvdb::CoordBBox(openvdb::Coord(0), ds - openvdb::Coord(1))),
                "a BCC volume from " + dimsText(dp) + " and " + dimsText(ds) + " arrays");
            auto v = heavy([&](Interrupter*) {
                const openvdb::Vec3d o = vec(origin);
                GridPtr primary =
                    denseToGrid(p.data(), dp.x(), dp.y(), dp.z(), spacing, o, background);
                GridPtr secondary = denseToGrid(s.data(), ds.x(), ds.y(), ds.z(), spacing,
                    o + openvdb::Vec3d(0.5 * spacing), background);
                return std::make_shared<Volume>(primary, secondary);
            });
            v->setName(name);
            return v;
        },
        py::arg("primary"), py::arg("secondary"), py::arg("spacing") = 1.0,
        py::arg("origin") = Triple{0, 0, 0}, py::arg("background") = 0.0f, py::arg("name") = "bcc",
        R"doc(A BccVolume from two arrays: primary[i, j, k] at origin + T*(i, j, k) and secondary[i, j, k] at origin + T*(i+1/2, j+1/2, k+1/2), T = spacing.

Both have the same x and y sizes; secondary has as many z planes as primary or one fewer (the
shapes of an Eq. 7 volume), so that primary_array() and secondary_array() give them back.)doc");

    // --- resampling -----------------------------------------------------------------------

    m.def(
        "to_bcc",
        [](const GridPtr& g, const std::string& filter, double scale, double spacing) {
            ResampleOptions o = resampleOptions(filter, scale, spacing);
            return heavy([&](Interrupter* i) {
                o.interrupter = i;
                return std::make_shared<Volume>(resampleToBcc(*g, o));
            });
        },
        py::arg("grid"), py::arg("filter") = "kaiser", py::arg("scale") = kOptimalBccScale,
        py::arg("spacing") = 0.0,
        R"doc(Resample a Cartesian Grid onto the BCC lattice: a BccVolume named as the grid.

filter: one of filters() ('kaiser', the paper's width-three Kaiser-windowed sinc, by default).
scale: T/h, the BCC spacing over the voxel size (sqrt(2), the paper's density with 29% fewer
samples; 1 for twice the samples), within [1/8, 8]; spacing > 0 gives T in world units instead.
Primary sample (0, 0, 0) lies at voxel (0, 0, 0); a dense X x Y x Z grid gives
floor(X/s) x floor(Y/s) x floor(2Z/s) in the Eq. 7 layout (64^3 -> 45 x 45 x 90). Integer-valued
input gives integer output (rounded and clamped).)doc");

    m.def(
        "to_bcc_file",
        [](const std::string& vdbPath, const std::string& outPath, const std::string& grid, const std::string& filter,
            double scale, double spacing, int readWidth) {
            if (!std::filesystem::exists(vdbPath))
                throw openvdb::IoError("cannot read " + vdbPath + ": no such file");
            OutOfCoreResampleOptions o;
            o.resample = resampleOptions(filter, scale, spacing);
            o.readWidth = readWidth;
            const OutOfCoreResampleResult r = heavy([&](Interrupter* i) {
                o.resample.interrupter = i;
                const VdbSlabReader file(vdbPath);
                return resampleVdbFileToBcc(file, file.cartesian(grid), outPath, o);
            });
            py::dict d;
            d["spacing"] = r.spacing;
            d["leaves"] = py::make_tuple(r.leaves[0], r.leaves[1]);
            d["samples"] = py::make_tuple(r.samples[0], r.samples[1]);
            d["reads"] = r.reads;
            d["read_width"] = r.readWidth;
            d["largest_read_bytes"] = r.mostReadBytes;
            d["topology_bytes"] = r.topologyBytes;
            d["seconds"] = r.summarySeconds + r.resampleSeconds + r.writeSeconds;
            return d;
        },
        py::arg("vdb_path"), py::arg("out_path"), py::arg("grid") = "", py::arg("filter") = "kaiser",
        py::arg("scale") = kOptimalBccScale, py::arg("spacing") = 0.0, py::arg("read_width") = 0,
        R"doc(Resample a Cartesian grid of a .vdb file to a BCC .vdb file slab by slab, for grids larger than memory.

The file written is the one write() writes for to_bcc() of the whole grid (the same grids,
metadata, topology and values); memory is the trees' topology, one read and a batch of leaves.
grid: the grid's name (empty: the file's only Cartesian grid); filter, scale, spacing as to_bcc();
read_width: input indices per read along x (a multiple of 128, at least 256; 0: chosen from the
memory bound, set_max_memory()). Returns a dict: 'spacing', 'leaves' and 'samples' (primary,
secondary), 'reads', 'read_width', 'largest_read_bytes', 'topology_bytes', 'seconds'. Nothing is
under out_path until it is all written. Raises OSError for a missing or damaged file or a failed
write, MemoryError when a read does not fit, ValueError for a grid it cannot resample.)doc");

    m.def(
        "to_cartesian",
        [](const VolumePtr& v, const std::string& filter, double scale, double spacing) {
            ResampleOptions o = resampleOptions(filter, scale, spacing);
            return heavy([&](Interrupter* i) {
                o.interrupter = i;
                return resampleToCartesian(*v, o);
            });
        },
        py::arg("volume"), py::arg("filter") = "kaiser", py::arg("scale") = kOptimalBccScale,
        py::arg("spacing") = 0.0,
        "Resample a BccVolume onto a Cartesian Grid with voxel size h = T/scale (or spacing, in "
        "world units, when > 0), voxel (0, 0, 0) at primary sample (0, 0, 0); filter as to_bcc().");

    // --- isosurfaces ----------------------------------------------------------------------

    const char* meshDoc = R"doc(Extract the isosurface at iso: (points, triangles, stats).

points: float32 N x 3 world positions, one per intersected lattice edge (welded);
triangles: uint32 M x 3 indices into points, wound as OpenVDB's volumeToMesh (the right-handed
normal points to smaller values); stats: a dict of counts (triangles, points, cells_intersected,
triangles_per_cell, blocks_visited, ...) and the seconds the extraction took.
A BccVolume is meshed with method one of methods() but 'mc' ('mmh', Modified Marching
Hexahedra, by default); a Grid with 'mc' (Marching Cubes, as marching_cubes()).
A sample is below the surface when value < iso. boundary: one of boundaries() ('active': a cell
is meshed when one vertex is active, the others reading the tree's value there). threads: worker
threads, 0 for TBB's default; the output is the same for any count. snap: a fraction in [0, 0.5);
a crossing closer than snap x (its edge's length) to a sample moves onto it and the triangles that
collapse go, as isosurface stuffing snaps (fewer thin triangles; 0, the default, snaps nothing).)doc";
    m.def(
        "mesh",
        [](const VolumePtr& v, double iso, const std::string& method, const std::string& boundary,
            int threads, double snap) {
            const Method me = parseMethodName(method);
            if (!isBccMethod(me)) {
                throw valueError("method=" + method + " meshes a Cartesian grid, but '" +
                                 v->name() +
                                 "' is a BCC volume (use a BCC method, or to_cartesian() first)");
            }
            ExtractionOptions o = extractionOptions(boundary, threads);
            o.snap = snap;
            double seconds = 0.0;
            ExtractionResult r = heavy([&](Interrupter* i) {
                o.interrupter = i;
                const auto t0 = std::chrono::steady_clock::now();
                ExtractionResult out = extractIsosurface(*v, iso, me, o);
                seconds = secondsSince(t0);
                return out;
            });
            return meshTuple(std::move(r), me, iso, o.boundary, seconds);
        },
        py::arg("volume"), py::arg("iso"), py::arg("method") = "mmh",
        py::arg("boundary") = "active", py::arg("threads") = 0, py::arg("snap") = 0.0, meshDoc);

    auto cubes = [](const GridPtr& g, double iso, const std::string& method,
                     const std::string& boundary, int threads, double snap) {
        const Method me = parseMethodName(method);
        if (isBccMethod(me)) {
            throw valueError("method=" + method + " meshes a BCC volume, but '" + g->getName() +
                             "' is a Cartesian grid (use method=mc, or to_bcc() first)");
        }
        ExtractionOptions o = extractionOptions(boundary, threads);
        o.snap = snap;
        double seconds = 0.0;
        ExtractionResult r = heavy([&](Interrupter* i) {
            o.interrupter = i;
            const auto t0 = std::chrono::steady_clock::now();
            ExtractionResult out = marchingCubes(*g, iso, o);
            seconds = secondsSince(t0);
            return out;
        });
        return meshTuple(std::move(r), me, iso, o.boundary, seconds);
    };
    m.def("mesh", cubes, py::arg("grid"), py::arg("iso"), py::arg("method") = "mc",
        py::arg("boundary") = "active", py::arg("threads") = 0, py::arg("snap") = 0.0, meshDoc);
    m.def(
        "marching_cubes",
        [cubes](const GridPtr& g, double iso, const std::string& boundary, int threads, double snap) {
            return cubes(g, iso, "mc", boundary, threads, snap);
        },
        py::arg("grid"), py::arg("iso"), py::arg("boundary") = "active", py::arg("threads") = 0,
        py::arg("snap") = 0.0,
        R"doc(Marching Cubes on a Cartesian Grid: (points, triangles, stats), as mesh().

Crack-free table (a face's above-diagonal corners are never connected), welded points, the same
conventions as mesh(): value < iso is below, boundary, threads and snap as there.)doc");

    const char* sweepDoc =
        R"doc(Cell and triangle counts of a method at many isovalues, in one pass over the cells.

Returns a dict: 'isovalues' (float64), 'triangles' and 'cells_intersected' (uint64 arrays, entry
k for isovalues[k], equal to what mesh() would report), 'cells_visited', 'blocks',
'blocks_visited' and 'method'. isovalues: strictly increasing and finite (byte_isovalues() gives
the paper's 0.5 ... 254.5). A BccVolume takes a BCC method ('mmh' by default), a Grid 'mc'.
boundary and threads as for mesh().)doc";
    m.def(
        "sweep",
        [](const VolumePtr& v, std::vector<double> isovalues, const std::string& method,
            const std::string& boundary, int threads) {
            const Method me = parseMethodName(method);
            ExtractionOptions o = extractionOptions(boundary, threads);
            SweepCounts c = heavy([&](Interrupter* i) {
                o.interrupter = i;
                return sweepIsovalues(*v, me, isovalues, o);
            });
            return sweepDict(std::move(c));
        },
        py::arg("volume"), py::arg("isovalues"), py::arg("method") = "mmh",
        py::arg("boundary") = "active", py::arg("threads") = 0, sweepDoc);
    m.def(
        "sweep",
        [](const GridPtr& g, std::vector<double> isovalues, const std::string& method,
            const std::string& boundary, int threads) {
            if (parseMethodName(method) != Method::MC) {
                throw valueError("method=" + method + " counts a BCC volume, but '" + g->getName() +
                                 "' is a Cartesian grid (use method=mc, or to_bcc() first)");
            }
            ExtractionOptions o = extractionOptions(boundary, threads);
            SweepCounts c = heavy([&](Interrupter* i) {
                o.interrupter = i;
                return sweepIsovaluesCartesian(*g, isovalues, o);
            });
            return sweepDict(std::move(c));
        },
        py::arg("grid"), py::arg("isovalues"), py::arg("method") = "mc",
        py::arg("boundary") = "active", py::arg("threads") = 0, sweepDoc);
    m.def(
        "byte_isovalues", [] { return adopt1(byteIsovalues()); },
        "The paper's isovalues for 8-bit data: 0.5, 1.5, ..., 254.5 (255 values), as a float64 "
        "array.");

    // --- generated volumes ----------------------------------------------------------------

    m.def(
        "marschner_lobb",
        [](int n, const std::string& lattice, bool eightBit) -> py::object {
            if (lattice == "bcc") {
                return py::cast(heavy([&](Interrupter*) {
                    return std::make_shared<Volume>(createBccMarschnerLobb(n, eightBit));
                }));
            }
            if (lattice == "cartesian") {
                return py::cast(
                    heavy([&](Interrupter*) { return createCartesianMarschnerLobb(n, eightBit); }));
            }
            throw valueError("lattice=" + lattice + " is not one of bcc, cartesian");
        },
        py::arg("n"), py::arg("lattice") = "bcc", py::arg("eight_bit") = false,
        R"doc(The Marschner-Lobb test function on [-1, 1]^3 (the paper's synthetic data set), in [0, 1].

lattice='bcc': n x n x 2n in the Eq. 7 layout, spacing 2/(n-1) (the paper's 28 x 28 x 56 for
n = 28); lattice='cartesian': n^3 voxels of size 2/(n-1). eight_bit stores round(255*rho).)doc");

    m.def(
        "level_set_sphere",
        [](double radius, double spacing, const Triple& center, double halfWidth,
            const std::string& lattice) -> py::object {
            if (lattice == "bcc") {
                return py::cast(heavy([&](Interrupter*) {
                    return std::make_shared<Volume>(
                        createBccLevelSetSphere(radius, vec(center), spacing, halfWidth));
                }));
            }
            if (lattice == "cartesian") {
                return py::cast(heavy([&](Interrupter*) {
                    return createCartesianLevelSetSphere(float(radius),
                        openvdb::Vec3f(float(center[0]), float(center[1]), float(center[2])),
                        float(spacing), float(halfWidth));
                }));
            }
            throw valueError("lattice=" + lattice + " is not one of bcc, cartesian");
        },
        py::arg("radius"), py::arg("spacing"), py::arg("center") = Triple{0, 0, 0},
        py::arg("half_width") = 3.0, py::arg("lattice") = "bcc",
        "A narrow-band signed-distance level set of a sphere (world units, negative inside), "
        "band half-width in units of the spacing (T on the BCC lattice, h on the Cartesian one).");

    // --- memory ---------------------------------------------------------------------------

    m.def(
        "set_max_memory",
        [](py::object size) {
            if (py::isinstance<py::str>(size)) {
                setMaxMemory(parseMemorySize(size.cast<std::string>()));
            } else {
                const long long b = size.cast<long long>();
                if (b < 0)
                    throw valueError(
                        "set_max_memory: " + std::to_string(b) + " bytes is not a size");
                setMaxMemory(std::uint64_t(b));
            }
        },
        py::arg("size"),
        "Bound the memory this process may hold, what it holds already included, like vdb_bcc's "
        "-limit max_memory=: bytes, or text such as '8G' or '512M'; 0 or 'auto' for what the "
        "machine has. A step that would exceed it raises MemoryError before it allocates.");
    m.def(
        "max_memory", [] { return maxMemory(); },
        "The bound set_max_memory() set, in bytes; 0 for the default (what the machine has).");
}

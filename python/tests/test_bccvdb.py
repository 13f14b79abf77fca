"""Tests of the Python module bccvdb (ctest runs them as Python.pytest, with PYTHONPATH at the
built module, BCCVDB_TOOL at the vdb_bcc of the same build and BCCVDB_SOURCE_DIR at the tree).

What the C++ library says is the reference: the tool's own meshes and messages, and the
README's table of counts, which the C++ tests hold the library to."""
import os
import re
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import bccvdb

TOOL = os.environ.get("BCCVDB_TOOL")
SOURCE_DIR = os.environ.get("BCCVDB_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
needs_tool = pytest.mark.skipif(not TOOL, reason="BCCVDB_TOOL (the vdb_bcc to compare with) is not set")

# README.md, "Triangle counts of the paper's 28x28x56 Marschner-Lobb": triangles and points per
# method at isovalue 0.5, boundary active.
README_COUNTS = {
    "mt": (69400, 34014),
    "mo": (54776, 27574),
    "mo3b": (59420, 27574),
    "moavg": (55600, 27574),
    "mmo": (56520, 27574),
    "mmh": (33604, 16116),
}


def tool(*args, cwd=None):
    """Run vdb_bcc; (exit status, stdout, stderr)."""
    p = subprocess.run([TOOL, *args], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def tool_error(*args):
    """The one-line message vdb_bcc prints for a failing command, without its prefix."""
    rc, _, err = tool(*args)
    assert rc != 0, err
    line = err.strip().splitlines()[-1]
    return re.sub(r"^vdb_bcc: (error: |-[a-z]+: )", "", line)


@pytest.fixture(scope="module")
def ml28():
    return bccvdb.marschner_lobb(28)


# --- names ---------------------------------------------------------------------------------


def test_names_come_from_the_librarys_tables():
    assert bccvdb.methods() == ["mt", "mo", "mo3b", "moavg", "mmo", "mmh", "mc"]
    assert bccvdb.filters() == ["nearest", "linear", "kaiser"]
    assert bccvdb.boundaries() == ["active", "allactive", "primary"]


def test_every_function_has_a_docstring():
    for name in dir(bccvdb):
        obj = getattr(bccvdb, name)
        if name.startswith("_") or not callable(obj):
            continue
        assert obj.__doc__ and len(obj.__doc__.strip()) > 40, name
        if isinstance(obj, type):
            for member, value in vars(obj).items():
                if not member.startswith("_"):
                    assert value.__doc__, f"{name}.{member}"


# --- meshes against the C++ library --------------------------------------------------------


@pytest.mark.parametrize("method", sorted(README_COUNTS))
def test_mesh_counts_are_the_readmes(ml28, method):
    points, triangles, stats = bccvdb.mesh(ml28, 0.5, method=method)
    assert (len(triangles), len(points)) == README_COUNTS[method]
    assert points.dtype == np.float32 and points.shape[1] == 3
    assert triangles.dtype == np.uint32 and triangles.shape[1] == 3
    assert stats["triangles"] == len(triangles) and stats["points"] == len(points)
    assert stats["method"] == method and stats["cell_passes"] == 2
    assert int(triangles.max()) == len(points) - 1


@needs_tool
def test_mesh_equals_the_tools_mesh_point_for_point(ml28, tmp_path):
    ply = tmp_path / "ml.ply"
    rc, _, err = tool("-ml", "dim=28", "lattice=bcc", "-mesh", "method=mmh", "iso=0.5", "-write", str(ply))
    assert rc == 0, err
    tool_points, tool_triangles, _ = bccvdb.read_mesh(str(ply))
    points, triangles, _ = bccvdb.mesh(ml28, 0.5, "mmh")
    np.testing.assert_array_equal(points, tool_points)
    np.testing.assert_array_equal(triangles, tool_triangles)


def test_mesh_is_the_same_for_any_thread_count(ml28):
    p1, t1, _ = bccvdb.mesh(ml28, 0.5, "mt", threads=1)
    p2, t2, _ = bccvdb.mesh(ml28, 0.5, "mt", threads=2)
    np.testing.assert_array_equal(p1, p2)
    np.testing.assert_array_equal(t1, t2)


@needs_tool
def test_snapped_mesh_equals_the_tools(ml28, tmp_path):
    ply = tmp_path / "ml_snap.ply"
    rc, _, err = tool("-ml", "dim=28", "lattice=bcc", "-mesh", "method=mmh", "iso=0.5", "snap=0.3",
                      "-write", str(ply))
    assert rc == 0, err
    tool_points, tool_triangles, _ = bccvdb.read_mesh(str(ply))
    points, triangles, _ = bccvdb.mesh(ml28, 0.5, "mmh", snap=0.3)
    np.testing.assert_array_equal(points, tool_points)
    np.testing.assert_array_equal(triangles, tool_triangles)
    assert len(triangles) < len(bccvdb.mesh(ml28, 0.5, "mmh")[1])
    with pytest.raises(ValueError, match="snap"):
        bccvdb.mesh(ml28, 0.5, "mmh", snap=0.5)


def sphere_field(n, radius):
    """A radial field on an n^3 grid, a[x, y, z] = distance from the centre - radius."""
    x = np.arange(n, dtype=np.float64) - (n - 1) / 2 + 0.1234  # no sample on the surface
    xx, yy, zz = np.meshgrid(x, x, x, indexing="ij")
    return (np.sqrt(xx**2 + yy**2 + zz**2) - radius).astype(np.float32)


def test_marching_cubes_count_is_scikit_images(tmp_path):
    skimage_measure = pytest.importorskip("skimage.measure")
    a = sphere_field(40, 14.3)
    # Where the conventions agree: a sphere has no ambiguous faces, and scikit-image meshes the
    # cells inside the array only, as boundary "allactive" does on a dense grid.
    _, triangles, _ = bccvdb.marching_cubes(bccvdb.from_array(a), 0.0, boundary="allactive")
    verts, faces, _, _ = skimage_measure.marching_cubes(a, 0.0, method="lorensen")
    assert len(triangles) == len(faces)
    verts, faces, _, _ = skimage_measure.marching_cubes(a, 0.0)  # Lewiner
    assert len(triangles) == len(faces)


def test_mesh_of_a_grid_is_marching_cubes():
    g = bccvdb.from_array(sphere_field(24, 8.0), spacing=0.5)
    p1, t1, s1 = bccvdb.mesh(g, 0.0)
    p2, t2, s2 = bccvdb.marching_cubes(g, 0.0)
    np.testing.assert_array_equal(t1, t2)
    assert s1["method"] == "mc" and s1["triangles"] == s2["triangles"]


def test_sweep_counts_are_the_meshes(ml28):
    isovalues = [0.25, 0.5, 0.75]
    counts = bccvdb.sweep(ml28, isovalues, "mmo")
    assert counts["triangles"].dtype == np.uint64
    np.testing.assert_array_equal(counts["isovalues"], isovalues)
    for k, iso in enumerate(isovalues):
        _, triangles, stats = bccvdb.mesh(ml28, iso, "mmo")
        assert counts["triangles"][k] == len(triangles)
        assert counts["cells_intersected"][k] == stats["cells_intersected"]
    grid = bccvdb.marschner_lobb(24, lattice="cartesian")
    counts = bccvdb.sweep(grid, np.array(isovalues))
    assert list(counts["triangles"]) == [len(bccvdb.marching_cubes(grid, iso)[1]) for iso in isovalues]
    assert len(bccvdb.byte_isovalues()) == 255


# --- NumPy layouts -------------------------------------------------------------------------


def eq7_positions(nx, ny, nz, spacing, origin):
    """World positions of the elements of an nx x ny x nz Eq. 7 array, a[x, y, z] -> (3,)."""
    x, y, z = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    h = (z % 2) * 0.5
    return np.stack([x + h, y + h, z // 2 + h], axis=-1) * spacing + np.asarray(origin)


@pytest.mark.parametrize("nz", [12, 13])
def test_interleaved_array_is_eq7(nz):
    rng = np.random.default_rng(7)
    a = rng.random((9, 10, nz), dtype=np.float32)
    v = bccvdb.from_interleaved(a, spacing=0.5, origin=(1, 2, 3), background=-1.0, name="eq7")
    assert v.shape == (9, 10, nz) and v.index_start == (0, 0, 0)
    assert (v.name, v.spacing, v.origin, v.background) == ("eq7", 0.5, (1.0, 2.0, 3.0), -1.0)
    back = v.interleaved_array()
    assert back.flags.f_contiguous and back.dtype == np.float32
    np.testing.assert_array_equal(back, a)
    np.testing.assert_array_equal(v.primary_array(), a[:, :, 0::2])
    np.testing.assert_array_equal(v.secondary_array(), a[:, :, 1::2])
    # The same volume from its two lattices.
    w = bccvdb.from_arrays(a[:, :, 0::2], a[:, :, 1::2], spacing=0.5, origin=(1, 2, 3), background=-1.0)
    np.testing.assert_array_equal(w.interleaved_array(), a)


def test_eq7_elements_lie_where_the_paper_puts_them():
    # A linear field of the world position, sampled at the Eq. 7 positions: every mesh point of
    # its isosurface lies on the plane (interpolation on the lattice edges is exact for it), on
    # both lattices, which it would not if a plane sat half a spacing off.
    spacing, origin = 0.25, (-1.0, 0.5, 2.0)
    pos = eq7_positions(12, 11, 20, spacing, origin)
    f = (pos @ np.array([0.3, -0.5, 0.8])).astype(np.float32)
    v = bccvdb.from_interleaved(f, spacing=spacing, origin=origin)
    iso = float(np.median(f))
    points, triangles, _ = bccvdb.mesh(v, iso, "mt", boundary="allactive")
    assert len(triangles) > 100
    np.testing.assert_allclose(points @ np.array([0.3, -0.5, 0.8]), iso, atol=1e-5)


def test_c_and_fortran_order_arrays_are_the_same_grid():
    a = np.arange(4 * 5 * 6, dtype=np.float64).reshape(4, 5, 6)
    g_c = bccvdb.from_array(a)
    g_f = bccvdb.from_array(np.asfortranarray(a.astype(np.float32)))
    np.testing.assert_array_equal(g_c.array(), a)
    np.testing.assert_array_equal(g_f.array(), a)


def test_cartesian_array_keeps_spacing_origin_and_positions():
    n, h, origin = 16, 0.5, (3.0, -2.0, 1.0)
    x = np.arange(n) * h
    xx, yy, zz = np.meshgrid(x + origin[0], x + origin[1], x + origin[2], indexing="ij")
    g = bccvdb.from_array(xx + 2 * yy - zz, spacing=h, origin=origin, background=5.0, name="ramp")
    assert (g.name, g.spacing, g.origin, g.background) == ("ramp", h, origin, 5.0)
    assert g.index_box == ((0, 0, 0), (n - 1, n - 1, n - 1))
    points, _, _ = bccvdb.marching_cubes(g, 1.5, boundary="allactive")
    np.testing.assert_allclose(points @ np.array([1.0, 2.0, -1.0]), 1.5, atol=1e-4)
    part = g.array(start=(2, 3, 4), shape=(3, 2, 1))
    np.testing.assert_array_equal(part, g.array()[2:5, 3:5, 4:5])


def test_resampling_gives_the_papers_dimensions():
    grid = bccvdb.marschner_lobb(64, lattice="cartesian", eight_bit=True)
    bcc = bccvdb.to_bcc(grid)
    assert bcc.shape == (45, 45, 90)
    assert bccvdb.to_bcc(grid, scale=1.0).shape == (64, 64, 128)
    assert bccvdb.to_bcc(grid, filter="linear", spacing=2 * grid.spacing).shape == (32, 32, 64)
    back = bccvdb.to_cartesian(bccvdb.marschner_lobb(28))
    assert back.index_box == ((0, 0, 0), (39, 39, 39))
    # Integer input gives integers out.
    assert np.all(bcc.primary_array() == np.round(bcc.primary_array()))


# --- files ---------------------------------------------------------------------------------


def test_vdb_round_trip_keeps_everything(ml28, tmp_path):
    path = str(tmp_path / "both.vdb")
    grid = bccvdb.from_array(sphere_field(10, 3.0), spacing=0.3, origin=(1, 2, 3), background=2.5, name="ball")
    volume = ml28.copy()
    volume.name = "ml"
    bccvdb.write(path, [volume, grid])
    items = bccvdb.read(path)
    assert [type(i).__name__ for i in items] == ["BccVolume", "Grid"]
    v, g = items
    assert (v.name, v.spacing, v.origin, v.background) == ("ml", ml28.spacing, ml28.origin, ml28.background)
    np.testing.assert_array_equal(v.interleaved_array(), ml28.interleaved_array())
    assert (g.name, g.spacing, g.origin, g.background) == ("ball", grid.spacing, grid.origin, 2.5)
    np.testing.assert_array_equal(g.array(), grid.array())
    bccvdb.write(path, g)  # one item alone, over the old file
    assert [i.name for i in bccvdb.read(path)] == ["ball"]


def test_to_bcc_file_writes_what_to_bcc_and_write_write(tmp_path):
    # A long integer block through several reads: the file read back is to_bcc()'s volume.
    x, y, z = np.meshgrid(np.arange(400), np.arange(9), np.arange(7), indexing="ij")
    a = np.floor(127.5 + 127.5 * np.sin(0.05 * x) * np.cos(0.3 * y + 0.2 * z)).astype(np.float32)
    grid = bccvdb.from_array(a, 1.0, name="bar")
    src = str(tmp_path / "bar.vdb")
    bccvdb.write(src, grid)
    whole = bccvdb.to_bcc(grid)
    out = str(tmp_path / "bar_bcc.vdb")
    s = bccvdb.to_bcc_file(src, out, read_width=256)
    assert s["reads"] >= 3 and s["read_width"] == 256
    (v,) = bccvdb.read(out)
    assert v.name == "bar"
    np.testing.assert_array_equal(v.primary_array(), whole.primary_array())
    np.testing.assert_array_equal(v.secondary_array(), whole.secondary_array())
    with pytest.raises(OSError):
        bccvdb.to_bcc_file(str(tmp_path / "missing.vdb"), str(tmp_path / "x.vdb"))
    with pytest.raises(ValueError, match="no Cartesian grid 'nothing'"):
        bccvdb.to_bcc_file(src, str(tmp_path / "x.vdb"), grid="nothing")
    assert not os.path.exists(tmp_path / "x.vdb")


def test_mesh_file_round_trip(ml28, tmp_path):
    points, triangles, _ = bccvdb.mesh(ml28, 0.5)
    normals = np.tile(np.array([[0, 0, 1]], dtype=np.float32), (len(points), 1))
    for ext in ("ply", "obj"):
        path = str(tmp_path / f"m.{ext}")
        bccvdb.write_mesh(path, points, triangles, normals)
        p, t, n = bccvdb.read_mesh(path)
        np.testing.assert_array_equal(p, points)
        np.testing.assert_array_equal(t, triangles)
        np.testing.assert_array_equal(n, normals)
    bccvdb.write_mesh(str(tmp_path / "m.stl"), points, triangles.astype(np.int64))


def test_mesh_file_writes_what_mesh_and_write_mesh_write(ml28, tmp_path):
    # Slab by slab out of the file, into the same bytes as the whole volume's mesh.
    volume = ml28.copy()
    volume.name = "ml"
    vdb = str(tmp_path / "ml.vdb")
    bccvdb.write(vdb, volume)
    points, triangles, stats = bccvdb.mesh(volume, 0.5, "mt")
    whole = str(tmp_path / "whole.ply")
    bccvdb.write_mesh(whole, points, triangles)
    for slab in (8, 0):
        out = str(tmp_path / "slabs.ply")
        s = bccvdb.mesh_file(vdb, out, 0.5, "mt", normals=False, slab=slab)
        assert open(whole, "rb").read() == open(out, "rb").read()
        assert s["triangles"] == stats["triangles"]
        if slab == 8:
            assert s["slabs"] >= 3
    with pytest.raises(OSError):
        bccvdb.mesh_file(str(tmp_path / "missing.vdb"), str(tmp_path / "x.ply"), 0.5)
    with pytest.raises(ValueError, match="lies outside the values"):
        bccvdb.mesh_file(vdb, str(tmp_path / "x.ply"), 99.0)
    assert not os.path.exists(tmp_path / "x.ply")


# --- pyopenvdb ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def vdb():
    return pytest.importorskip("pyopenvdb")


def test_a_grid_pyopenvdb_wrote_is_read(vdb, tmp_path):
    g = vdb.FloatGrid(0.5)
    g.name = "density"
    g.transform = vdb.createLinearTransform(voxelSize=0.25)
    a = np.random.default_rng(1).random((6, 7, 8), dtype=np.float32)
    g.copyFromArray(a, ijk=(0, 0, 0))
    path = str(tmp_path / "pyopenvdb.vdb")
    vdb.write(path, grids=[g])
    (grid,) = bccvdb.read(path)
    assert (grid.name, grid.spacing, grid.background) == ("density", 0.25, 0.5)
    np.testing.assert_array_equal(grid.array(start=(0, 0, 0), shape=(6, 7, 8)), a)


def test_a_bcc_pair_pyopenvdb_wrote_is_one_volume(vdb, tmp_path):
    spacing = 0.5
    rng = np.random.default_rng(2)
    p, s = rng.random((5, 5, 4), dtype=np.float32), rng.random((5, 5, 4), dtype=np.float32)
    grids = []
    for name, values, shift in (("ct.primary", p, 0.0), ("ct.secondary", s, 0.5 * spacing)):
        g = vdb.FloatGrid()
        g.name = name
        g.transform = vdb.createLinearTransform(voxelSize=spacing)
        g.transform.translate((shift, shift, shift))
        g.copyFromArray(values)
        grids.append(g)
    path = str(tmp_path / "pair.vdb")
    vdb.write(path, grids=grids)
    (v,) = bccvdb.read(path)
    assert (v.name, v.spacing, v.origin) == ("ct", spacing, (0.0, 0.0, 0.0))
    np.testing.assert_array_equal(v.primary_array(), p)
    np.testing.assert_array_equal(v.secondary_array(), s)


def test_arrays_cross_to_and_from_pyopenvdb(vdb, tmp_path):
    g = vdb.FloatGrid()
    a = np.random.default_rng(3).random((4, 5, 6), dtype=np.float32)
    g.copyFromArray(a, ijk=(10, 20, 30))
    out = np.zeros((4, 5, 6), dtype=np.float32)
    g.copyToArray(out, ijk=(10, 20, 30))
    ours = bccvdb.from_array(out)
    np.testing.assert_array_equal(ours.array(), a)
    # And back: pyopenvdb's copyFromArray reads memory in C order, whatever the strides say.
    h = vdb.FloatGrid()
    h.copyFromArray(np.ascontiguousarray(ours.array()))
    back = np.zeros((4, 5, 6), dtype=np.float32)
    h.copyToArray(back)
    np.testing.assert_array_equal(back, a)
    # pyopenvdb reads what bccvdb writes: the two grids of a pair, tagged.
    path = str(tmp_path / "ours.vdb")
    bccvdb.write(path, bccvdb.from_interleaved(np.ones((3, 3, 4), dtype=np.float32), name="v"))
    grids, _ = vdb.readAll(path)
    assert sorted(g.name for g in grids) == ["v.primary", "v.secondary"]
    assert {g.metadata["bcc_lattice"] for g in grids} == {"primary", "secondary"}


# --- errors ---------------------------------------------------------------------------------


@needs_tool
def test_errors_carry_the_tools_message(ml28, tmp_path):
    with pytest.raises(OSError) as e:
        bccvdb.read("/nonexistent/file.vdb")
    assert str(e.value) == tool_error("-read", "/nonexistent/file.vdb")
    with pytest.raises(ValueError) as e:
        bccvdb.mesh(ml28, 0.5, method="mmx")
    assert str(e.value) == tool_error("-ml", "dim=8", "lattice=bcc", "-mesh", "method=mmx", "iso=0.5")
    assert "did you mean 'mmo'" in str(e.value)
    with pytest.raises(ValueError) as e:
        bccvdb.to_bcc(bccvdb.marschner_lobb(8, "cartesian"), filter="kaiserr")
    assert str(e.value) == tool_error("-ml", "dim=8", "-tobcc", "filter=kaiserr")
    with pytest.raises(ValueError) as e:
        bccvdb.mesh(ml28, 0.5, method="mc")
    assert str(e.value) == tool_error("-ml", "dim=28", "lattice=bcc", "-mesh", "method=mc", "iso=0.5").replace(
        "'mlobb'", "'marschner_lobb'").replace("-tocart", "to_cartesian()")
    bad = tmp_path / "bad.vdb"
    bad.write_bytes(b"not a vdb file at all" * 10)
    with pytest.raises(OSError) as e:
        bccvdb.read(str(bad))
    assert str(e.value) == tool_error("-read", str(bad))


@needs_tool
def test_memory_refusal_is_memory_error_with_the_tools_message():
    try:
        bccvdb.set_max_memory("1M")
        assert bccvdb.max_memory() == 1 << 20
        with pytest.raises(MemoryError) as e:
            bccvdb.marschner_lobb(200, lattice="cartesian")
    finally:
        bccvdb.set_max_memory(0)
    expected = tool_error("-limit", "max_memory=1M", "-ml", "dim=200")
    # The end names what each process already holds.
    assert str(e.value).split(", of which")[0] == expected.split(", of which")[0]
    assert str(e.value).startswith("not enough memory for Marschner-Lobb on 200x200x200 voxels")


def test_bad_inputs_raise_one_line_errors(ml28, tmp_path):
    cases = [
        (ValueError, lambda: bccvdb.mesh(ml28, float("nan"))),
        (ValueError, lambda: bccvdb.mesh(ml28, 0.5, boundary="open")),
        (ValueError, lambda: bccvdb.mesh(ml28, 0.5, threads=-2)),
        (ValueError, lambda: bccvdb.from_array(np.zeros((3, 4)))),
        (ValueError, lambda: bccvdb.from_array(np.zeros((3, 0, 4)))),
        (ValueError, lambda: bccvdb.from_arrays(np.zeros((3, 3, 3)), np.zeros((3, 3, 1)))),
        (ValueError, lambda: bccvdb.to_bcc(bccvdb.marschner_lobb(8, "cartesian"), scale=20)),
        (ValueError, lambda: bccvdb.sweep(ml28, [0.5, 0.2])),
        (ValueError, lambda: bccvdb.sweep(ml28, [0.5], method="mc")),
        (ValueError, lambda: bccvdb.marschner_lobb(1)),
        (ValueError, lambda: bccvdb.marschner_lobb(8, lattice="hexagonal")),
        (ValueError, lambda: bccvdb.write_mesh(str(tmp_path / "m.xyz"), np.zeros((1, 3)), np.zeros((0, 3)))),
        (ValueError, lambda: bccvdb.write_mesh(str(tmp_path / "m.ply"), np.zeros((1, 3)), np.array([[0, 0, 5]]))),
        (ValueError, lambda: bccvdb.set_max_memory("lots")),
        (ValueError, lambda: bccvdb.BccVolume().interleaved_array()),
        (OSError, lambda: bccvdb.write(str(tmp_path), ml28)),
        (OSError, lambda: bccvdb.read_mesh(str(tmp_path / "missing.ply"))),
        (TypeError, lambda: bccvdb.write(str(tmp_path / "x.vdb"), [ml28, 3])),
    ]
    for kind, call in cases:
        with pytest.raises(kind) as e:
            call()
        message = str(e.value)
        assert message and "\n" not in message, message
        assert not message.startswith(("ValueError:", "IoError:")), message


# --- the GIL and Ctrl-C ----------------------------------------------------------------------


def test_heavy_calls_release_the_gil():
    grid = bccvdb.marschner_lobb(160, lattice="cartesian")
    done = threading.Event()
    worker = threading.Thread(target=lambda: (bccvdb.to_bcc(grid), done.set()))
    ticks = 0
    worker.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    # With the GIL held for the whole resampling the loop would not run at all meanwhile.
    assert ticks > 20


def test_ctrl_c_stops_a_long_call():
    volume = bccvdb.marschner_lobb(120)
    isovalues = np.linspace(0.01, 0.99, 2000)
    t0 = time.monotonic()
    bccvdb.sweep(volume, isovalues, "mt")
    full = time.monotonic() - t0
    timer = threading.Timer(full / 4, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        bccvdb.sweep(volume, isovalues, "mt")
    timer.join()
    assert time.monotonic() - t0 < 0.75 * full
    # The next call starts afresh, and Python's handler is back.
    assert len(bccvdb.sweep(volume, isovalues[:10], "mt")["triangles"]) == 10
    timer = threading.Timer(0.05, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        time.sleep(5)
    timer.join()


# --- the README's example --------------------------------------------------------------------


def test_readme_python_example_runs(tmp_path):
    with open(os.path.join(SOURCE_DIR, "README.md")) as f:
        example = re.search(r"```python\n(.*?)```", f.read(), re.S).group(1)
    # The raw volume it loads: 8-bit Marschner-Lobb in its place, z slowest as raw files are.
    a = bccvdb.marschner_lobb(64, lattice="cartesian", eight_bit=True).array()
    a.astype(np.uint8).T.tofile(tmp_path / "neghip_64x64x64_uint8.raw")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(example, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    assert (tmp_path / "neghip_mmh.ply").stat().st_size > 1000
    kinds = sorted(type(i).__name__ for i in bccvdb.read(str(tmp_path / "neghip_bcc.vdb")))
    assert kinds == ["BccVolume", "Grid"]

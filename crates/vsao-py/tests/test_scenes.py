"""Scenes from arrays and trimesh-shaped objects, and bad input: each a ValueError (RuntimeError
for no adapter) with the library's one-line message, never a crash."""

import os
import subprocess
import sys

import numpy as np
import pytest

import vsao

# A unit box standing on a floor quad, as plain arrays.
BOX_V = np.array(
    [[x, y, z] for x in (-0.5, 0.5) for y in (0.0, 1.0) for z in (-0.5, 0.5)] + [[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]],
    dtype=np.float64,
)
# Faces wound outwards; vertex index = 4x + 2y + z over the corners, then the floor's four.
BOX_F = np.array(
    [
        [0, 1, 3], [0, 3, 2],  # x = -0.5
        [4, 6, 7], [4, 7, 5],  # x = +0.5
        [0, 4, 5], [0, 5, 1],  # z = -0.5
        [2, 3, 7], [2, 7, 6],  # z = +0.5
        [1, 5, 7], [1, 7, 3],  # top
        [8, 11, 10], [8, 10, 9],  # floor, facing up
    ],
    dtype=np.int64,
)


class TrimeshLike:
    """What Scene.from_trimesh reads of a trimesh.Trimesh: `.vertices` and `.faces`."""

    def __init__(self, vertices, faces):
        self.vertices, self.faces = vertices, faces


class VerticesOnly:
    vertices = BOX_V


def test_from_arrays_in_every_accepted_dtype(renderer):
    first = None
    for vdt in (np.float32, np.float64):
        for fdt in (np.int32, np.int64, np.uint32):
            scene = vsao.Scene.from_arrays(BOX_V.astype(vdt), BOX_F.astype(fdt), name="box-on-floor")
            assert scene.triangles == 12 and scene.name == "box-on-floor"
            ao = renderer.render(scene, size=(48, 48))
            if first is None:
                first = ao
            assert np.array_equal(ao, first, equal_nan=True), (vdt, fdt)
    # The box darkens the floor around it: some AO, not none, not all.
    covered = first[~np.isnan(first)]
    assert covered.min() < 0.8 and np.median(covered) > 0.8
    # Lists are arrays too.
    listed = vsao.Scene.from_arrays(BOX_V.tolist(), BOX_F.tolist())
    assert np.array_equal(renderer.render(listed, size=(48, 48)), first, equal_nan=True)


def test_scene_round_trips_its_arrays():
    scene = vsao.Scene.from_arrays(BOX_V, BOX_F)
    vertices, faces, normals = scene.vertices, scene.faces, scene.normals
    assert vertices.dtype == np.float32 and faces.dtype == np.int64 and faces.shape == (12, 3)
    # Vertices are split where computed normals meet at a crease (every box corner): the same
    # triangles, on more vertices.
    assert len(vertices) > 12 and normals.shape == vertices.shape
    assert np.array_equal(vertices[faces], BOX_V[BOX_F].astype(np.float32))
    given = vsao.Scene.from_arrays(BOX_V, BOX_F, normals=np.tile([0.0, 1.0, 0.0], (12, 1)))
    assert np.array_equal(given.faces, BOX_F) and len(given.vertices) == 12
    assert np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5)
    lo, hi = scene.bounds
    assert np.allclose(lo, (-3, 0, -3)) and np.allclose(hi, (3, 1, 3))
    assert scene.default_radius == pytest.approx(0.08 * np.sqrt(6**2 + 1 + 6**2), rel=1e-5)


def test_given_normals_are_used(renderer):
    # Normals all pointing down turn every surface's shading normal away from its side: the
    # image differs from the computed normals' one.
    computed = renderer.render(vsao.Scene.from_arrays(BOX_V, BOX_F), size=(32, 32), method="gtao")
    down = np.tile([0.0, -1.0, 0.0], (len(BOX_V), 1))
    given = renderer.render(vsao.Scene.from_arrays(BOX_V, BOX_F, normals=down), size=(32, 32), method="gtao")
    assert not np.array_equal(computed, given, equal_nan=True)


def test_from_trimesh_equals_from_arrays(renderer):
    a = renderer.render(vsao.Scene.from_arrays(BOX_V, BOX_F), size=(40, 40))
    b = renderer.render(vsao.Scene.from_trimesh(TrimeshLike(BOX_V, BOX_F)), size=(40, 40))
    assert np.array_equal(a, b, equal_nan=True)
    with pytest.raises(ValueError, match="no `.vertices`"):
        vsao.Scene.from_trimesh(object())
    with pytest.raises(ValueError, match="no `.faces`"):
        vsao.Scene.from_trimesh(VerticesOnly())


def test_ply_loads_as_the_cli_reads_it(renderer, cli, tmp_path):
    ply = tmp_path / "box.ply"
    header = f"ply\nformat ascii 1.0\nelement vertex {len(BOX_V)}\nproperty float x\nproperty float y\nproperty float z\n"
    header += f"element face {len(BOX_F)}\nproperty list uchar int vertex_indices\nend_header\n"
    body = "".join(f"{x} {y} {z}\n" for x, y, z in BOX_V) + "".join(f"3 {a} {b} {c}\n" for a, b, c in BOX_F)
    ply.write_text(header + body)
    scene = vsao.load(ply)
    assert scene.triangles == 12 and scene.name == "box.ply"
    ao = renderer.render(scene, size=(40, 40))
    out = tmp_path / "cli.png"
    subprocess.run([cli, "render", str(ply), "--size", "40x40", "-o", str(out)], check=True, capture_output=True)
    mine = tmp_path / "mine.png"
    vsao.save_png(mine, ao)
    assert np.array_equal(vsao.read_png(mine), vsao.read_png(out), equal_nan=True)


def test_floor_and_file_loading(tmp_path):
    plain, floored = vsao.load("sphere"), vsao.load("sphere", floor=True)
    assert floored.triangles > plain.triangles and floored.floor and not plain.floor
    assert floored.default_radius == plain.default_radius
    obj = tmp_path / "tri.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert vsao.load(obj).triangles == 1 and vsao.load(str(obj)).name == "tri.obj"


def test_a_file_with_problems_beside_its_geometry_warns(tmp_path):
    obj = tmp_path / "m.obj"
    obj.write_text("mtllib missing.mtl\nusemtl nothing\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.warns(UserWarning, match="m.obj"):
        scene = vsao.load(obj)
    assert scene.triangles == 1 and scene.warnings


BAD_ARRAYS = [
    (BOX_V[:, :2], BOX_F, "vertices: expected an array of shape \\(N, 3\\)"),
    (BOX_V[None], BOX_F, "vertices: expected an array of shape \\(N, 3\\)"),
    (BOX_V.astype(np.int64), BOX_F, "vertices: expected float32 or float64, got int64"),
    (BOX_V.astype(np.complex64), BOX_F, "vertices: expected float32 or float64, got complex64"),
    (BOX_V, BOX_F.astype(np.float32), "faces: expected an integer type"),
    (BOX_V, BOX_F[:, :2], "faces: expected an array of shape \\(N, 3\\)"),
    (BOX_V, np.zeros((0, 3), np.int64), "no triangles"),
    (np.where(np.arange(12)[:, None] == 5, np.nan, BOX_V), BOX_F, "vertex 5 has a non-finite position"),
    (BOX_V, np.where(BOX_F == 11, 12, BOX_F), "index 12 .* out of range for 12 vertices"),
    (BOX_V, np.where(BOX_F == 11, -1, BOX_F), "faces: index -1 of face 10 is not a vertex index"),
    ([["a", "b", "c"]], BOX_F, "vertices: expected float32 or float64"),
]


@pytest.mark.parametrize("vertices, faces, message", BAD_ARRAYS)
def test_bad_arrays(vertices, faces, message):
    with pytest.raises(ValueError, match=message):
        vsao.Scene.from_arrays(vertices, faces)


def test_bad_normals():
    with pytest.raises(ValueError, match="normals: 3 rows for 12 vertices"):
        vsao.Scene.from_arrays(BOX_V, BOX_F, normals=np.zeros((3, 3)))
    bad = np.tile([0.0, 1.0, 0.0], (12, 1))
    bad[4, 1] = np.inf
    with pytest.raises(ValueError, match="normals: row 4 is not finite"):
        vsao.Scene.from_arrays(BOX_V, BOX_F, normals=bad)


def test_given_normals_are_normalised(renderer):
    up = np.tile([0.0, 1.0, 0.0], (12, 1))
    unit = renderer.render(vsao.Scene.from_arrays(BOX_V, BOX_F, normals=up), size=(32, 32))
    long = renderer.render(vsao.Scene.from_arrays(BOX_V, BOX_F, normals=3 * up), size=(32, 32))
    assert np.array_equal(unit, long, equal_nan=True)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"method": "hbao"}, "`method` hbao: expected vsao"),
        ({"bogus": 1}, "unknown keyword `bogus`; the settings are preset, bins"),
        ({"samples": 0}, "`samples` 0 is outside"),
        ({"samples": -2}, "`samples` -2 is outside \\[0, 4294967295\\]"),
        ({"samples": 2.5}, "`samples` expects an integer in \\[0, 4294967295\\], got float"),
        ({"samples": True}, "`samples` expects an integer in \\[0, 4294967295\\], got bool"),
        ({"seed": 2**32}, "`seed` 4294967296 is outside"),
        ({"bins": 100}, "`bins`"),
        ({"radius": -1.0}, "`radius` -1 must be a finite number > 0"),
        ({"radius": float("nan")}, "`radius` NaN must be"),
        ({"size": (0, 10)}, "`size` 0x10"),
        ({"size": "big"}, "`size` expected \\(width, height\\)"),
        ({"size": (1, 2, 3)}, "`size` expected \\(width, height\\)"),
        ({"preset": "best"}, "`preset` best: expected low, medium, high, ultra, paper or temporal"),
        ({"traversal": "walk"}, "`traversal`"),
        ({"guard_band": 0.9}, "`guard_band`"),
        ({"world_grid": "maybe"}, "`world_grid` \"maybe\""),
        ({"outputs": ("ao", "albedo")}, "unknown output \"albedo\""),
        ({"outputs": ("ao", "ao")}, "\"ao\" is given twice"),
    ],
)
def test_bad_settings(renderer, kwargs, message):
    with pytest.raises(ValueError, match=message):
        renderer.render(vsao.load("box"), **{"size": (16, 16), **kwargs})


@pytest.mark.parametrize(
    "camera, message",
    [
        (dict(eye=(0, 0, 0), target=(0, 0, 0)), "`eye` 0,0,0 equals the target"),
        (dict(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 0, 1)), "`up` is parallel"),
        (dict(eye=(0, 0, 5), target=(0, 0, 0), fov=180), "`fov` 180 is outside"),
        (dict(eye=(0, 0, 5), target=(0, 0, 0), near=2, far=1), "`far` 1 must be greater than near 2"),
        (dict(eye=(0, float("inf"), 5), target=(0, 0, 0)), "finite"),
    ],
)
def test_bad_cameras(camera, message):
    with pytest.raises(ValueError, match=message):
        vsao.Camera(**camera)


def test_bad_files(tmp_path):
    with pytest.raises(ValueError, match="unknown scene: not a built-in scene"):
        vsao.load("no-such-scene")
    with pytest.raises(FileNotFoundError, match="missing.obj: no such file"):
        vsao.load(tmp_path / "missing.obj")
    with pytest.raises(FileNotFoundError, match="missing.gltf: no such file"):
        vsao.load(str(tmp_path / "missing.gltf"))
    broken = tmp_path / "broken.ply"
    broken.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
    with pytest.raises(ValueError, match="broken.ply"):
        vsao.load(broken)
    with pytest.raises(FileNotFoundError, match="nowhere.png: no such file"):
        vsao.read_png(tmp_path / "nowhere.png")
    not_png = tmp_path / "text.png"
    not_png.write_text("not a png")
    with pytest.raises(OSError, match="text.png"):
        vsao.read_png(not_png)


def test_bad_reference_and_compare_input():
    scene = vsao.load("box")
    with pytest.raises(ValueError, match="`spp` 0 is outside"):
        vsao.reference(scene, size=(8, 8), spp=0)
    with pytest.raises(ValueError, match="`spp` -1 is outside"):
        vsao.reference(scene, size=(8, 8), spp=-1)
    with pytest.raises(ValueError, match="`spp` 9223372036854775808 is outside"):
        vsao.reference(scene, size=(8, 8), spp=2**63)
    with pytest.raises(ValueError, match="expected an image of shape \\(H, W\\)"):
        vsao.compare(np.zeros((4, 4, 3)), np.zeros((4, 4)))
    with pytest.raises(ValueError, match="size"):
        vsao.compare(np.zeros((4, 4)), np.zeros((4, 5)))


def test_no_adapter_is_a_runtime_error():
    # Vulkan only, with no driver to load: no adapter at all.
    env = dict(os.environ, WGPU_BACKEND="vulkan", VK_ICD_FILENAMES="/nonexistent.json", VK_DRIVER_FILES="/nonexistent.json")
    code = "import vsao\ntry:\n    vsao.Renderer()\nexcept RuntimeError as e:\n    print('RuntimeError:', e)\n"
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("RuntimeError: no usable GPU adapter"), run.stdout

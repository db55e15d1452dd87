"""Renders from Python against the command-line tool's images, shapes and dtypes, settings."""

import subprocess

import numpy as np
import pytest

import vsao

SIZE = (96, 64)


def cli_render(cli, tmp_path, args):
    out = tmp_path / "cli.png"
    subprocess.run([cli, "render", *args, "-o", str(out)], check=True, capture_output=True)
    return vsao.read_png(out)


def same_16_bit(tmp_path, ao, png):
    """`ao` written as the CLI writes its PNG, then read back, equals the CLI's image."""
    path = tmp_path / "py.png"
    vsao.save_png(path, ao)
    mine = vsao.read_png(path)
    assert mine.shape == png.shape
    assert np.array_equal(np.isnan(mine), np.isnan(png))
    assert np.array_equal(mine[~np.isnan(mine)], png[~np.isnan(png)])


@pytest.mark.parametrize(
    "scene, kwargs, flags",
    [
        ("default", {}, []),
        ("box", {"method": "vsao-full", "bins": 128, "samples": 8, "denoise": 0}, ["--method", "vsao-full", "--bins", "128", "--samples", "8", "--denoise", "0"]),
        ("torus", {"method": "gtao", "radius": 0.3, "guard_band": 0.2}, ["--method", "gtao", "--radius", "0.3", "--guard-band", "0.2"]),
        ("room", {"preset": "paper"}, ["--preset", "paper"]),
    ],
)
def test_render_matches_the_cli_to_the_16_bit_level(renderer, cli, tmp_path, scene, kwargs, flags):
    ao = renderer.render(vsao.load(scene), size=SIZE, **kwargs)
    png = cli_render(cli, tmp_path, [scene, "--size", f"{SIZE[0]}x{SIZE[1]}", *flags])
    same_16_bit(tmp_path, ao, png)


def test_floor_and_camera_match_the_cli(renderer, cli, tmp_path):
    cam = vsao.Camera(eye=(2.5, 1.5, 3.0), target=(0.0, 0.3, 0.0), fov=50)
    ao = renderer.render(vsao.load("sphere", floor=True), cam, size=SIZE)
    png = cli_render(cli, tmp_path, ["sphere", "--floor", "--eye", "2.5,1.5,3", "--target", "0,0.3,0", "--fov", "50", "--size", f"{SIZE[0]}x{SIZE[1]}"])
    same_16_bit(tmp_path, ao, png)


def test_reference_matches_the_cli(cli, tmp_path):
    gt = vsao.reference(vsao.load("box"), size=(48, 32), spp=8, seed=3)
    out = tmp_path / "gt.png"
    subprocess.run([cli, "reference", "box", "--size", "48x32", "--spp", "8", "--seed", "3", "-o", str(out)], check=True, capture_output=True)
    same_16_bit(tmp_path, gt, vsao.read_png(out))


def test_shapes_dtypes_and_background(renderer):
    scene = vsao.load("sphere")
    ao = renderer.render(scene, size=SIZE)
    assert ao.dtype == np.float32 and ao.shape == (SIZE[1], SIZE[0])
    covered = ~np.isnan(ao)
    # The sphere fills the middle and leaves the corners empty.
    assert covered[SIZE[1] // 2, SIZE[0] // 2] and not covered[0, 0]
    assert np.all((ao[covered] >= 0) & (ao[covered] <= 1))

    out = renderer.render(scene, size=SIZE, outputs=("ao", "depth", "normals"))
    assert list(out) == ["ao", "depth", "normals"]
    assert np.array_equal(out["ao"], ao, equal_nan=True)
    depth, normals = out["depth"], out["normals"]
    assert depth.dtype == np.float32 and depth.shape == ao.shape
    assert normals.dtype == np.float32 and normals.shape == (SIZE[1], SIZE[0], 3)
    assert np.array_equal(np.isnan(depth), ~covered)
    assert np.array_equal(np.isnan(normals[..., 0]), ~covered)
    assert np.all(depth[covered] > 0)
    # Unit view-space normals (stored as half floats), facing the camera (+z towards the eye).
    length = np.linalg.norm(normals[covered], axis=1)
    assert np.all(np.abs(length - 1) < 2e-3)
    assert np.all(normals[covered][:, 2] > -1e-3)

    # Any sequence of two integers is a size; no size is 512 x 512.
    assert np.array_equal(renderer.render(scene, size=list(SIZE)), ao, equal_nan=True)
    assert renderer.render(scene, method="gtao").shape == (512, 512)

    single = renderer.render(scene, size=SIZE, outputs="depth")
    assert list(single) == ["depth"] and np.array_equal(single["depth"], depth, equal_nan=True)


def test_same_call_same_image(renderer):
    scene = vsao.load("default")
    a = renderer.render(scene, size=SIZE, seed=7)
    b = renderer.render(scene, size=SIZE, seed=7)
    assert np.array_equal(a, b, equal_nan=True)
    c = renderer.render(vsao.load("default"), size=SIZE, seed=8)
    assert not np.array_equal(a, c, equal_nan=True)


# Every setting keyword with a value away from its default, and the CLI's flags for it.
SETTING_FLAGS = {
    "preset": ("medium", ["--preset", "medium"]),
    "bins": (96, ["--bins", "96"]),
    "samples": (6, ["--samples", "6"]),
    "traversal": ("steps", ["--traversal", "steps"]),
    "steps": (3, ["--traversal", "steps", "--steps", "3"]),
    "estimator": ("area", ["--estimator", "area"]),
    "depth_range": ("camera", ["--depth-range", "camera"]),
    "voxelizer": ("mask", ["--voxelizer", "mask"]),
    "seed": (2, ["--seed", "2"]),
    "levels": (2, ["--levels", "2"]),
    "curvature_threshold": (1.0, ["--curvature-threshold", "1"]),
    "depth_threshold": (0.001, ["--depth-threshold", "0.001"]),
    "surface_aware": (False, ["--surface-aware", "false"]),
    "denoise": (1, ["--denoise", "1"]),
    "history": (4, ["--history", "4"]),
    "top_up": (8, ["--top-up", "8"]),
    "guard_band": (0.1, ["--guard-band", "0.1"]),
    "world_grid": ("off", ["--world-grid", "off"]),
    "near_field": ("off", ["--near-field", "off"]),
    "world_voxel": (0.05, ["--world-voxel", "0.05"]),
    "thickness": (0.3, ["--thickness", "0.3"]),
    "coarse_blend": (0.0, ["--coarse-blend", "0"]),
}


def test_every_setting_is_in_the_table():
    assert sorted(SETTING_FLAGS) == sorted(vsao.SETTINGS)


@pytest.mark.parametrize("key", sorted(SETTING_FLAGS))
def test_every_setting_matches_its_flag(renderer, cli, tmp_path, key):
    # The room at 25% of its diagonal (walls out of view, sheets, creases, a radius that reaches);
    # the default scene for the curvature threshold, which the room's flat walls never reach.
    value, flags = SETTING_FLAGS[key]
    scene, scene_flags, radius = ("default", [], None) if key == "curvature_threshold" else ("room", ["--radius", "6.7"], 6.7)
    extra = {"traversal": "steps"} if key == "steps" else {}
    ao = renderer.render(vsao.load(scene), size=(96, 64), radius=radius, **extra, **{key: value})
    png = cli_render(cli, tmp_path, [scene, "--size", "96x64", *scene_flags, *flags])
    same_16_bit(tmp_path, ao, png)
    # And the setting does something here: the image differs from the defaults', but for the
    # voxelizer, whose two variants make the same grid by design, and the history and its
    # top-up, which one frame has none of (test_a_sequence_matches_the_cli).
    base = renderer.render(vsao.load(scene), size=(96, 64), radius=radius)
    assert np.array_equal(ao, base, equal_nan=True) == (key in ("voxelizer", "history", "top_up")), key


def test_a_sequence_matches_the_cli(renderer, cli, tmp_path):
    # Four frames of the temporal preset along a 6° orbit, as `vsao render --temporal 4 --orbit 6`.
    scene = vsao.load("default")
    ao = renderer.render(scene, size=(64, 64), temporal=4, orbit=6.0)
    same_16_bit(tmp_path, ao, cli_render(cli, tmp_path, ["default", "--size", "64x64", "--temporal", "4", "--orbit", "6"]))
    first = renderer.render(scene, size=(64, 64), temporal=1)
    assert np.array_equal(first, renderer.render(scene, size=(64, 64), preset="temporal"), equal_nan=True), "frame 0 is a still image"
    assert not np.array_equal(ao, first, equal_nan=True)
    with pytest.raises(ValueError, match="`temporal` 0"):
        renderer.render(scene, size=(8, 8), temporal=0)


@pytest.mark.parametrize("method", ["vsao", "vsao-full", "ssao", "gtao", "vbao", "vbao-2layer"])
def test_every_method_matches_the_cli(renderer, cli, tmp_path, method):
    assert method in vsao.METHODS
    ao = renderer.render(vsao.load("torus"), size=(40, 40), method=method)
    same_16_bit(tmp_path, ao, cli_render(cli, tmp_path, ["torus", "--size", "40x40", "--method", method]))


def test_camera_frame_is_the_default_camera(renderer, cli, tmp_path):
    scene = vsao.load("default")
    framed = vsao.Camera.frame(scene, aspect=SIZE[0] / SIZE[1])
    assert framed.near is not None and framed.far > framed.near
    assert np.array_equal(renderer.render(scene, framed, size=SIZE), renderer.render(scene, size=SIZE), equal_nan=True)
    # Near and far given, as the CLI's flags.
    cam = vsao.Camera(eye=(0, 3, 12), target=(0, 1, 0), fov=40, near=4.0, far=30.0)
    ao = renderer.render(scene, cam, size=SIZE)
    flags = ["--eye", "0,3,12", "--target", "0,1,0", "--fov", "40", "--near", "4", "--far", "30"]
    same_16_bit(tmp_path, ao, cli_render(cli, tmp_path, ["default", "--size", f"{SIZE[0]}x{SIZE[1]}", *flags]))


def test_adapter_is_named(renderer):
    assert renderer.adapter and renderer.backend in ("vulkan", "metal", "dx12", "gl", "browserwebgpu")
    assert renderer.adapter in repr(renderer)

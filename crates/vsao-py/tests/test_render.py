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


def test_every_setting_is_a_keyword(renderer):
    values = {
        "preset": "medium",
        "bins": 96,
        "samples": 6,
        "traversal": "steps",
        "steps": 3,
        "estimator": "area",
        "depth_range": "scene",
        "voxelizer": "mask",
        "seed": 2,
        "levels": 2,
        "curvature_threshold": 0.2,
        "depth_threshold": 0.1,
        "surface_aware": False,
        "denoise": 1,
        "guard_band": 0.1,
        "world_grid": "off",
        "world_voxel": "auto",
        "thickness": 0.05,
    }
    assert sorted(values) == sorted(vsao.SETTINGS)
    scene = vsao.load("box")
    base = renderer.render(scene, size=(32, 32))
    for key, value in values.items():
        ao = renderer.render(scene, size=(32, 32), **{key: value})
        assert ao.shape == (32, 32), key
    changed = renderer.render(scene, size=(32, 32), **values)
    assert not np.array_equal(changed, base, equal_nan=True)


def test_every_method(renderer):
    scene = vsao.load("box")
    means = {m: float(np.nanmean(renderer.render(scene, size=(32, 32), method=m))) for m in vsao.METHODS}
    assert set(means) == {"vsao", "vsao-full", "ssao", "gtao", "vbao", "vbao-2layer"}
    assert all(0 < v <= 1 for v in means.values()), means


def test_adapter_is_named(renderer):
    assert renderer.adapter and renderer.backend in ("vulkan", "metal", "dx12", "gl", "browserwebgpu")
    assert renderer.adapter in repr(renderer)

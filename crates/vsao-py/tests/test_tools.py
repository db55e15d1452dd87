"""The reference, the metrics, PNG input and output, and the GIL released during long calls."""

import threading
import time

import numpy as np
import pytest

import vsao


def test_compare_metrics_by_hand():
    a = np.full((8, 8), 0.5, np.float32)
    b = a.copy()
    b[0, :4] = 0.0  # 4 of 64 pixels off by 0.5: outliers.
    b[1, 0] = np.nan  # not covered in b: left out.
    m = vsao.compare(a, b)
    assert m["pixels"] == 63
    assert m["mae"] == pytest.approx(4 * 0.5 / 63, rel=1e-6)
    assert m["bias"] == pytest.approx(4 * 0.5 / 63, rel=1e-6)
    assert m["rmse"] == pytest.approx(np.sqrt(4 * 0.25 / 63), rel=1e-6)
    assert m["outliers"] == pytest.approx(4 / 63, rel=1e-6)
    same = vsao.compare(a, a)
    assert same["mae"] == 0 and same["psnr"] is None and same["ssim"] == pytest.approx(1)
    assert set(m) == {"pixels", "mae", "rmse", "psnr", "bias", "ssim", "flip", "outliers", "p99"}


def test_png_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    ao = rng.random((5, 7)).astype(np.float32)
    ao[2, 3] = np.nan
    path = tmp_path / "ao.png"
    vsao.save_png(path, ao)
    back = vsao.read_png(path)
    assert back.shape == (5, 7) and back.dtype == np.float32
    assert np.array_equal(np.isnan(back), np.isnan(ao))
    # 16-bit levels: within half a level of what was written.
    assert np.nanmax(np.abs(back - ao)) <= 0.5 / 65535 + 1e-7
    with pytest.raises(OSError):
        vsao.save_png(tmp_path / "no" / "such" / "dir.png", ao)


def test_vsao_against_the_reference(renderer):
    # The default scene at its default radius: vsao's error against a 64-spp reference at 64²,
    # where the reference's own noise (√(v(1−v)/64) ≤ 0.0625 a pixel, averaged over thousands of
    # pixels) is far below the error the paper's point stepping makes.
    scene = vsao.load("default")
    gt = vsao.reference(scene, size=(64, 64), spp=64)
    ours = vsao.compare(renderer.render(scene, size=(64, 64)), gt)
    paper = vsao.compare(renderer.render(scene, size=(64, 64), preset="paper"), gt)
    assert ours["mae"] < paper["mae"]
    assert abs(ours["bias"]) < 0.02


def ticks_inside(call):
    """Runs `call` on another thread while this one counts, about once a millisecond: how long
    the call took and how many counts fell inside it (its first and last tenth left out). With
    the GIL held for the whole call, none would."""
    span = {}

    def timed():
        span["start"] = time.perf_counter()
        call()
        span["end"] = time.perf_counter()

    ticks = []
    worker = threading.Thread(target=timed)
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    took = span["end"] - span["start"]
    inside = [t for t in ticks if span["start"] + 0.1 * took < t < span["end"] - 0.1 * took]
    return took, len(inside)


def test_a_render_releases_the_gil(renderer):
    scene = vsao.load("default")
    renderer.render(scene, size=(192, 192))  # the first call builds what the scene needs
    took, inside = ticks_inside(lambda: renderer.render(scene, size=(192, 192)))
    assert took > 0.02 and inside >= 5, (took, inside)


def test_a_reference_releases_the_gil():
    scene = vsao.load("box")
    took, inside = ticks_inside(lambda: vsao.reference(scene, size=(256, 256), spp=128))
    assert took > 0.02 and inside >= 5, (took, inside)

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
    assert set(m) == {"pixels", "mae", "rmse", "psnr", "bias", "ssim", "flip", "outliers", "p99", "lowfreq"}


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
    with pytest.raises(ValueError, match="standard output"):
        vsao.save_png("-", ao)
    with pytest.raises(ValueError, match="over the 16384-pixel side"):
        vsao.compare(np.zeros((1, 16385), np.float32), np.zeros((1, 16385), np.float32))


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
    """Runs `call` again and again on another thread for at least 0.3 s while this one counts,
    about once a millisecond: how many counts fell inside a call (its first and last tenth left
    out). With the GIL held for the whole of each call, none would."""
    spans = []

    def timed():
        start = time.perf_counter()
        while time.perf_counter() - start < 0.3:
            t0 = time.perf_counter()
            call()
            spans.append((t0, time.perf_counter()))

    ticks = []
    worker = threading.Thread(target=timed)
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    inside = 0
    for t0, t1 in spans:
        margin = 0.1 * (t1 - t0)
        inside += sum(1 for t in ticks if t0 + margin < t < t1 - margin)
    return inside


def test_a_render_releases_the_gil(renderer):
    scene = vsao.load("default")
    renderer.render(scene, size=(192, 192))  # the first call builds what the scene needs
    inside = ticks_inside(lambda: renderer.render(scene, size=(192, 192)))
    assert inside >= 20, inside


def test_a_reference_releases_the_gil():
    scene = vsao.load("box")
    inside = ticks_inside(lambda: vsao.reference(scene, size=(256, 256), spp=128))
    assert inside >= 20, inside

"""A 512² render from Python against the same `Renderer` calls from Rust (render_speed.rs), in
one run, interleaved in rounds so that both meet the same machine load; prints the medians.

    python3 crates/vsao-py/examples/render_speed.py [SCENE] [SIDE] [ROUNDS]

Needs the extension installed (`pip install ./crates/vsao-py`) and cargo to build the Rust side.
"""

import pathlib
import statistics
import subprocess
import sys
import time

import vsao

scene_name = sys.argv[1] if len(sys.argv) > 1 else "default"
side = int(sys.argv[2]) if len(sys.argv) > 2 else 512
rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 5
FRAMES = 8  # a round's frames on each side; the first of each round is left out (warm-up)

crate = pathlib.Path(__file__).resolve().parents[1]
cargo = ["cargo", "run", "--quiet", "--release", "--manifest-path", str(crate / "Cargo.toml"), "--example", "render_speed", "--"]
subprocess.run(cargo + [scene_name, "8", "1"], check=True, capture_output=True)  # build it first

r = vsao.Renderer()
scene = vsao.load(scene_name)
py_ms, rust_ms = [], []
for _ in range(rounds):
    out = subprocess.run(cargo + [scene_name, str(side), str(FRAMES)], check=True, capture_output=True, text=True)
    rust_ms += [float(v) for v in out.stdout.split()][1:]
    times = []
    for _ in range(FRAMES):
        start = time.perf_counter()
        r.render(scene, size=(side, side))
        times.append((time.perf_counter() - start) * 1e3)
    py_ms += times[1:]
py, rust = statistics.median(py_ms), statistics.median(rust_ms)
print(f"adapter {r.adapter}, {scene_name} {side}x{side}, defaults, {len(py_ms)} frames each")
print(f"median wall ms a frame: python {py:.1f}, rust {rust:.1f}; python / rust {py / rust:.3f}")

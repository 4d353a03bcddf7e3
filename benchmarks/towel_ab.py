"""Time two versions of the towel analysis frame by frame, interleaved (A/B).

On a shared machine whose speed drifts by half within minutes, two benchmark runs one
after the other compare the moments as much as the code. Here each frame is analysed
by A, then by B, then by A again, ``RUNS`` times, and each keeps its fastest run of the
frame, so both meet the same moments; OpenCV's pipeline runs on the frame after each
run, and its fastest time is both's baseline. Two ways:

- two ``TopologyParameters`` settings in one process::

      python benchmarks/towel_ab.py settings DIR [--noisy] fold_model_budget=75 \
          fold_model_budget=50

- two source trees (each a copy of ``src``), in two worker processes taking turns::

      python benchmarks/towel_ab.py trees DIR [--noisy] OLD/src NEW/src

Run it pinned to one core (``taskset -c 0``; the workers inherit it). It prints, for A
and B, the median, 95th percentile and slowest of each frame's time over OpenCV's
pipeline on it (``bench.towel.opencv_baseline_seconds``), and the median per-frame time
ratio B / A.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

RUNS = 4


def _frames(folder: str, noisy: bool):
    """Yield ``(name, depth_m, K, grasp_pixel)`` of each sample with a depth image."""
    from garment_perception.imaging.depth import depth_to_metres
    from garment_perception.imaging.io import read_image
    from garment_perception.towel.graph import read_edge_graph

    for s in sorted(p for p in Path(folder).iterdir() if p.is_dir()):
        meta = json.loads((s / "meta.json").read_text(encoding="utf-8"))
        depth = s / ("depth_noisy_mm.png" if noisy else "depth_mm.png")
        if "camera" in meta and depth.exists():
            yield (s.name, depth_to_metres(read_image(depth)),
                   np.asarray(meta["camera"]["K"], float),
                   read_edge_graph(s / "edge_graph.json").grasp_pixel)


def _parameters(spec: str):
    """``"k=v,k=v"`` -> TopologyParameters (ints, floats, None)."""
    from garment_perception.towel.topology import TopologyParameters

    options = {}
    for item in filter(None, spec.split(",")):
        key, value = item.split("=")
        options[key] = None if value == "None" else float(value) if "." in value \
            else int(value)
    return TopologyParameters(**options)


def _timed(depth, K, grasp, params=None) -> tuple:
    """Return (analysis seconds, OpenCV baseline seconds right after it)."""
    from garment_perception.bench.towel import opencv_baseline_seconds
    from garment_perception.towel.analysis import analyse_towel

    t0 = time.perf_counter()
    analyse_towel(depth, K, grasp, params=params)
    return time.perf_counter() - t0, opencv_baseline_seconds(depth)


def _worker() -> None:
    """Answer ``folder noisy index`` lines with ``seconds baseline`` (trees mode)."""
    frames = {}
    for line in sys.stdin:
        folder, noisy, index = line.split()
        if folder not in frames:
            frames[folder] = list(_frames(folder, noisy == "1"))
            for _, depth, K, grasp in frames[folder][:3]:  # load the compiled kernels
                _timed(depth, K, grasp)
        _, depth, K, grasp = frames[folder][int(index)]
        print(*_timed(depth, K, grasp), flush=True)


def _report(names: list, ratios: np.ndarray, seconds: np.ndarray) -> None:
    for name, r in zip(names, ratios, strict=True):
        print(f"{name}: ratio to OpenCV's pipeline median {np.median(r):.1f}, 95th "
              f"percentile {np.percentile(r, 95):.1f}, slowest {r.max():.1f}")
    slow = seconds[0] >= np.percentile(seconds[0], 90)  # A's slowest tenth
    print(f"B / A per frame: median {np.median(seconds[1] / seconds[0]):.3f} over "
          f"{seconds.shape[1]} frames; on A's slowest tenth, B takes "
          f"{seconds[1, slow].sum() / seconds[0, slow].sum():.3f} of A's time")


def main(mode: str, folder: str, a: str, b: str, noisy: bool) -> None:
    """Time A and B on every frame of ``folder``, interleaved, and print the summary."""
    if mode == "settings":
        settings = [_parameters(a), _parameters(b)]
        frames = list(_frames(folder, noisy))
        for _, depth, K, grasp in frames[:3]:
            _timed(depth, K, grasp)

        def run(i, k):
            return _timed(*frames[k][1:], params=settings[i])
    elif mode == "trees":
        workers = [subprocess.Popen([sys.executable, __file__, "worker"], text=True,
                                    stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                    env={**os.environ, "PYTHONPATH": tree})
                   for tree in (a, b)]
        frames = list(_frames(folder, noisy))

        def run(i, k):
            workers[i].stdin.write(f"{folder} {int(noisy)} {k}\n")
            workers[i].stdin.flush()
            return tuple(map(float, workers[i].stdout.readline().split()))
    else:
        raise SystemExit(f"unknown mode {mode!r}: settings or trees")
    best = np.full((2, len(frames)), np.inf)
    baseline = np.full(len(frames), np.inf)  # one for both: their ratios differ by A, B
    for k in range(len(frames)):
        for _ in range(RUNS):
            for i in (0, 1):
                seconds, base = run(i, k)
                best[i, k] = min(best[i, k], seconds)
                baseline[k] = min(baseline[k], base)
    _report([f"A ({a})", f"B ({b})"], best / baseline, best)


if __name__ == "__main__":
    if sys.argv[1:] == ["worker"]:
        _worker()
    else:
        args = [x for x in sys.argv[1:] if x != "--noisy"]
        main(*args[:4], noisy="--noisy" in sys.argv)

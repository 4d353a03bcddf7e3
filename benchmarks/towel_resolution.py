"""The towel analysis on depth images larger than VGA (needs the simulated towels' gt.npz).

Each simulated towel's mesh is rendered again at ``SCALE`` times the resolution (the
intrinsics scaled to match) and analysed at every pixel and at the working resolution
(``analyse_towel``'s default). Run
``python benchmarks/towel_resolution.py TOWELS [SCALE]``; it prints one line per setting.
"""

import sys
import time

import numpy as np

from garment_perception.bench.towel import corner_held_towels, neighbour_corners
from garment_perception.errors import GarmentPerceptionError
from garment_perception.imaging.depth import depth_to_metres
from garment_perception.sim.render import depth_to_millimetres, render
from garment_perception.towel import analyse_towel


def main(folder: str, scale: int = 2) -> None:
    """Print, per setting, the first-grasp rate within 5 cm and the median time."""
    settings = {"every pixel": None, "working resolution (default)": 640}
    hits = {name: 0 for name in settings}
    times = {name: [] for name in settings}
    n = 0
    for _, meta, truth, gt in corner_held_towels(folder):
        K = gt["K"].copy()
        K[:2] *= scale
        K[:2, 2] += (scale - 1) / 2  # the same pixel centres
        r = render(gt["vertices"], gt["triangles"], K, width=640 * scale,
                   height=480 * scale, camera_from_world=gt["camera_from_world"])
        depth = depth_to_metres(depth_to_millimetres(r.depth))
        grasp = (truth.grasp_pixel + 0.5) * scale - 0.5
        corners = [xyz for _, xyz, _ in neighbour_corners(meta)]
        n += 1
        for name, width in settings.items():
            t = time.perf_counter()
            try:
                a = analyse_towel(depth, K, grasp, working_width=width)
            except GarmentPerceptionError as exc:  # a miss
                print(f"{name}: {exc}")
                continue
            finally:
                times[name].append(time.perf_counter() - t)
            point = a.proposals[0].point
            hits[name] += point is not None and min(
                np.linalg.norm(point - c) for c in corners) <= 0.05
    for name in settings:
        print(f"{640 * scale} x {480 * scale}, {name}: first grasp within 5 cm "
              f"{hits[name]}/{n} ({100 * hits[name] / n:.1f} %), "
              f"{1000 * np.median(times[name]):.1f} ms per frame")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 2)

"""The towel analysis with the camera rolled about its optical axis (needs gt.npz).

The analysis reads "lowest" and "vertical" in the image. Each simulated towel is
rendered again from its camera turned by ``ROLL`` degrees about the line of sight (to
alternate sides), with the ground truth turned to match, and analysed with and without
the world's up direction given (``analyse_towel(up=)``). Run
``python benchmarks/towel_roll.py TOWELS [ROLL ...]``; it prints one line per roll and
setting.
"""

import json
import sys

import numpy as np

from garment_perception.bench.towel import corner_held_towels, score_scene
from garment_perception.imaging.depth import depth_to_metres
from garment_perception.sim.render import depth_to_millimetres, render


def rolled_scene(gt, meta, truth, degrees: float):
    """Return the rolled view's depth, ground-truth graph, metadata and camera-frame up."""
    a = np.radians(degrees)
    R = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0, 0, 1]])
    T = np.asarray(gt["camera_from_world"], dtype=np.float64).copy()
    T[:3] = R @ T[:3]
    depth = render(gt["vertices"], gt["triangles"], gt["K"], camera_from_world=T).depth
    # about the principal point, as the simulated camera's pixels are square
    c = np.asarray(gt["K"])[:2, 2]
    A = np.hstack([R[:2, :2], (c - R[:2, :2] @ c)[:, None]])
    graph = truth.transformed(A)
    turned = json.loads(json.dumps(meta))
    turned["camera"]["camera_from_world"] = T.tolist()
    return (depth_to_metres(depth_to_millimetres(depth)), graph, turned,
            T[:3, :3] @ [0.0, 0.0, 1.0])


def main(folder: str, rolls=(0.0, 10.0, 30.0)) -> None:
    """Print, per roll and setting, the sides at L right and the first grasp within 5 cm."""
    counts = {(r, given): np.zeros(2, int) for r in rolls for given in (False, True)}
    n = 0
    for sample, meta, truth, gt in corner_held_towels(folder):
        n += 1
        for roll in rolls:
            depth, graph, turned, up = rolled_scene(gt, meta, truth, roll * (-1) ** n)
            for given in (False, True):
                hits = score_scene(depth, graph, turned, depth, up=up if given else None,
                                   label=f"{sample.name}, roll {roll}, up given {given}")
                counts[roll, given] += hits
    for (roll, given), (topo, grasp) in counts.items():
        print(f"roll {roll:g} deg, up {'given' if given else 'not given'}: sides at L "
              f"right {topo}/{n}, first grasp within 5 cm {grasp}/{n} "
              f"({100 * grasp / n:.1f} %)")


if __name__ == "__main__":
    main(sys.argv[1], tuple(float(v) for v in sys.argv[2:]) or (0.0, 10.0, 30.0))

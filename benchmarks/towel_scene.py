"""The towel analysis in a fuller scene (needs the simulated towels' gt.npz).

The simulator renders the towel alone; a real depth image also shows the gripper that
holds it, the arm behind the gripper, and whatever stands behind the towel. Each
simulated towel is rendered again

- with a gripper (a 4 x 3 x 10 cm box round the grasp point) and an arm (a 7 x 7 x 45 cm
  box rising from the gripper, straight up or leaning 45 degrees to alternate sides), or
- with a wall (a plane facing the camera) 5, 10 or 30 cm behind the towel's farthest
  point,

and analysed with the grasp pixel given, as a robot knows it from its kinematics: with
the default mask (``towel.edges.segment_towel``) and with the whole nearest depth band
as the towel. Run
``python benchmarks/towel_scene.py TOWELS [--noisy]``; it prints one line per scene and
mask (``--noisy``: the scene through the simulator's sensor-noise model).
"""

import sys

import numpy as np

from garment_perception.bench.towel import corner_held_towels, score_scene
from garment_perception.errors import GarmentPerceptionError
from garment_perception.imaging.depth import depth_band_mask, depth_to_metres
from garment_perception.sim.camera import structured_light_noise
from garment_perception.sim.render import depth_to_millimetres, render

# a unit cube's 8 corners and 12 triangles
_CUBE = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (0, 1)])
_FACES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                   [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
SCENES = {"towel alone": None, "arm straight up": ("arm", 0.0),
          "arm leaning 45 deg": ("arm", np.pi / 4), "wall 5 cm behind": ("wall", 0.05),
          "wall 10 cm behind": ("wall", 0.10), "wall 30 cm behind": ("wall", 0.30)}


def box(base, size, tilt: float = 0.0):
    """Return the vertices and triangles of a box standing on ``base`` (world, z up).

    ``size`` is (x, y, z) metres; the box leans by ``tilt`` radians about the y axis.
    """
    v = _CUBE * np.asarray(size, float)
    c, s = np.cos(tilt), np.sin(tilt)
    v = v @ np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]]).T
    return v + np.asarray(base, float), _FACES.copy()


def robot(grasp_xyz, tilt: float):
    """Return the gripper and arm meshes for a towel held at ``grasp_xyz``."""
    gripper_v, gripper_t = box(np.asarray(grasp_xyz) - [0, 0, 0.02], (0.04, 0.03, 0.10))
    arm_v, arm_t = box(np.asarray(grasp_xyz) + [0, 0, 0.08], (0.07, 0.07, 0.45), tilt)
    return np.vstack([gripper_v, arm_v]), np.vstack([gripper_t, arm_t + len(gripper_v)])


def scene_depth(gt, meta, scene, n: int) -> np.ndarray:
    """Render one scene's exact depth (metres, NaN for no return)."""
    v, t = gt["vertices"], gt["triangles"]
    if scene is not None and scene[0] == "arm":
        held = meta["grippers"][meta["steps"][-1]["gripper"]]["xyz"]
        rv, rt = robot(held, scene[1] * (-1) ** n)  # alternate the side it leans to
        v, t = np.vstack([v, rv]), np.vstack([t, rt + len(v)])
    depth = render(v, t, gt["K"], camera_from_world=gt["camera_from_world"]).depth
    if scene is not None and scene[0] == "wall":
        depth = np.where(np.isfinite(depth), depth, np.nanmax(depth) + scene[1])
    return depth


def main(folder: str, noisy: bool = False) -> None:
    """Print, per scene and mask, the sides at L right and the first grasp within 5 cm."""
    masks = ("default", "whole depth band")
    counts = {(scene, how): np.zeros(2, int) for scene in SCENES for how in masks}
    n = 0
    for sample, meta, truth, gt in corner_held_towels(folder):
        n += 1
        exact = depth_to_metres(depth_to_millimetres(scene_depth(gt, meta, None, n)))
        for name, scene in SCENES.items():
            depth = scene_depth(gt, meta, scene, n)
            if noisy:
                depth = structured_light_noise(depth, gt["K"],
                                               rng=np.random.default_rng(n))
            depth = depth_to_metres(depth_to_millimetres(depth))
            for how in masks:
                label = f"{sample.name}, {name}, {how}"
                try:
                    mask = depth_band_mask(depth) if how == "whole depth band" else None
                except GarmentPerceptionError as exc:  # a miss, and said
                    print(f"{label}: {exc}")
                    continue
                hits = score_scene(depth, truth, meta, exact, mask=mask, label=label)
                counts[name, how] += hits
    for (name, how), (topo, grasp) in counts.items():
        print(f"{name}, mask {how}: sides at L right {topo}/{n}, first grasp within "
              f"5 cm {grasp}/{n} ({100 * grasp / n:.1f} %)")


if __name__ == "__main__":
    main(sys.argv[1], "--noisy" in sys.argv[2:])

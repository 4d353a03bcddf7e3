"""Scenes built by geometry alone (no physics engine), with known answers."""

import numpy as np

from garment_perception.sim import rectangle_mesh
from garment_perception.sim.camera import XTION_K, Camera
from garment_perception.sim.scene import Scene


def folded_towel(fold_x=0.1, flat=False):
    """A 0.4 x 0.3 m towel facing the camera 1 m away; the part right of ``fold_x`` is
    folded over towards the camera (unless ``flat``)."""
    rest, tri, uv = rectangle_mesh(0.4, 0.3, nx=8, ny=6)
    v = rest.copy()
    v[:, :2] -= [0.2, 0.15]
    v[:, 2] = 1.0
    if not flat:
        flap = v[:, 0] > fold_x + 1e-9
        v[flap, 0] = 2 * fold_x - v[flap, 0]
        v[flap, 2] = 0.99
    landmarks = {f"corner_u{int(u)}v{int(w)}": int(np.flatnonzero((uv == [u, w]).all(1))[0])
                 for u in (0, 1) for w in (0, 1)}
    return Scene(scenario="towel-corner", garment="towel", vertices=v, rest=rest,
                 triangles=tri, uv=uv, panel=np.zeros(len(tri), np.int8),
                 camera=Camera(XTION_K.copy(), np.eye(4)), landmarks=landmarks,
                 grippers={"right": [landmarks["corner_u0v0"]]}, params={"seed": 0})

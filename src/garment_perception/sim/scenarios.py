"""The simulated scenes: what the robot does to the cloth before the camera looks.

Each scenario takes a seed and returns a :class:`Scene` (the settled mesh, its pattern
coordinates, grippers, landmarks, camera and history). Only this module and
:mod:`~garment_perception.sim.cloth` need the physics engine (folded scenes, made by
exact geometry, are in :mod:`~garment_perception.sim.flat`).
"""

from __future__ import annotations

import numpy as np

from garment_perception.errors import SimulationError
from garment_perception.sim.camera import XTION_K, Camera, look_at
from garment_perception.sim.cloth import ClothSimulation
from garment_perception.sim.meshes import rectangle_mesh
from garment_perception.sim.scene import (
    GARMENTS,
    Material,
    Scene,
    corner_landmarks,
    garment_pattern,
)

__all__ = ["simulate_towel", "simulate_lowest_point"]

SPEED = 0.3  # m/s, lifting a flat cloth
GARMENT_STRAIN_LIMIT = 0.35
FALL_DAMPING = 8.0  # 1/s, air damping while the cloth falls around a new pinch
TABLE_Z = 0.8  # where a cloth lies before it is picked up, metres
CELL = 0.035  # towel mesh size, metres: the cost grows with the vertex count


def _crumple(xy, rng, amplitude):
    """Draw a smooth random height field over the flat cloth (varies how it drapes)."""
    z = np.zeros(len(xy))
    for _ in range(3):
        k = rng.normal(0, 8.0, 2)
        z += rng.uniform(0, amplitude) * np.sin(xy @ k + rng.uniform(0, 2 * np.pi))
    return z


def _hanging_camera(points, rng, *, grasp):
    """Face the hanging cloth: look along its thinnest horizontal direction."""
    centre = points.mean(axis=0)
    xy = points[:, :2] - centre[:2]
    _, vecs = np.linalg.eigh(xy.T @ xy)
    view = np.append(vecs[:, 0], 0.0)  # horizontal direction of least spread
    yaw = np.radians(rng.uniform(-10, 10)) + (np.pi if rng.random() < 0.5 else 0.0)
    c, s = np.cos(yaw), np.sin(yaw)
    view = np.array([c * view[0] - s * view[1], s * view[0] + c * view[1], 0.0])
    height = np.ptp(points[:, 2]) + 0.1
    distance = float(np.clip(XTION_K[1, 1] * height / (0.8 * 480), 0.8, 2.0))
    target = np.array([centre[0], centre[1], (grasp[2] + points[:, 2].min()) / 2])
    eye = target - distance * view
    return Camera(XTION_K.copy(), look_at(eye, target))


def _hanging_length(sim):
    q = sim.positions
    top = max(g.position[2] for g in sim.grippers.values())
    return float(top - q[:, 2].min())


def _rest(sim, seconds, strict):
    """Settle; an intermediate step may go on unsettled (noted) when not ``strict``."""
    try:
        sim.settle(max_seconds=seconds)
        return True
    except SimulationError:
        if strict:
            raise
        return False


def _lift_clear(sim, name, *, settle=5.0, strict=True, close=False, air_damping=None):
    """Lift a gripper until the cloth hangs free, then let it settle.

    With ``close``, the gripper is a one-vertex pinch while it lifts (the cloth turns
    about it) and closes on a patch at the top.
    """
    q = sim.positions
    reach = np.ptp(sim.rest, axis=0).max() * 1.2 + 0.1
    top = sim.grippers[name].position
    sim.move({name: top + [0.0, 0.0, max(0.0, q[:, 2].min() + reach - top[2])]}, speed=SPEED,
             air_damping=air_damping)
    if close:
        sim.grasp(name, sim.grippers[name].position)
    return _rest(sim, settle, strict)


def _regrasp_lowest(sim, holder, free, *, fall=1.5, settle=8.0, strict=True,
                    lift_damping=None):
    """Hand over to the lowest point: pinch it, let go at the top, lift it.

    Moving either gripper while the other holds drags one of them through the layers
    (the engine then tears the cloth at the gripper, seen in every trial); letting go
    lets the cloth fall around the pinch under gravity, in strong air damping so it does
    not plough through itself. The pinch is one vertex while the cloth turns over
    about it, then the gripper closes on a patch.

    Returns
    -------
    lowest : int
        The vertex regrasped.
    settled : bool
        Whether the cloth came to rest in ``settle`` seconds (always True when
        ``strict``, which raises otherwise).
    """
    q = sim.positions
    lowest = int(np.argmin(q[:, 2]))
    top = sim.grippers[holder].position.copy()
    sim.grasp(free, q[lowest], radius=0.0)
    sim.release(holder)
    sim.run(fall, air_damping=FALL_DAMPING)
    sim.move({free: [q[lowest, 0], q[lowest, 1], top[2]]}, speed=SPEED,
             air_damping=lift_damping)
    # the gripper closes firmly: held by one vertex, the cloth would keep turning about it
    sim.grasp(free, sim.grippers[free].position)
    # longer than after the first lift: a regrasped cloth often creeps for a while, and
    # three more seconds cost less than resimulating the sample
    return lowest, _rest(sim, settle, strict)


def simulate_towel(seed: int, *, variant: str | None = None, cell: float = CELL) -> Scene:
    """Simulate a towel picked up and hanging from one gripper.

    Parameters
    ----------
    seed : int
        Draws size, aspect ratio, material, the grasp and the camera.
    variant : {"corner", "regrasp"}, optional
        ``"corner"``: picked up by a corner. ``"regrasp"``: picked up at a random point,
        then regrasped at its lowest point (as the report's robot does). Drawn when None.
    cell : float
        Mesh cell size, metres.

    Returns
    -------
    Scene
    """
    rng = np.random.default_rng(seed)
    coin = rng.random()  # drawn even when the variant is given, so seeds stay aligned
    variant = variant or ("corner" if coin < 0.5 else "regrasp")
    length = rng.uniform(0.4, 0.65)
    aspect = rng.uniform(1.0, 2.0)
    width, height = length, length / aspect
    nx, ny = max(4, round(width / cell)), max(3, round(height / cell))
    rest, triangles, uv = rectangle_mesh(width, height, nx=nx, ny=ny)
    material = Material.sample(rng, kind="towel")
    start = rest.copy()
    start[:, 2] = TABLE_Z + _crumple(rest[:, :2], rng, 0.01)
    corners = corner_landmarks(uv)
    sim = ClothSimulation(rest, triangles, material, start=start)
    steps = []
    if variant == "corner":
        first = corners[list(corners)[int(rng.integers(4))]]
    else:
        first = int(rng.integers(len(rest)))
    sim.grasp("right", start[first])
    _lift_clear(sim, "right")
    steps.append({"action": "grasp", "gripper": "right", "vertex": first,
                  "uv": uv[first].tolist(), "length": _hanging_length(sim)})
    holder = "right"
    if variant == "regrasp":
        lowest, _ = _regrasp_lowest(sim, "right", "left")
        holder = "left"
        steps.append({"action": "regrasp-lowest", "gripper": "left", "vertex": lowest,
                      "uv": uv[lowest].tolist(), "length": _hanging_length(sim)})
    sim.check_final()
    q = sim.positions
    camera = _hanging_camera(q, rng, grasp=sim.grippers[holder].position)
    return Scene(
        scenario=f"towel-{variant}", garment="towel", vertices=q, rest=rest,
        triangles=triangles, uv=uv, panel=np.zeros(len(triangles), np.int8), camera=camera,
        landmarks=corners, grippers={n: g.vertices.tolist() for n, g in sim.grippers.items()},
        params={"seed": seed, "width": width, "height": height, "nx": nx, "ny": ny,
                "material": material.to_dict()},
        steps=steps, timings=dict(sim.timings), max_strain=sim.max_strain(),
        grip_free_strain=sim.max_strain(away_from_grippers=True))


def simulate_lowest_point(seed: int, *, garment: str | None = None,
                          max_regrasps: int = 3, spacing: float = 0.05) -> Scene:
    """Simulate the lowest-point sequence on a garment, then spread it between two grippers.

    Grasp anywhere, regrasp the lowest point until the hanging length stops growing,
    then spread two grippers.

    Parameters
    ----------
    seed : int
        Draws the garment, its proportions, material and first grasp.
    garment : str, optional
        One of :data:`GARMENTS`; drawn when None.
    max_regrasps : int
        Stop after this many regrasps even if the length still grows.
    spacing : float
        Triangle size of the garment mesh, metres.

    Returns
    -------
    Scene
        The final, two-gripper state; ``steps`` holds the hanging length after each
        (re)grasp and the last single-gripper state's vertex positions.
    """
    rng = np.random.default_rng(seed)
    garment = garment or GARMENTS[int(rng.integers(len(GARMENTS)))]
    rest, triangles, uv, panel, landmarks, outline = garment_pattern(garment, rng, spacing)
    start = rest + [0.0, 0.0, TABLE_Z]
    start[:, 2] += _crumple(rest[:, :2], rng, 0.01)
    material = Material.sample(rng, kind="garment")
    # a looser stretch bound than for towels: lifting a garment's pinched lowest point
    # stretched the edges beside the pinch by 27 to 29 % in the two trials we looked at
    sim = ClothSimulation(rest, triangles, material, start=start,
                          strain_limit=GARMENT_STRAIN_LIMIT)
    # from above, as a robot does: a vertex of the front panel (on top); pulling a back
    # panel vertex up drags it through the front panel
    top_layer = np.unique(triangles[panel == 0])
    first = int(top_layer[rng.integers(len(top_layer))])
    grippers = ["right", "left"]
    # a pinch first: with a rigid patch, 6 attempts of 10 stretched beyond the bound at
    # the patch's border while lifting the garment from flat
    sim.grasp("right", start[first], radius=0.0)
    # garments cost about four times a towel per frame (two panels in contact
    # everywhere): intermediate steps settle for at most 3 s and go on if still creeping
    # and strong damping while lifting: with no table under it the rest of the garment
    # drops and yanks the pinch (the table is left out: it costs contacts every step)
    settled = _lift_clear(sim, "right", settle=3.0, strict=False, close=True,
                          air_damping=FALL_DAMPING)
    steps = [{"action": "grasp", "gripper": "right", "vertex": first,
              "uv": uv[first].tolist(), "length": _hanging_length(sim), "settled": settled,
              "vertices": sim.positions}]
    holder = 0
    for _ in range(max_regrasps):
        free = 1 - holder
        lowest, settled = _regrasp_lowest(sim, grippers[holder], grippers[free], fall=1.0,
                                          settle=3.0, strict=False,
                                          lift_damping=FALL_DAMPING)
        holder = free
        steps.append({"action": "regrasp-lowest", "gripper": grippers[holder],
                      "vertex": lowest, "uv": uv[lowest].tolist(),
                      "length": _hanging_length(sim), "settled": settled,
                      "vertices": sim.positions})
        if steps[-1]["length"] - steps[-2]["length"] < 0.01:
            break
    # spread: the other gripper takes the lowest point and pulls it out sideways
    length = steps[-1]["length"]
    q = sim.positions
    top = sim.grippers[grippers[holder]].vertices[0]
    lowest = int(np.argmin(q[:, 2]))
    span = min(length, 0.95 * float(np.linalg.norm(rest[top] - rest[lowest])))
    free = grippers[1 - holder]
    sim.grasp(free, q[lowest], radius=0.0)  # a pinch, free to turn, as in a handover
    side = np.array([0.0, 1.0 if holder == 0 else -1.0, 0.0])
    sim.move({free: sim.grippers[grippers[holder]].position + side * span}, speed=SPEED)
    sim.grasp(free, sim.grippers[free].position)
    sim.settle(max_seconds=5.0)
    steps.append({"action": "spread", "gripper": free, "vertex": lowest,
                  "uv": uv[lowest].tolist(), "span": span, "length": _hanging_length(sim)})
    sim.check_final()
    q = sim.positions
    grasp = sim.grippers[grippers[holder]].position
    camera = _hanging_camera(q, rng, grasp=grasp)
    return Scene(
        scenario="lowest-point", garment=garment, vertices=q, rest=rest, triangles=triangles,
        uv=uv, panel=panel, camera=camera, landmarks=landmarks,
        grippers={n: g.vertices.tolist() for n, g in sim.grippers.items()},
        params={"seed": seed, "outline": outline.tolist(), "spacing": spacing,
                "material": material.to_dict()},
        steps=steps, timings=dict(sim.timings), max_strain=sim.max_strain(),
        grip_free_strain=sim.max_strain(away_from_grippers=True))

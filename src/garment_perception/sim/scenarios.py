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
# VBD iterations per substep for garments: with 5, a garment hung by a long sleeve's cuff
# stretched the edges beside the gripper by 36-64 % (the solver had not carried the load
# along the thin sleeve; fabric itself would stretch by a fraction of a percent)
GARMENT_ITERATIONS = 12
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


def _hang_from_table(rest, triangles, material, start, held, *, span=None,
                     settle=3.0, strict=False, iterations=GARMENT_ITERATIONS):
    """Pick a garment up from the table by one or two of its vertices and let it hang.

    Each gripper closes on a small patch around its vertex (both panels where they are
    sewn) and rises above the table; with two grippers, they end ``span`` apart at the
    same height, along the line that joined them on the table.

    Returns
    -------
    sim : ClothSimulation
    settled : bool
    """
    sim = ClothSimulation(rest, triangles, material, start=start, table=True,
                          strain_limit=GARMENT_STRAIN_LIMIT, iterations=iterations)
    names = ["right", "left"][:len(held)]
    for name, v in zip(names, held, strict=True):
        sim.grasp(name, start[v])
    reach = np.ptp(rest, axis=0).max() * 1.2 + 0.1
    flat = start[list(held)]
    targets = {names[0]: flat[0] + [0.0, 0.0, reach]}
    if len(held) == 2:
        centre, along = flat.mean(axis=0), flat[1] - flat[0]
        along = along / np.linalg.norm(along)
        targets = {names[0]: centre - along * span / 2 + [0.0, 0.0, reach],
                   names[1]: centre + along * span / 2 + [0.0, 0.0, reach]}
        targets = {n: [t[0], t[1], reach] for n, t in targets.items()}
    sim.move(targets, speed=SPEED)
    sim.table_contact = False  # it hangs clear: the table costs a contact query per substep
    return sim, _rest(sim, settle, strict)


def simulate_lowest_point(seed: int, *, garment: str | None = None,
                          max_regrasps: int = 3, spacing: float = 0.05,
                          iterations: int = GARMENT_ITERATIONS) -> Scene:
    """Simulate the lowest-point sequence on a garment, then spread it between two grippers.

    Grasp anywhere, regrasp the lowest point until the hanging length stops growing,
    then hold the top and the lowest point ``min(L, distance on the pattern)`` apart.

    Each (re)grasp is simulated as a fresh pick-up of the new grasp point from the
    garment lying flat on the table: the hanging shape is taken to depend on the grasp
    point alone, the assumption of Cusumano-Towner et al.'s (2011) and Kita et al.'s
    hanging models. A dynamic handover (let go at the top while holding the lowest
    point) works for towels here but not for garments: the released garment falls over
    the kinematic pinch and, lifted, the pinch pulls through the layers draped on it
    (edges at the pinch stretched 145-1190 % in all four trials).

    Parameters
    ----------
    seed : int
        Draws the garment, its proportions, material, placement and first grasp.
    garment : str, optional
        One of :data:`GARMENTS`; drawn when None.
    max_regrasps : int
        Stop after this many regrasps even if the length still grows.
    spacing : float
        Triangle size of the garment mesh, metres.
    iterations : int
        VBD iterations per substep (the cost grows with them).

    Returns
    -------
    Scene
        The final, two-gripper state; ``steps`` holds the hanging length after each
        (re)grasp and each single-gripper state's vertex positions.
    """
    rng = np.random.default_rng(seed)
    garment = garment or GARMENTS[int(rng.integers(len(GARMENTS)))]
    rest, triangles, uv, panel, landmarks, outline = garment_pattern(garment, rng, spacing)
    bumps = _crumple(rest[:, :2], rng, 0.01)
    start = rest.copy()  # on the table; the panels keep their gap (coinciding layers
    start[:, 2] += bumps - bumps.min() - rest[:, 2].min() + 0.006  # lock in the solver)
    material = Material.sample(rng, kind="garment")
    # from above, as a robot does: a vertex of the front panel (on top)
    top_layer = np.unique(triangles[panel == 0])
    grasp = int(top_layer[rng.integers(len(top_layer))])
    steps, timings = [], {"build": 0.0, "simulate": 0.0}
    for k in range(max_regrasps + 1):
        sim, settled = _hang_from_table(rest, triangles, material, start, [grasp],
                                        iterations=iterations)
        for key in timings:
            timings[key] += sim.timings[key]
        grip = sim.grippers["right"].position
        steps.append({"action": "grasp" if k == 0 else "regrasp-lowest", "gripper": "right",
                      "vertex": grasp, "uv": uv[grasp].tolist(),
                      "length": _hanging_length(sim), "settled": settled,
                      "vertices": sim.positions, "gripper_point": grip.tolist(),
                      # each state is framed by its own camera (a garment held by its
                      # lowest point hangs longer than when spread); its own generator
                      # leaves the draws of the final scene as they were
                      "camera": _hanging_camera(sim.positions, np.random.default_rng([seed, k]),
                                                grasp=grip)})
        if k and steps[-1]["length"] - steps[-2]["length"] < 0.01:
            break
        lowest = int(np.argmin(sim.positions[:, 2]))
        if lowest == grasp:  # cannot happen for a hanging cloth, but never loop on it
            break
        grasp = lowest
    length = steps[-1]["length"]
    top = steps[-1]["vertex"]
    lowest = int(np.argmin(steps[-1]["vertices"][:, 2]))
    span = min(length, 0.95 * float(np.linalg.norm(rest[top] - rest[lowest])))
    sim, _ = _hang_from_table(rest, triangles, material, start, [top, lowest], span=span,
                              settle=5.0, strict=True, iterations=iterations)
    for key in timings:
        timings[key] += sim.timings[key]
    steps.append({"action": "spread", "gripper": "left", "vertex": lowest,
                  "uv": uv[lowest].tolist(), "span": span, "length": _hanging_length(sim)})
    sim.check_final()
    q = sim.positions
    camera = _hanging_camera(q, rng, grasp=sim.grippers["right"].position)
    return Scene(
        scenario="lowest-point", garment=garment, vertices=q, rest=rest, triangles=triangles,
        uv=uv, panel=panel, camera=camera, landmarks=landmarks,
        grippers={n: g.vertices.tolist() for n, g in sim.grippers.items()},
        params={"seed": seed, "outline": outline.tolist(), "spacing": spacing,
                "iterations": iterations, "material": material.to_dict()},
        steps=steps, timings=timings, max_strain=sim.max_strain(),
        grip_free_strain=sim.max_strain(away_from_grippers=True))

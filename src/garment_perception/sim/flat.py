"""Garments and towels lying flat on a table, folded along known axes, by exact geometry.

The fold is made exactly: the part beyond the axis is reflected over it, one cloth
thickness higher, as the report's virtual folds are. No physics engine is needed; with
``relax_seconds > 0`` the engine (``[sim]`` extra) lets the folded cloth settle on the
table, which adds wrinkles and costs about a minute per second simulated.
"""

from __future__ import annotations

import numpy as np

from garment_perception.sim.camera import XTION_K, Camera, look_at
from garment_perception.sim.meshes import rectangle_mesh
from garment_perception.sim.scene import (
    GARMENTS,
    Material,
    Scene,
    corner_landmarks,
    garment_pattern,
)

__all__ = ["fold_line", "simulate_folded"]


def _top_camera(points, rng):
    """Look down at a cloth on the table from 0.9 to 2 m, slightly tilted."""
    centre = points.mean(axis=0)
    extent = np.ptp(points[:, :2], axis=0).max() + 0.1
    height = float(np.clip(XTION_K[0, 0] * extent / (0.8 * 480), 0.9, 2.0))
    tilt = rng.normal(0, 0.05, 2)
    eye = centre + [tilt[0], tilt[1], height]
    yaw = rng.uniform(0, 2 * np.pi)
    return Camera(XTION_K.copy(), look_at(eye, centre, up=(np.cos(yaw), np.sin(yaw), 0.0)))


def fold_line(points2d, rng: np.random.Generator) -> tuple[float, float]:
    """Draw a line across the flat cloth leaving 20 to 50 % of the vertices on one side.

    Parameters
    ----------
    points2d : ndarray of shape (N, 2)
        The cloth's vertices in the table plane.
    rng : numpy.random.Generator
        Source of the draw.

    Returns
    -------
    theta, rho : float
        The line ``x cos(theta) + y sin(theta) = rho``; the side where the left side
        is larger is the one folded over.
    """
    centre = points2d.mean(axis=0)
    for _ in range(100):
        theta = rng.uniform(0, np.pi)
        normal = np.array([np.cos(theta), np.sin(theta)])
        proj = points2d @ normal
        rho = float(np.quantile(proj, rng.uniform(0.55, 0.8)))
        share = (proj > rho).mean()
        if 0.2 <= share <= 0.5:
            return theta, rho
    return 0.0, float(centre[0])  # pragma: no cover - 100 failed draws


def simulate_folded(seed: int, *, garment: str | None = None, folds: int | None = None,
                    spacing: float = 0.03, thickness: float = 0.004,
                    relax_seconds: float = 0.0) -> Scene:
    """Lay a garment (or towel) flat on the table and fold it once or twice.

    Parameters
    ----------
    seed : int
        Draws the garment, its size, the fold axes and the camera.
    garment : str, optional
        ``"towel"`` or one of :data:`~garment_perception.sim.scene.GARMENTS`; drawn when
        None.
    folds : {1, 2}, optional
        Number of folds; drawn (one fold in two of three scenes) when None.
    spacing : float
        Triangle size, metres.
    thickness : float
        Cloth thickness, metres (the height of each layer above the one below).
    relax_seconds : float
        Let the engine settle the folded cloth on the table this long (0: exact folds).

    Returns
    -------
    Scene
        ``fold_axis`` lists each fold as ``theta, rho`` in metres in the table plane
        (``x cos(theta) + y sin(theta) = rho``; the part where the left side is larger
        was folded over), the first on the flat pattern, each later one on the cloth as
        the folds before it left it.

    Examples
    --------
    >>> scene = simulate_folded(3, garment="towel", folds=1)
    >>> scene.scenario, len(scene.fold_axis), bool(scene.vertices[:, 2].max() > 0.004)
    ('folded', 1, True)
    """
    rng = np.random.default_rng(seed)
    kinds = ("towel",) + GARMENTS
    garment = garment or kinds[int(rng.integers(len(kinds)))]
    folds = folds or (1 if rng.random() < 2 / 3 else 2)
    if folds not in (1, 2):
        raise ValueError(f"folds must be 1 or 2, got {folds!r}")
    if garment == "towel":
        length = rng.uniform(0.4, 0.75)
        width, height = length, length / rng.uniform(1.0, 2.0)
        rest, triangles, uv = rectangle_mesh(width, height, nx=max(8, round(width / spacing)),
                                             ny=max(6, round(height / spacing)))
        rest[:, :2] -= [width / 2, height / 2]
        panel = np.zeros(len(triangles), np.int8)
        landmarks = corner_landmarks(uv)
        params = {"width": width, "height": height}
    elif garment in GARMENTS:
        rest, triangles, uv, panel, landmarks, outline = garment_pattern(garment, rng, spacing)
        params = {"outline": outline.tolist()}
    else:
        raise ValueError(f"garment must be 'towel' or one of {GARMENTS}, got {garment!r}")
    material = Material.sample(rng, kind="towel" if garment == "towel" else "garment")
    placed = rest.copy()
    placed[:, 2] += thickness - placed[:, 2].min()
    axes = []
    for _ in range(folds):
        theta, rho = fold_line(placed[:, :2], rng)
        normal = np.array([np.cos(theta), np.sin(theta)])
        side = placed[:, :2] @ normal - rho
        moving = side > 0
        top = placed[:, 2].max()
        placed[moving, :2] -= 2 * side[moving, None] * normal
        placed[moving, 2] = 2 * top + 2 * thickness - placed[moving, 2]
        axes.append({"theta": float(theta), "rho": float(rho),
                     "vertices_moved": int(moving.sum())})
    timings, strain = {}, 0.0
    if relax_seconds > 0:
        from garment_perception.sim.cloth import ClothSimulation

        sim = ClothSimulation(rest, triangles, material, start=placed, table=True,
                              thickness=thickness)
        sim.run(relax_seconds, air_damping=4.0)
        placed, timings, strain = sim.positions, dict(sim.timings), sim.max_strain()
    params.update(seed=seed, folds=folds, material=material.to_dict(), thickness=thickness,
                  relax_seconds=relax_seconds)
    return Scene(
        scenario="folded", garment=garment, vertices=placed, rest=rest, triangles=triangles,
        uv=uv, panel=panel, camera=_top_camera(placed, rng), landmarks=landmarks,
        grippers={}, params=params, fold_axis=axes, timings=timings, max_strain=strain,
        grip_free_strain=strain)

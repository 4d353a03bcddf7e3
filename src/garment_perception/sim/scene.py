"""A simulated cloth scene: the settled mesh with everything known about it (no engine)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from garment_perception.datasets.synthetic import garment_outline
from garment_perception.sim.camera import Camera
from garment_perception.sim.meshes import garment_mesh, garment_openings

__all__ = ["GARMENTS", "Material", "Scene", "corner_landmarks", "garment_pattern"]

GARMENTS = ("tshirt", "longsleeve", "trousers", "shorts", "skirt")


@dataclass(frozen=True)
class Material:
    """Cloth material, in the engine's units (SI).

    Attributes
    ----------
    density : float
        Areal density in kg/m^2 (a bath towel is about 0.4, a T-shirt 0.15).
    stretch : float
        Membrane (stretch and shear) stiffness, N/m.
    bending : float
        Bending stiffness per edge, N m / rad.
    damping : float
        Membrane damping, in the engine's (absolute) units.
    friction : float
        Coulomb friction of cloth on cloth and on the table.
    air_damping : float
        Linear velocity damping, 1/s, standing in for air drag.
    """

    density: float = 0.35
    stretch: float = 3.0e4
    bending: float = 1.0e-3
    damping: float = 1.0e-2
    friction: float = 0.5
    air_damping: float = 1.0

    @classmethod
    def sample(cls, rng: np.random.Generator, *, kind: str = "towel") -> Material:
        """Draw a material from the ranges used for the synthetic datasets.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of the draw.
        kind : {"towel", "garment"}
            Towels are heavier and stiffer than shirt fabric.

        Returns
        -------
        Material
        """
        heavy = kind == "towel"
        return cls(
            density=float(rng.uniform(0.3, 0.5) if heavy else rng.uniform(0.12, 0.25)),
            stretch=float(10 ** rng.uniform(4.3, 4.8)),
            bending=float(10 ** rng.uniform(-3.5, -2.5) if heavy else 10 ** rng.uniform(-4, -3)),
            damping=1.0e-2,
            friction=float(rng.uniform(0.3, 0.7)),
        )

    def to_dict(self) -> dict:
        """Return the fields as a JSON-ready dictionary."""
        return asdict(self)


@dataclass
class Scene:
    """A settled cloth and everything known about it.

    Attributes
    ----------
    scenario : str
        ``"towel-corner"``, ``"towel-regrasp"``, ``"lowest-point"`` or ``"folded"``.
    garment : str
        ``"towel"`` or a garment kind of :data:`GARMENTS`.
    vertices, rest, triangles, uv : ndarray
        Settled positions (world, metres), flat pattern positions, triangles, and each
        vertex's pattern coordinates in [0, 1].
    panel : ndarray of shape (T,), int8
        Front (0) or back (1) panel of each triangle (all 0 for a towel).
    camera : Camera
        Where the camera looks from.
    landmarks : dict of str to int
        Named vertices (towel corners, garment outline corners).
    grippers : dict of str to list of int
        Vertices held by each closed gripper at the end.
    params : dict
        Size, material, seed and choices drawn.
    steps : list of dict
        History (one entry per grasp or regrasp, with the hanging length).
    fold_axis : dict or None
        For folded scenes, the fold line(s) on the pattern and in the world.
    timings : dict of str to float
        Seconds spent building the model and simulating.
    max_strain : float
        Largest relative edge stretch at the end.
    grip_free_strain : float
        The same, leaving out the edges at the grippers' pinch points.
    """

    scenario: str
    garment: str
    vertices: np.ndarray
    rest: np.ndarray
    triangles: np.ndarray
    uv: np.ndarray
    panel: np.ndarray
    camera: Camera
    landmarks: dict
    grippers: dict
    params: dict
    steps: list = field(default_factory=list)
    fold_axis: list | None = None
    timings: dict = field(default_factory=dict)
    max_strain: float = 0.0
    grip_free_strain: float = 0.0


def corner_landmarks(uv) -> dict:
    """Name the four corners of a rectangular pattern: ``"corner_u0v0"`` ... ``"corner_u1v1"``."""
    return {f"corner_u{int(u)}v{int(v)}": int(np.flatnonzero((uv == [u, v]).all(1))[0])
            for u in (0, 1) for v in (0, 1)}


def garment_pattern(kind: str, rng: np.random.Generator, spacing: float):
    """Cut and sew a garment of one kind from a random outline of its class.

    Parameters
    ----------
    kind : str
        One of :data:`GARMENTS`.
    rng : numpy.random.Generator
        Draws the outline (articulation, proportions) and its size (0.42-0.55 m per
        outline unit: a body about half a metre wide).
    spacing : float
        Triangle size, metres.

    Returns
    -------
    vertices, triangles, uv, panel
        As :func:`~garment_perception.sim.meshes.garment_mesh`.
    landmarks : dict of str to int
        ``"outline_00"``... : the mesh vertex at each outline corner (front panel).
    outline : ndarray of shape (N, 2)
        The outline in metres, y up.
    """
    outline = garment_outline(kind, rng=rng) * [1.0, -1.0] * rng.uniform(0.42, 0.55)
    vertices, triangles, uv, panel = garment_mesh(
        outline, garment_openings(kind, len(outline)), spacing=spacing)
    corner_of = {}
    for i, p in enumerate(outline):  # outline corners are mesh vertices on the front
        corner_of[f"outline_{i:02d}"] = int(np.argmin(np.linalg.norm(vertices[:, :2] - p, axis=1)))
    return vertices, triangles, uv, panel, corner_of, outline

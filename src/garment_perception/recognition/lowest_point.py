"""Lowest-point manipulation: where to regrasp a hanging garment, and when to stop.

A garment held at a random point hangs in an unpredictable way; regrasping its lowest
point again and again brings it, after a step or two, to one of a few repeatable hanging
states (Osawa et al. 2007; Cusumano-Towner et al. 2011), in which it is then spread
between two grippers and recognised. :func:`find_lowest_point` reads one observation;
:class:`LowestPointStrategy` turns successive observations into actions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from garment_perception.errors import EmptyMaskError
from garment_perception.imaging.depth import (
    back_project,
    depth_band_mask,
    depth_to_metres,
    object_depth_range,
)
from garment_perception.imaging.masks import select_component

__all__ = ["LowestPoint", "find_lowest_point", "Action", "LowestPointStrategy"]


@dataclass(frozen=True)
class LowestPoint:
    """One observation of a hanging garment.

    Attributes
    ----------
    pixel : ndarray of shape (2,)
        ``(x, y)`` of the lowest garment pixel.
    point : ndarray of shape (3,) or None
        Its 3D position in the camera frame (x right, y down, z forward, metres), when
        depth and intrinsics were given.
    length : float
        Hanging length: the height of the gripper above the lowest point, in metres when
        3D is known, else in pixels.
    unit : str
        ``"m"`` or ``"px"``.
    gripper_pixel : ndarray of shape (2,)
        Where the gripper is (given, or the garment's top pixel).
    """

    pixel: np.ndarray
    point: np.ndarray | None
    length: float
    unit: str
    gripper_pixel: np.ndarray

    def to_dict(self) -> dict:
        """Return a JSON-ready dict."""
        return {"pixel": self.pixel.tolist(), "length": self.length, "unit": self.unit,
                "point": None if self.point is None else self.point.tolist(),
                "gripper_pixel": self.gripper_pixel.tolist()}


def find_lowest_point(*, mask=None, depth=None, K=None, gripper=None, up=None) -> LowestPoint:
    """Find the lowest point of a hanging garment and its hanging length.

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool, optional
        The garment (wins over the depth band when both are given).
    depth : ndarray of shape (H, W), optional
        Depth image (uint16 mm or float m); the garment is then the nearest depth band
        unless ``mask`` is given (with ``gripper`` known in the image, only as deep as
        the surface grown from it:
        :func:`~garment_perception.imaging.depth.object_depth_range`).
    K : array_like of shape (3, 3), optional
        Intrinsics; with ``depth``, the lowest point and length are found in 3D.
    gripper : array_like of shape (2,) or (3,), optional
        The gripper holding the garment: a pixel ``(x, y)`` or a 3D point in the camera
        frame (metres). By default the garment's top pixel (a single gripper holds the
        garment at its top).
    up : array_like of shape (3,), optional
        The world's up direction in the camera frame (unit); default ``(0, -1, 0)``, a
        camera looking horizontally, upright. In 2D, "down" is +y of the image.

    Returns
    -------
    LowestPoint

    Raises
    ------
    EmptyMaskError
        If no garment is found.
    InvalidDepthError
        If the depth image has no valid pixel.

    Notes
    -----
    O(HW).

    Examples
    --------
    >>> m = np.zeros((50, 40), bool); m[5:45, 10:20] = True; m[40:48, 18] = True
    >>> lp = find_lowest_point(mask=m)
    >>> lp.pixel.tolist(), lp.length, lp.unit
    ([18.0, 47.0], 42.0, 'px')
    """
    if mask is None and depth is None:
        raise ValueError("give a mask, a depth image or both")
    z = depth_to_metres(depth) if depth is not None else None
    grip = None if gripper is None else np.asarray(gripper, dtype=np.float64)
    if mask is not None:
        garment = np.asarray(mask, dtype=bool)
    elif grip is not None and (grip.shape == (2,) or K is not None):
        # grown from the gripper: a wall close behind the garment is left out
        seed = grip if grip.shape == (2,) else (np.asarray(K, float) @ grip)[:2] / grip[2]
        near, far = object_depth_range(z, seed)
        garment = depth_band_mask(z, near=near, far=far, radius=1)
    else:
        garment = depth_band_mask(z, radius=1)
    garment = select_component(garment, blobs="largest")
    if z is not None:
        garment = garment & np.isfinite(z)
        if not garment.any():
            raise EmptyMaskError("no valid depth on the garment")
    ys, xs = np.nonzero(garment)
    if z is not None and K is not None:
        up_dir = np.array([0.0, -1.0, 0.0]) if up is None else np.asarray(up, float)
        up_dir = up_dir / np.linalg.norm(up_dir)
        pts = back_project(np.column_stack([xs, ys]), z, K)
        height = pts @ up_dir
        low = int(np.argmin(height))
        if grip is None or grip.shape == (2,):
            top = (int(np.argmax(height)) if grip is None
                   else int(np.argmin(np.hypot(xs - grip[0], ys - grip[1]))))
            grip3 = pts[top]
            grip_px = np.array([xs[top], ys[top]], float)
        else:
            grip3 = grip
            grip_px = (np.asarray(K, float) @ grip)[:2] / grip[2]
        return LowestPoint(np.array([xs[low], ys[low]], float), pts[low],
                           float((grip3 - pts[low]) @ up_dir), "m", grip_px)
    low = int(np.argmax(ys))  # the first of the lowest row: deterministic
    grip_px = (np.array([xs[int(np.argmin(ys))], ys.min()], float) if grip is None
               else grip[:2])
    return LowestPoint(np.array([xs[low], ys[low]], float), None,
                       float(ys[low] - grip_px[1]), "px", grip_px)


@dataclass(frozen=True)
class Action:
    """What the robot should do next.

    Attributes
    ----------
    kind : str
        ``"regrasp-lowest"`` (take the lowest point with the free gripper, release the
        other) or ``"spread"`` (hold the lowest point with the free gripper and move the
        grippers ``width`` apart).
    target : LowestPoint
        The observation the action refers to (its lowest point is the grasp target).
    width : float or None
        For ``"spread"``: the hanging length L, in the observation's unit.
    """

    kind: str
    target: LowestPoint
    width: float | None = None


class LowestPointStrategy:
    """Regrasp the lowest point until the hanging length stops growing, then spread.

    Parameters
    ----------
    min_gain : float
        A regrasp that lengthened the garment by less than this (metres, or pixels for
        2D observations) means it has converged.
    max_regrasps : int
        Spread after this many regrasps even if the length still grows.

    Examples
    --------
    >>> def seen(length):
    ...     return LowestPoint(np.zeros(2), None, length, "px", np.zeros(2))
    >>> s = LowestPointStrategy(min_gain=5)
    >>> [s.update(seen(L)).kind for L in (300, 380, 382)]
    ['regrasp-lowest', 'regrasp-lowest', 'spread']
    >>> s.lengths
    [300, 380, 382]
    """

    def __init__(self, *, min_gain: float = 0.01, max_regrasps: int = 4):
        if min_gain < 0 or max_regrasps < 0:
            raise ValueError("min_gain and max_regrasps must be >= 0")
        self.min_gain = float(min_gain)
        self.max_regrasps = int(max_regrasps)
        self.lengths: list = []

    def update(self, observation: LowestPoint) -> Action:
        """Take one observation (after a grasp or regrasp) and return the next action."""
        self.lengths.append(observation.length)
        regrasps = len(self.lengths) - 1
        converged = regrasps >= 1 and self.lengths[-1] - self.lengths[-2] < self.min_gain
        if converged or regrasps >= self.max_regrasps:
            return Action("spread", observation, observation.length)
        return Action("regrasp-lowest", observation)

    def reset(self) -> None:
        """Forget the observations (a new garment)."""
        self.lengths = []

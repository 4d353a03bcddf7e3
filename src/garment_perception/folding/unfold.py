"""Which part lies on top, and the move that unfolds it (beyond the report's section 5).

The outline cannot tell the flap from the part under it: folding part A over part B and
folding B over A (the garment turned over) give the same outline. Depth can: the flap lies
on the rest, one cloth layer higher. :func:`unfolding_move` takes a fold detection and a
registered depth image, fits the table plane around the garment, measures each pixel's
height above it, and keeps the reading of the fold whose flap covers the raised pixels
best. The move: grasp the flap where its free edge is farthest from the axis, and place
that point at its reflection across the axis (in pixels, and in metres with intrinsics).

Points are ``(x, y)`` in pixels, origin top-left, y down; 3D points in the camera frame,
metres (x right, y down, z forward).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from garment_perception.errors import GarmentPerceptionError, InvalidDepthError
from garment_perception.folding.detect import FoldDetection
from garment_perception.geometry import Line
from garment_perception.imaging.depth import back_project, depth_to_metres

__all__ = ["UnfoldingMove", "height_above_table", "unfolding_move"]


@dataclass(frozen=True, eq=False)
class UnfoldingMove:
    """Where to grasp the flap and where to put it down.

    Attributes
    ----------
    grasp, place : ndarray of shape (2,), float64
        Pixels ``(x, y)``: a point on the flap's free edge, and its reflection across the
        fold line.
    grasp_3d, place_3d : ndarray of shape (3,), float64 or None
        The same in the camera frame (metres), with intrinsics and depth; ``place_3d`` on
        the table plane.
    axis : ndarray of shape (2, 2), float64
        The fold line in the image (end points).
    flap : ndarray of shape (k, 2), float64
        Outline of the part on top, in the image.
    flap_on_top : str
        ``"as detected"``, ``"swapped"`` (depth says the other part lies on top) or
        ``"unknown"`` (no depth given: the detected reading is used).
    support : float
        IoU of the raised pixels with the flap kept, minus the IoU with the other reading
        (0 without depth).
    """

    grasp: np.ndarray
    place: np.ndarray
    grasp_3d: np.ndarray | None
    place_3d: np.ndarray | None
    axis: np.ndarray
    flap: np.ndarray
    flap_on_top: str
    support: float

    def to_dict(self) -> dict:
        """Return a JSON-ready dict."""
        def vec(v):
            return None if v is None else np.round(v, 4).tolist()
        return {"grasp": vec(self.grasp), "place": vec(self.place),
                "grasp_3d": vec(self.grasp_3d), "place_3d": vec(self.place_3d),
                "axis": vec(self.axis), "flap_on_top": self.flap_on_top,
                "support": self.support}


def height_above_table(depth, mask, *, ring: int = 15) -> np.ndarray:
    """Height of every pixel above the table plane, from a depth image seen from above.

    A plane's inverse depth is affine in the pixel coordinates, ``1 / z = a x + b y + c``,
    whatever the camera's tilt; that is fitted by least squares to the valid depth in a
    ring of ``ring`` pixels around the garment mask, trimmed of its worst 20 % and
    refitted.

    Parameters
    ----------
    depth : ndarray of shape (H, W)
        uint16 millimetres (0 invalid) or float metres (NaN invalid).
    mask : ndarray of shape (H, W), bool
        The garment.
    ring : int, default 15
        Width of the table ring, pixels.

    Returns
    -------
    ndarray of shape (H, W), float32
        Table depth minus measured depth along each pixel's ray, metres (positive above
        the table; NaN where the depth is invalid).

    Raises
    ------
    InvalidDepthError
        If the ring holds fewer than 50 valid depths.
    """
    z = depth_to_metres(depth)
    return (_table_plane(z, mask, ring) - z).astype(np.float32)


def _table_plane(z: np.ndarray, mask, ring: int) -> np.ndarray:
    """Depth of the table plane at every pixel, fitted around the garment."""
    mask = np.asarray(mask, bool)
    if mask.shape != z.shape:
        raise InvalidDepthError(f"depth {z.shape} and mask {mask.shape} differ in shape")
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * ring + 1, 2 * ring + 1))
    around = cv2.dilate(mask.view(np.uint8), k).astype(bool) & ~mask & np.isfinite(z)
    ys, xs = np.nonzero(around)
    if len(xs) < 50:
        raise InvalidDepthError(f"only {len(xs)} valid table pixels around the garment; "
                                "need 50 to fit the table plane")
    a = np.column_stack([xs, ys, np.ones_like(xs)]).astype(np.float64)
    b = 1.0 / z[ys, xs].astype(np.float64)
    coef = np.linalg.lstsq(a, b, rcond=None)[0]
    resid = np.abs(a @ coef - b)
    keep = resid <= np.quantile(resid, 0.8)
    coef = np.linalg.lstsq(a[keep], b[keep], rcond=None)[0]
    yy, xx = np.mgrid[: z.shape[0], : z.shape[1]]
    return 1.0 / (coef[0] * xx + coef[1] * yy + coef[2])


def unfolding_move(detection: FoldDetection, *, depth=None, mask=None, K=None,
                   raised: float = 0.5) -> UnfoldingMove:
    """Plan the move that unfolds a detected fold.

    Parameters
    ----------
    detection : FoldDetection
        A fold found by :func:`~garment_perception.folding.detect_fold` (``folded``).
    depth : ndarray of shape (H, W), optional
        Registered depth image (uint16 mm or float m) of the same view.
    mask : ndarray of shape (H, W) bool, optional
        The garment mask (default: the detection's outline filled).
    K : array_like of shape (3, 3), optional
        Camera intrinsics, for the 3D points.
    raised : float, default 0.5
        A pixel is raised when it stands more than this fraction of the garment's 95th
        height percentile above the table (two layers against one).

    Returns
    -------
    UnfoldingMove

    Raises
    ------
    GarmentPerceptionError
        If the detection holds no fold.
    InvalidDepthError
        If the depth cannot be read or holds no table around the garment.
    """
    if not detection.folded or detection.axis is None:
        raise GarmentPerceptionError(f"no fold to undo: {detection.reason or 'not folded'}")
    axis_pts = detection.observed_axis
    line = Line.through(*axis_pts)
    readings = {"as detected": detection.flap_region, "swapped": detection.base_region}
    choice, support = "unknown", 0.0
    if depth is not None:
        shape = np.asarray(depth).shape[:2]
        if mask is None:
            mask = _fill(detection.contour.points, shape)
        z = depth_to_metres(depth)
        plane = _table_plane(z, mask, 15)
        heights = plane - z
        inside = mask & np.isfinite(heights)
        top = np.nanpercentile(heights[inside], 95) if inside.any() else 0.0
        lifted = inside & (heights > raised * top)
        ious = {k: _iou(lifted, _fill(v, shape)) for k, v in readings.items()}
        choice = max(ious, key=ious.get)
        support = float(ious[choice] - min(ious.values()))
    flap = readings["as detected" if choice == "unknown" else choice]
    # the free edge point farthest from the fold, pulled a little into the cloth
    d = np.abs(line.signed_distance(flap))
    far = flap[int(np.argmax(d))]
    centre = flap.mean(axis=0)
    grasp = far + 0.03 * (centre - far)
    place = line.reflect(grasp)[0]
    grasp_3d = place_3d = None
    if K is not None and depth is not None:
        grasp_3d = back_project([grasp], z, K)[0]
        place_3d = back_project([place], plane, K)[0]
    return UnfoldingMove(grasp, place, grasp_3d, place_3d, axis_pts, flap, choice, support)


def _fill(points, shape) -> np.ndarray:
    out = np.zeros(shape, np.uint8)
    cv2.fillPoly(out, [np.round(points).astype(np.int32)], 1)
    return out.astype(bool)


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    union = (a | b).sum()
    return float((a & b).sum() / union) if union else 0.0

"""The towel's visible corners and where to grasp it next (report 3.4).

A robot holding a towel by one corner spreads it by grasping a neighbouring corner (one
joined to the held one by a side). A corner shows in the edge graph as a sharp turn
between two edges or as the free end of a hem; a true corner of the cloth is a right
angle in 3D, and the neighbours of the grasp corner ``G`` hang farthest out from the
diagonal ``G``-``L``. When no corner is in view,
the visible point nearest to where one must hang is proposed together with the motion
that would bring it into view.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from garment_perception.towel.indicators import LOWER, SIDE_AT_LOWEST, known_folds
from garment_perception.towel.layers import _heading
from garment_perception.towel.topology import TowelTopology

__all__ = ["GraspProposal", "VisibleCorner", "corner_angle_3d", "grasp_proposals",
           "visible_corners"]

ROTATE_ACTION = ("turn the towel by 180 degrees about the vertical through the grasp "
                 "point (the corner is folded away from the camera), then look again")


@dataclass(frozen=True)
class VisibleCorner:
    """A corner of the towel in view.

    Attributes
    ----------
    name : str
        ``"grasp"``, ``"lowest"``, or the neighbour at the far end of the ``"lower"`` or
        the ``"side_at_lowest"`` side (names from the best configuration).
    pixel : ndarray of shape (2,)
    how : str
        ``"given"`` (the grasp point), ``"lowest"``, ``"corner"`` (two edges turn
        there) or ``"end"`` (an edge ends there).
    angle : float
        Degrees between the two edges there (3D with depth), NaN if not measured.
    square : bool
        Whether that angle is a right angle, as a corner of the cloth is.
    """

    name: str
    pixel: np.ndarray
    how: str
    angle: float = float("nan")
    square: bool = False

    def to_dict(self) -> dict:
        """Return the corner as plain values (JSON-ready)."""
        return {"name": self.name, "pixel": np.round(self.pixel, 2).tolist(),
                "how": self.how, "square": self.square,
                "angle_deg": None if np.isnan(self.angle) else round(self.angle, 1)}


@dataclass(frozen=True)
class GraspProposal:
    """Where to grasp next.

    Attributes
    ----------
    kind : str
        ``"corner"`` (a visible corner whose sides meet at a right angle),
        ``"candidate"`` (a sharp turn or an edge's end that is not confirmed by a right
        angle: on 368 held-out simulated towels, exact and noisy depth, the first
        proposal was within 5 cm of a neighbouring corner 61 % of the time as a corner
        and 35 % as a candidate) or ``"nearest_point"`` (the visible point nearest to a
        hidden corner).
    pixel : ndarray of shape (2,)
    point : ndarray of shape (3,) or None
        The camera-frame point in metres (x right, y down, z forward) when depth and
        intrinsics were given.
    target : str
        Which corner it is or leads to.
    action : str
        ``"grasp"``, or the motion that reveals the hidden corner.
    """

    kind: str
    pixel: np.ndarray
    point: np.ndarray | None
    target: str
    action: str

    def to_dict(self) -> dict:
        """Return the proposal as plain values (JSON-ready)."""
        return {"kind": self.kind, "pixel": np.round(self.pixel, 2).tolist(),
                "point_m": None if self.point is None else np.round(self.point, 4).tolist(),
                "target": self.target, "action": self.action}


def _lateral(points, grasp_xy, lowest_xy) -> np.ndarray:
    """Distance of points from the diagonal line through G and L (pixels)."""
    axis = (lowest_xy - grasp_xy) / max(np.hypot(*(lowest_xy - grasp_xy)), 1e-12)
    rel = np.atleast_2d(points) - grasp_xy
    return np.abs(rel[:, 0] * axis[1] - rel[:, 1] * axis[0])


def _along(polyline: np.ndarray, xy: np.ndarray, distance: float) -> np.ndarray:
    """Return the point ``distance`` pixels along a polyline from its end ``xy``."""
    p = polyline if np.hypot(*(polyline[0] - xy)) <= np.hypot(*(polyline[-1] - xy)) \
        else polyline[::-1]
    run = np.cumsum(np.r_[0.0, np.hypot(*np.diff(p, axis=0).T)])
    t = min(distance, run[-1])
    return np.array([np.interp(t, run, p[:, 0]), np.interp(t, run, p[:, 1])])


def corner_angle_3d(graph, junction, *, depth_m=None, K=None, mask=None,
                    reach: float = 20.0) -> float:
    """Return the angle in degrees between the two edges meeting at a junction.

    In 3D when depth and intrinsics are given (the points ``reach`` pixels along each
    edge and the junction, back-projected onto the nearest towel surface), else in the
    image. A corner of the towel is a right angle of the cloth, so in 3D it measures
    close to 90 degrees however the corner hangs (median 88.6 degrees, quartiles 85.7 and
    92.6, at the neighbouring corners of 54 simulated towels' true edge graphs), while
    the turns where a fold meets a hem spread widely. NaN unless the junction has two
    edges (or a point has no depth).
    """
    if junction.degree != 2:
        return float("nan")
    ends = [_along(graph.edge(e).polyline, junction.xy, reach) for e in junction.edges]
    if depth_m is not None and K is not None:
        pts = [_point(q, depth_m, K, mask) for q in (junction.xy, *ends)]
        if any(q is None for q in pts):
            return float("nan")
        u, v = pts[1] - pts[0], pts[2] - pts[0]
    else:
        u, v = ends[0] - junction.xy, ends[1] - junction.xy
    norm = np.linalg.norm(u) * np.linalg.norm(v)
    if norm == 0:
        return float("nan")
    return float(np.degrees(np.arccos(np.clip(u @ v / norm, -1.0, 1.0))))


def visible_corners(topology: TowelTopology, *, depth_m=None, K=None, mask=None,
                    corner_angle: float = 35.0, clearance: float = 20.0,
                    reach: float = 20.0, right_angle: float = 12.0) -> tuple:
    """Find the grasp point, the lowest point and the neighbouring corners in view.

    A corner of the towel is where two of its sides meet at an angle, so in the edge
    graph it is a junction of two edges that turn by more than ``corner_angle``, or the
    free end of an edge (a hem that goes out of view at a corner). Junctions within
    ``clearance`` pixels of G or L are not candidates, nor are junctions above G (the
    towel hangs below it: what lies higher is the pinched corner or the gripper), nor
    junctions on an edge the graph labels as a fold
    (:func:`~garment_perception.towel.indicators.known_folds`: a corner joins two hems).
    Candidates whose edges meet at a right angle (within ``right_angle`` degrees, in 3D
    with depth and ``K``: :func:`corner_angle_3d`) come first, as the cloth's corners
    do; within each group the neighbours of the grasp corner hang farthest out from the
    diagonal, so they are ranked by their distance from it. Each is named by the side of
    the diagonal it lies on in the best configuration (the far end of the ``"lower"``
    side, or of the ``"side_at_lowest"``).

    Returns
    -------
    tuple of VisibleCorner
        Grasp, lowest, then the candidates, best first.

    Notes
    -----
    O(J) for J junctions.
    """
    g = topology.graph
    G, L = g.junction(topology.grasp).xy, g.junction(topology.lowest).xy
    limit = np.radians(corner_angle)
    lower_on = topology.best.lower_on if topology.configurations else None
    axis = L - G
    folds = known_folds(g)
    found, square = [], []
    for j in g.junctions:
        if min(np.hypot(*(j.xy - G)), np.hypot(*(j.xy - L))) < clearance \
                or j.xy[1] <= G[1] or folds.intersection(j.edges):
            continue
        if j.degree == 1:
            how = "end"
        elif j.degree == 2:
            u, v = (_heading(g.edge(e).polyline, j.xy, reach) for e in j.edges)
            if np.arccos(np.clip(-(u @ v), -1.0, 1.0)) <= limit:
                continue
            how = "corner"
        else:
            continue
        angle = corner_angle_3d(g, j, depth_m=depth_m, K=K, mask=mask, reach=reach)
        rel = j.xy - G
        side = "left" if axis[0] * rel[1] - axis[1] * rel[0] > 0 else "right"
        square.append(bool(abs(angle - 90.0) <= right_angle))  # False for NaN
        found.append(VisibleCorner(LOWER if side == lower_on else SIDE_AT_LOWEST,
                                   j.xy, how, angle, square[-1]))
    if found:
        far = _lateral(np.array([c.pixel for c in found]), G, L)
        order = np.lexsort((-far, ~np.array(square)))
        found = [found[i] for i in order]
    return (VisibleCorner("grasp", G, "given"), VisibleCorner("lowest", L, "lowest"),
            *found)


def _point(pixel, depth_m, K, mask, radius: int = 4):
    """Return a pixel's camera-frame point, at the nearest towel depth around it.

    An edge of the towel is an occluding contour: the cloth it belongs to is the nearest
    surface within ``radius`` pixels (the pixel itself may show the background or the
    cloth behind).
    """
    if depth_m is None or K is None:
        return None
    h, w = depth_m.shape
    x, y = int(round(pixel[0])), int(round(pixel[1]))
    y0, x0 = max(y - radius, 0), max(x - radius, 0)
    patch = depth_m[y0:y + radius + 1, x0:x + radius + 1]
    ok = np.isfinite(patch) & (patch > 0)
    if mask is not None:
        ok &= mask[y0:y + radius + 1, x0:x + radius + 1]
    if not ok.any():
        return None
    z = float(patch[ok].min())
    K = np.asarray(K, dtype=np.float64)
    return np.array([(pixel[0] - K[0, 2]) / K[0, 0] * z, (pixel[1] - K[1, 2]) / K[1, 1] * z, z])


def grasp_proposals(topology: TowelTopology, corners: tuple, *, depth_m=None, K=None,
                    mask=None) -> tuple:
    """Rank where to grasp next.

    Parameters
    ----------
    topology : TowelTopology
    corners : tuple of VisibleCorner
        From :func:`visible_corners`.
    depth_m : ndarray of shape (H, W), optional
        Depth in metres, for the 3D points (with ``K``).
    K : array_like of shape (3, 3), optional
    mask : ndarray of shape (H, W), bool, optional
        The towel, so that a point's depth is the towel's.

    Returns
    -------
    tuple of GraspProposal
        The candidate corners in the order of ``corners`` (right angles first); when
        there is none,
        one ``"nearest_point"``: the point of the visible edges that lies farthest from
        the diagonal (where a hidden neighbour would hang), with the motion that shows
        it.
    """
    out = [GraspProposal("corner" if c.square else "candidate", c.pixel,
                         _point(c.pixel, depth_m, K, mask),
                         f"the corner at the far end of the {c.name} side",
                         "grasp" if c.square else "grasp, or " + ROTATE_ACTION
                         + " if nothing is there")
           for c in corners if c.name not in ("grasp", "lowest")]
    if out:
        return tuple(out)
    g = topology.graph
    G, L = g.junction(topology.grasp).xy, g.junction(topology.lowest).xy
    pts = np.vstack([e.polyline for e in g.edges])
    far = pts[int(np.argmax(_lateral(pts, G, L)))]
    return (GraspProposal("nearest_point", far, _point(far, depth_m, K, mask),
                          "a neighbouring corner (not in view)", ROTATE_ACTION),)

"""The grammar's terminal nodes: "Pi" and "Lambda" on a garment's simplified outline.

A **Pi** is a side of the simplified outline whose two ends are both convex corners: the
waist, a trouser leg's hem, a sleeve's end, a shirt's hem (its corners turn the same way,
like the feet of the letter). A **Lambda** is one sharp concave corner: the crotch, an
armpit. Both are found from turning angles only, so they do not change when the outline is
moved, turned or scaled (report section 6.3). The corners of a skirt's trapezoid or a
towel's rectangle are the corners of its two opposite Pis.

Directions are angles in the image (radians, ``atan2(dy, dx)`` with y down, so "up" is
``-pi / 2``): a Pi points along its outward normal (a waist up, a hem down), a Lambda
towards its apex, from the gap into the cloth (a crotch up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from garment_perception.errors import DegenerateContourError
from garment_perception.geometry import Contour
from garment_perception.geometry.contour import signed_area

__all__ = ["PI", "LAMBDA", "Primitive", "PrimitiveSet", "turning_angles", "corner_turns",
           "extract_primitives"]

PI = "pi"
LAMBDA = "lambda"


@dataclass(frozen=True)
class Primitive:
    """One Pi or Lambda of an outline.

    Attributes
    ----------
    kind : {"pi", "lambda"}
    corners : ndarray of shape (2, 2) or (1, 2)
        ``(x, y)`` in pixels: a Pi's two corners in the outline's order, a Lambda's apex.
    direction : float
        Radians in the image, y down: a Pi's outward normal, a Lambda's apex direction.
    vertices : tuple of int
        Indices of the corners in :attr:`PrimitiveSet.polygon`.
    confidence : float
        In (0, 1]: how sharp the corners are (1 for right-angled Pi corners, for a
        Lambda whose gap is closed).
    """

    kind: str
    corners: np.ndarray
    direction: float
    vertices: tuple
    confidence: float

    @property
    def centre(self) -> np.ndarray:
        """Midpoint of a Pi's corners, a Lambda's apex."""
        return self.corners.mean(axis=0)

    @property
    def width(self) -> float:
        """Distance between a Pi's corners (0 for a Lambda)."""
        return float(np.hypot(*(self.corners[-1] - self.corners[0])))

    def to_dict(self) -> dict:
        """Return the primitive as plain lists and numbers (JSON-ready)."""
        return {"kind": self.kind, "corners": np.round(self.corners, 2).tolist(),
                "direction_deg": round(float(np.degrees(self.direction)), 2),
                "confidence": round(float(self.confidence), 4)}


@dataclass(frozen=True)
class PrimitiveSet:
    """The simplified outline and the primitives found on it.

    Attributes
    ----------
    polygon : ndarray of shape (M, 2)
        Vertices of the simplified outline, counter-clockwise on screen.
    turns : ndarray of shape (M,)
        Turning angle at each vertex (:func:`turning_angles`) in radians: positive at a
        convex corner, negative at a concave one.
    primitives : tuple of Primitive
    size : float
        ``sqrt(area)`` of the outline in pixels, the unit of the grammar's distances.
    """

    polygon: np.ndarray
    turns: np.ndarray
    primitives: tuple
    size: float

    def of_kind(self, kind: str) -> list[int]:
        """Return the indices into :attr:`primitives` of one kind."""
        return [i for i, p in enumerate(self.primitives) if p.kind == kind]


def turning_angles(polygon) -> np.ndarray:
    """Signed turning angle at each vertex of a closed polygon, positive where convex.

    Parameters
    ----------
    polygon : array_like of shape (M, 2)
        Vertices ``(x, y)``, either orientation.

    Returns
    -------
    ndarray of shape (M,)
        Radians in (-pi, pi): the angle from the incoming to the outgoing side, signed so
        that a convex corner of the polygon is positive whatever its orientation. O(M).

    Examples
    --------
    >>> np.degrees(turning_angles([[0, 0], [0, 4], [4, 4], [4, 0]])).round()
    array([90., 90., 90., 90.])
    """
    p = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    incoming = p - np.roll(p, 1, axis=0)
    outgoing = np.roll(p, -1, axis=0) - p
    cross = incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0]
    dot = (incoming * outgoing).sum(axis=1)
    # signed_area < 0 on a counter-clockwise (on screen) polygon, where convex turns have
    # a negative cross product; flip so that convex is positive either way
    orientation = 1.0 if signed_area(p) > 0 else -1.0
    return orientation * np.arctan2(cross, dot)


def _arc(polygon: np.ndarray):
    """Return the closed polygon (first vertex repeated) and the arc length at each vertex."""
    closed = np.vstack([polygon, polygon[:1]])
    return closed, np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])


def _along(closed, arc, t):
    """Points at arc lengths ``t`` (wrapping round), shape ``t.shape + (2,)``."""
    t = np.mod(t, arc[-1])
    return np.stack([np.interp(t, arc, closed[:, 0]), np.interp(t, arc, closed[:, 1])],
                    axis=-1)


def corner_turns(polygon, reach: float) -> np.ndarray:
    """Measure each vertex's turning angle over a stretch of outline, positive where convex.

    Parameters
    ----------
    polygon : array_like of shape (M, 2)
        Vertices ``(x, y)`` of a closed polygon.
    reach : float
        Arc length, in pixels, walked back and forth from each vertex: the angle is between
        the chords to the points that far along the outline, so a corner that
        Douglas-Peucker cut into two shallow ones still turns by its whole angle.

    Returns
    -------
    ndarray of shape (M,)
        Radians in (-pi, pi). O(M log M).

    Examples
    --------
    >>> square = [[0, 0], [0, 5], [0, 10], [10, 10], [10, 0]]
    >>> np.degrees(corner_turns(square, 2.0)).round() + 0.0
    array([90.,  0., 90., 90., 90.])
    """
    p = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    closed, arc = _arc(p)
    r = min(reach, arc[-1] / 4)
    incoming = p - _along(closed, arc, arc[:-1] - r)
    outgoing = _along(closed, arc, arc[:-1] + r) - p
    cross = incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0]
    dot = (incoming * outgoing).sum(axis=1)
    orientation = 1.0 if signed_area(p) > 0 else -1.0
    return orientation * np.arctan2(cross, dot)


def _corners(polygon: np.ndarray, turns: np.ndarray, minimum: float, reach: float) -> list:
    """Return the vertices turning at least ``minimum`` and most within ``reach``.

    Non-maximum suppression along the outline, so that a cut corner counts once.
    """
    _, arc = _arc(polygon)
    total, s = arc[-1], arc[:-1]
    strength = np.abs(turns)
    keep = []
    for i in np.flatnonzero(strength >= minimum):
        gap = np.abs(s - s[i])
        near = (np.minimum(gap, total - gap) < reach) & (np.sign(turns) == np.sign(turns[i]))
        # ties broken by index so that exactly one vertex of a plateau survives
        rivals = np.flatnonzero(near)
        if all(strength[i] > strength[j] or (strength[i] == strength[j] and i <= j)
               for j in rivals):
            keep.append(int(i))
    return keep


def _bulge(polygon, i, j, between) -> float:
    """Largest distance of the vertices between i and j from the chord, over its length."""
    if len(between) == 0:
        return 0.0
    a, b = polygon[i], polygon[j]
    d = b - a
    length = max(float(np.hypot(*d)), 1e-12)
    rel = polygon[between] - a
    return float(np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0]).max() / length**2)


def _smoothstep(x, lo, hi):
    t = np.clip((np.asarray(x, dtype=np.float64) - lo) / (hi - lo), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def extract_primitives(contour, *, tolerance: float = 0.02, max_bulge: float = 0.12,
                       corner_span: float = 0.03, pi_angle: float = 40.0,
                       lambda_angle: float = 30.0) -> PrimitiveSet:
    """Simplify an outline and find its Pi and Lambda primitives.

    Parameters
    ----------
    contour : Contour or array_like of shape (N, 2)
        The garment's outline ``(x, y)`` in pixels.
    tolerance : float, default 0.02
        Douglas-Peucker tolerance as a fraction of ``sqrt(area)``: scale-invariant.
    max_bulge : float, default 0.12
        The outline between a Pi's corners may stray from their chord by at most this
        fraction of its length (a gently curved hem is still one side).
    corner_span : float, default 0.03
        Fraction of ``sqrt(area)``: corners turn over this reach of outline (see
        :func:`corner_turns`) and the sharpest within it is the corner.
    pi_angle : float, default 40
        Degrees: both corners of a Pi turn (convexly) at least this much.
    lambda_angle : float, default 30
        Degrees: a Lambda's apex turns (concavely) at least this much, so its gap is at
        most ``180 - lambda_angle`` degrees wide; shallower dents are not Lambdas.

    Returns
    -------
    PrimitiveSet

    Raises
    ------
    DegenerateContourError
        If the outline has no area or simplifies to fewer than three vertices.

    Notes
    -----
    O(N) for the Douglas-Peucker pass on average, O(M log M) for the turns and O(M^2)
    for the corner suppression on the M-vertex result (M is some tens).

    Examples
    --------
    Two legs joined at the top: the waist, the two hems and the two outer sides are Pis
    (the rules tell them apart), the crotch is a Lambda pointing up:

    >>> legs = [[0, 0], [0, 10], [3, 10], [4, 3], [5, 10], [8, 10], [8, 0]]
    >>> ps = extract_primitives(legs)
    >>> sorted(p.kind for p in ps.primitives)
    ['lambda', 'pi', 'pi', 'pi', 'pi', 'pi']
    >>> crotch = ps.primitives[ps.of_kind("lambda")[0]]
    >>> crotch.corners.tolist(), round(float(np.degrees(crotch.direction)))
    ([[4.0, 3.0]], -90)
    """
    c = contour if isinstance(contour, Contour) else Contour(contour)
    area = abs(signed_area(c.points))
    if not area > 0:
        raise DegenerateContourError("the outline encloses no area: no primitives to find")
    size = float(np.sqrt(area))
    polygon = c.simplify(tolerance * size).points
    if len(polygon) < 3 or abs(signed_area(polygon)) < 1e-9 * area:
        raise DegenerateContourError("the outline simplifies to fewer than three corners")
    if signed_area(polygon) > 0:  # keep the project's orientation: counter-clockwise
        polygon = polygon[::-1].copy()
    reach = corner_span * size
    raw = turning_angles(polygon)
    turns = corner_turns(polygon, reach)
    corners = _corners(polygon, turns, np.radians(min(pi_angle, lambda_angle)), reach)
    pi_min, lam_min = np.radians(pi_angle), np.radians(lambda_angle)
    found = []
    m = len(polygon)
    for k, i in enumerate(corners):
        j = corners[(k + 1) % len(corners)]
        if len(corners) < 2 or turns[i] < pi_min or turns[j] < pi_min:
            continue
        between = (i + 1 + np.arange((j - i - 1) % m)) % m
        if _bulge(polygon, i, j, between) > max_bulge:
            continue  # the stretch from i to j is not one side
        side = polygon[j] - polygon[i]
        normal = np.array([-side[1], side[0]])  # outward on a counter-clockwise polygon
        # right-angled corners are the clearest Pi; a corner of 150 degrees is weak
        conf = float(_smoothstep(turns[i], pi_min, np.pi / 2)
                     * _smoothstep(turns[j], pi_min, np.pi / 2))
        found.append(Primitive(PI, polygon[[i, j]].copy(),
                               float(np.arctan2(normal[1], normal[0])), (i, j),
                               max(conf, 1e-3)))
    closed, arc = _arc(polygon)
    for i in corners:
        if turns[i] > -lam_min:
            continue
        # the two arms (unit chords over the same reach as the turn) open into the gap;
        # the apex points the other way
        before = _along(closed, arc, arc[i] - reach) - polygon[i]
        after = _along(closed, arc, arc[i] + reach) - polygon[i]
        apex = before / max(np.hypot(*before), 1e-12) + after / max(np.hypot(*after), 1e-12)
        conf = float(_smoothstep(-turns[i], lam_min, np.radians(170.0)))
        found.append(Primitive(LAMBDA, polygon[[i]].copy(),
                               float(np.arctan2(-apex[1], -apex[0])), (i,), max(conf, 1e-3)))
    return PrimitiveSet(polygon, raw, tuple(found), size)

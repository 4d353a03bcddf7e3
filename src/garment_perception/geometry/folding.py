"""Virtual folding: fold a flat polygon over a straight line, as a person folds a garment.

The part of the polygon on one side of the line (the flap) is reflected across it and laid
on the rest (the base); the folded outline is the boundary of their union. Each edge of the
folded outline is labelled by where it comes from, which is what a fold detector has to
recover: :data:`BASE` (the unfolded part's own outline), :data:`FLAP` (the reflected part's
outline) or :data:`AXIS` (the fold line itself, which becomes part of the outline).

Points are ``(x, y)`` in pixels, origin top-left, y down; lines as in
:mod:`garment_perception.geometry.lines`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity

from garment_perception.errors import DegenerateContourError
from garment_perception.geometry.contour import Contour, polygon_region
from garment_perception.geometry.lines import Line

__all__ = ["AXIS", "BASE", "FLAP", "FoldedPolygon", "fold_polygon", "label_outline",
           "random_fold_line"]

#: Label of outline pieces from the part that stayed where it was.
BASE = 0
#: Label of outline pieces from the reflected part.
FLAP = 1
#: Label of outline pieces on the fold line.
AXIS = 2

#: Pieces of a folded union smaller than this fraction of its area are rounding slivers.
_SLIVER = 1e-4


@dataclass(frozen=True, eq=False)
class FoldedPolygon:
    """A polygon after one fold.

    Attributes
    ----------
    outline : Contour
        The folded outline (counter-clockwise on screen; holes the fold may enclose are not
        part of the outline).
    labels : ndarray of shape (n,), int8
        For each edge ``outline[i] -> outline[i + 1]``: :data:`BASE`, :data:`FLAP` or
        :data:`AXIS`.
    line : Line
        The fold line.
    base, flap : shapely Polygon or MultiPolygon
        The part left in place and the reflected part, in their folded positions.
    flap_fraction : float
        Area of the flap over the area of the polygon before folding.
    """

    outline: Contour
    labels: np.ndarray
    line: Line
    base: shapely.Geometry
    flap: shapely.Geometry
    flap_fraction: float


def fold_polygon(points, line: Line, *, flap: str = "smaller") -> FoldedPolygon:
    """Fold a polygon along a line.

    Parameters
    ----------
    points : array_like of shape (N, 2) or Contour
        Vertices ``(x, y)`` of the flat polygon.
    line : Line
        The fold line; it must cross the polygon.
    flap : {"smaller", "larger", "positive", "negative"}, default "smaller"
        Which part is lifted and laid over: the one of smaller or larger area, or the one
        on the positive or negative side of ``line.signed_distance``.

    Returns
    -------
    FoldedPolygon
        The folded outline with its edge labels.

    Raises
    ------
    DegenerateContourError
        If the polygon is degenerate, the line does not cut it into two parts, or the folded
        shape falls apart into several pieces (reflection keeps every contact along the
        axis, so only parts touching at single points can).
    ValueError
        If ``flap`` is not one of the names above.

    Notes
    -----
    Half-plane clipping, reflection and union with shapely (GEOS); O(N log N).

    Examples
    --------
    >>> square = [[0, 0], [0, 10], [10, 10], [10, 0]]
    >>> folded = fold_polygon(square, Line(0.0, 4.0))  # fold the 4 px strip at x < 4 over
    >>> folded.outline.area, round(folded.flap_fraction, 2)
    (60.0, 0.4)
    >>> sorted(set(folded.labels.tolist()))  # base outline and the fold line; the flap hides
    [0, 2]
    >>> fold_polygon(square, Line(0.0, 20.0))
    Traceback (most recent call last):
    ...
    garment_perception.errors.DegenerateContourError: the fold line does not cross the polygon
    """
    if flap not in ("smaller", "larger", "positive", "negative"):
        raise ValueError("flap must be 'smaller', 'larger', 'positive' or 'negative', "
                         f"got {flap!r}")
    contour = points if isinstance(points, Contour) else Contour(points)
    poly = polygon_region(contour)
    try:
        return _fold(poly, line, flap)
    except shapely.errors.GEOSException as exc:  # near-degenerate overlays (GEOS rounding)
        raise DegenerateContourError(f"the fold could not be computed ({exc})") from None


def _fold(poly, line: Line, flap: str) -> FoldedPolygon:
    positive, negative = (shapely.intersection(poly, _half_plane(line, poly, s))
                          for s in (1.0, -1.0))
    if min(positive.area, negative.area) <= _SLIVER * poly.area:
        raise DegenerateContourError("the fold line does not cross the polygon")
    lift_positive = {"smaller": positive.area <= negative.area,
                     "larger": positive.area > negative.area,
                     "positive": True, "negative": False}[flap]
    lifted, base = (positive, negative) if lift_positive else (negative, positive)
    reflected = _reflect(lifted, line)
    union = shapely.union(base, reflected)
    pieces = [g for g in shapely.get_parts(union) if g.area > _SLIVER * poly.area]
    if len(pieces) != 1:
        raise DegenerateContourError(
            f"the folded shape falls apart into {len(pieces)} pieces; fold along another line")
    outline = Contour(np.asarray(pieces[0].exterior.coords)[:-1])
    labels = label_outline(outline.points, line, base)
    return FoldedPolygon(outline, labels, line, base, reflected,
                         float(lifted.area / poly.area))


def label_outline(points, line: Line, base, *, tolerance: float = 1e-6) -> np.ndarray:
    """Label each edge ``points[i] -> points[i + 1]`` of a folded outline by its origin.

    Parameters
    ----------
    points : array_like of shape (n, 2)
        The closed folded outline, ``(x, y)``.
    line : Line
        The fold line.
    base : shapely Geometry
        The part that stayed in place.
    tolerance : float, default 1e-6
        Distance (relative to the outline's size) within which an edge's midpoint lies on the
        fold line or on the base's boundary.

    Returns
    -------
    ndarray of shape (n,), int8
        :data:`AXIS` for midpoints on the line, else :data:`BASE` on the base's boundary,
        else :data:`FLAP`.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    mid = (pts + np.roll(pts, -1, axis=0)) / 2.0
    eps = tolerance * max(float(np.ptp(pts, axis=0).max()), 1.0)
    on_axis = np.abs(line.signed_distance(mid)) <= eps
    on_base = shapely.distance(shapely.points(mid), shapely.boundary(base)) <= eps
    labels = np.where(on_base, BASE, FLAP).astype(np.int8)
    labels[on_axis] = AXIS
    return labels


def random_fold_line(points, rng: np.random.Generator, *, samples: int = 120,
                     min_flap: float = 0.1, max_tries: int = 200) -> Line:
    """Draw a fold line through two random outline points, as the report's protocol does.

    A line is kept when folding the smaller part over leaves one piece and that part holds
    at least ``min_flap`` of the area (a fold that hides a sliver is no fold to detect).

    Parameters
    ----------
    points : array_like of shape (N, 2) or Contour
        The flat polygon, ``(x, y)``.
    rng : numpy.random.Generator
        The source of randomness (seed it for a reproducible fold).
    samples : int, default 120
        The two points are drawn from this many points evenly spaced along the outline.
    min_flap : float, default 0.1
        Smallest area fraction of the folded part.
    max_tries : int, default 200
        Pairs drawn before giving up.

    Returns
    -------
    Line

    Raises
    ------
    DegenerateContourError
        If no acceptable line is found in ``max_tries`` draws.

    Examples
    --------
    >>> square = [[0, 0], [0, 10], [10, 10], [10, 0]]
    >>> line = random_fold_line(square, np.random.default_rng(0))
    >>> fold_polygon(square, line).flap_fraction >= 0.1
    True
    """
    contour = points if isinstance(points, Contour) else Contour(points)
    pts = contour.resample(samples).points
    for _ in range(max_tries):
        i, j = rng.choice(len(pts), size=2, replace=False)
        if np.allclose(pts[i], pts[j]):
            continue
        line = Line.through(pts[i], pts[j])
        try:
            folded = fold_polygon(contour, line)
        except DegenerateContourError:
            continue
        if folded.flap_fraction >= min_flap:
            return line
    raise DegenerateContourError(f"no fold line found in {max_tries} draws")


def _half_plane(line: Line, poly, side: float):
    """Return a rectangle covering the polygon where ``side * distance >= 0``."""
    x0, y0, x1, y1 = poly.bounds
    reach = 2.0 * (np.hypot(x1 - x0, y1 - y0) + abs(line.rho) + 1.0)
    c, d, n = line.normal * line.rho, line.direction * reach, line.normal * (side * reach)
    return shapely.Polygon([c - d, c + d, c + d + n, c - d + n])


def _reflect(geometry, line: Line):
    """Reflect a shapely geometry across a line (an affine map with determinant -1)."""
    nx, ny = line.normal
    # p' = p - 2 (n.p - rho) n
    a, b, d, e = 1 - 2 * nx * nx, -2 * nx * ny, -2 * nx * ny, 1 - 2 * ny * ny
    xoff, yoff = 2 * line.rho * nx, 2 * line.rho * ny
    return affinity.affine_transform(geometry, [a, b, d, e, xoff, yoff])

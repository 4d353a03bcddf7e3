"""Straight lines in the image plane, in the polar form fold axes are reported in.

Convention: a line is ``(theta, rho)`` with ``x cos(theta) + y sin(theta) = rho``, theta in
``[0, pi)``, ``(x, y)`` in pixels, origin top-left, y down (OpenCV's Hough form). ``theta``
is the direction of the line's normal: 0 is a vertical line, ``pi / 2`` a horizontal one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from garment_perception.errors import DegenerateContourError
from garment_perception.geometry.contour import polygon_region

__all__ = ["Line", "line_difference"]


@dataclass(frozen=True)
class Line:
    """An infinite straight line ``x cos(theta) + y sin(theta) = rho``.

    Parameters
    ----------
    theta : float
        Angle of the normal in radians; any value is folded into ``[0, pi)`` (with ``rho``
        negated when the normal is flipped).
    rho : float
        Signed distance of the line from the origin, in pixels.

    Examples
    --------
    >>> line = Line.through((0, 5), (10, 5))  # horizontal, 5 px below the origin
    >>> round(line.theta, 4), round(line.rho, 4)
    (1.5708, 5.0)
    >>> line.signed_distance([[3, 8], [3, 5]]).round(6)
    array([3., 0.])
    """

    theta: float
    rho: float

    def __post_init__(self):
        theta, rho = float(self.theta), float(self.rho)
        if not (np.isfinite(theta) and np.isfinite(rho)):
            raise ValueError(f"a line needs finite theta and rho, got {theta!r}, {rho!r}")
        turns = np.floor(theta / np.pi)
        theta -= turns * np.pi
        if int(turns) % 2:
            rho = -rho
        if theta >= np.pi:  # rounding of theta just below a multiple of pi
            theta, rho = 0.0, -rho
        object.__setattr__(self, "theta", float(theta))
        object.__setattr__(self, "rho", float(rho))

    @classmethod
    def through(cls, p, q) -> Line:
        """Return the line through two distinct points ``(x, y)``.

        Raises
        ------
        DegenerateContourError
            If the points coincide.
        """
        p, q = np.asarray(p, dtype=np.float64), np.asarray(q, dtype=np.float64)
        d = q - p
        length = float(np.hypot(*d))
        if not length > 1e-12:
            raise DegenerateContourError(f"a line needs two distinct points, got {p} twice")
        normal = np.array([-d[1], d[0]]) / length
        return cls(float(np.arctan2(normal[1], normal[0])), float(normal @ p))

    @property
    def normal(self) -> np.ndarray:
        """Ndarray of shape (2,): the unit normal ``(cos(theta), sin(theta))``."""
        return np.array([np.cos(self.theta), np.sin(self.theta)])

    @property
    def direction(self) -> np.ndarray:
        """Ndarray of shape (2,): a unit vector along the line."""
        return np.array([-np.sin(self.theta), np.cos(self.theta)])

    def signed_distance(self, points) -> np.ndarray:
        """Signed distance of each point ``(x, y)`` from the line (positive on the normal's side).

        Returns an ndarray of shape (N,), float64.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return pts @ self.normal - self.rho

    def reflect(self, points) -> np.ndarray:
        """Mirror points ``(x, y)`` across the line; returns an ndarray of shape (N, 2)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return pts - 2.0 * self.signed_distance(pts)[:, None] * self.normal

    def shifted_origin(self, origin) -> Line:
        """Return the same line with ``rho`` measured from ``origin`` ``(x, y)``."""
        return Line(self.theta, self.rho - float(np.asarray(origin, dtype=np.float64)
                                                 @ self.normal))

    def transformed(self, matrix) -> Line:
        """Return the image of the line under a 2x3 affine ``matrix`` acting on ``(x, y)``."""
        m = np.asarray(matrix, dtype=np.float64).reshape(2, 3)
        p = self.normal * self.rho
        a, b = p @ m[:, :2].T + m[:, 2], (p + self.direction) @ m[:, :2].T + m[:, 2]
        return Line.through(a, b)

    def segments_inside(self, polygon) -> np.ndarray:
        """Pieces of the line inside a polygon.

        Parameters
        ----------
        polygon : array_like of shape (N, 2) or shapely Polygon
            The region, vertices ``(x, y)``.

        Returns
        -------
        ndarray of shape (K, 2, 2), float64
            Each piece as its two end points ``(x, y)``, longest first; ``K = 0`` when the
            line misses the polygon.
        """
        poly = polygon if isinstance(polygon, shapely.Geometry) else polygon_region(polygon)
        x0, y0, x1, y1 = poly.bounds
        reach = 2.0 * (np.hypot(x1 - x0, y1 - y0) + abs(self.rho) + 1.0)
        centre = self.normal * self.rho
        chord = shapely.LineString([centre - reach * self.direction,
                                    centre + reach * self.direction])
        parts = shapely.get_parts(shapely.intersection(chord, poly))
        pieces = [np.asarray(g.coords)[[0, -1]] for g in parts
                  if isinstance(g, shapely.LineString) and g.length > 0]
        pieces.sort(key=lambda s: -np.hypot(*(s[1] - s[0])))
        return np.array(pieces, dtype=np.float64).reshape(-1, 2, 2)


def line_difference(a: Line, b: Line) -> tuple[float, float]:
    """Distance between two lines as ``(|d rho|, |d theta|)``.

    The angle difference is taken modulo pi (a line has no direction); when it is smaller
    the other way round, ``rho`` of one line is negated to compare like with like.

    Returns
    -------
    (float, float)
        ``|d rho|`` in the units of ``rho``, ``|d theta|`` in radians, at most ``pi / 2``.

    Examples
    --------
    >>> a, b = Line(0.01, 10.0), Line(np.pi - 0.01, -10.5)
    >>> [round(v, 4) for v in line_difference(a, b)]
    [0.5, 0.02]
    """
    d = abs(a.theta - b.theta)
    if d <= np.pi / 2:
        return abs(a.rho - b.rho), float(d)
    return abs(a.rho + b.rho), float(np.pi - d)

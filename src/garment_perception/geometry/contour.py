"""An immutable closed contour and the operations on it that shape matching needs.

Convention (stated once here, and in every Returns section): points are ``(x, y)`` in
pixels, origin top-left, y down, as OpenCV gives them. A :class:`Contour` is closed, has no
repeated last point and runs counter-clockwise *as seen on screen*.
"""

from __future__ import annotations

import cv2
import numpy as np
import shapely
from scipy.ndimage import gaussian_filter1d

from garment_perception.errors import DegenerateContourError

__all__ = ["Contour", "equivalent_major_axis", "polygon_region", "signed_area"]

#: Fewest distinct points a contour may have.
MIN_POINTS = 3


class Contour:
    """A closed, counter-clockwise (on screen) outline of a shape.

    Parameters
    ----------
    points : array_like of shape (N, 2)
        Vertices ``(x, y)`` in pixels, image origin top-left, y down. The closing point may be
        repeated; consecutive duplicates are dropped and the order is reversed if needed so
        that the outline runs counter-clockwise on screen.

    Raises
    ------
    DegenerateContourError
        If ``points`` is not an ``(N, 2)`` array of finite numbers, has fewer than three
        distinct points, or encloses no area (all points collinear).

    Notes
    -----
    The point array is read-only; every operation returns a new contour, so a contour can be
    shared between threads and cached safely.

    Examples
    --------
    >>> c = Contour([[0, 0], [0, 10], [10, 10], [10, 0]])
    >>> c.area, c.perimeter
    (100.0, 40.0)
    >>> Contour([[0, 0], [1, 1], [2, 2]])
    Traceback (most recent call last):
    ...
    garment_perception.errors.DegenerateContourError: contour encloses no area ...
    """

    __slots__ = ("_points",)

    def __init__(self, points):
        pts = _as_points(points)
        pts = _drop_repeats(pts)
        if len(pts) < MIN_POINTS:
            raise DegenerateContourError(
                f"contour has {len(pts)} distinct points; at least {MIN_POINTS} are needed"
            )
        area = signed_area(pts)
        scale = np.ptp(pts, axis=0).max()
        if abs(area) <= 1e-12 * scale * scale:
            raise DegenerateContourError(
                f"contour encloses no area (its {len(pts)} points are collinear)"
            )
        if area > 0:  # clockwise on screen (y down): reverse, keeping the start point
            pts = np.concatenate([pts[:1], pts[:0:-1]])
        pts.setflags(write=False)
        self._points = pts

    # -- properties ---------------------------------------------------------------------
    @property
    def points(self) -> np.ndarray:
        """Ndarray of shape (N, 2), float64: the vertices ``(x, y)``, read-only."""
        return self._points

    def __len__(self) -> int:
        return len(self._points)

    def __repr__(self) -> str:
        return f"Contour(n={len(self)}, area={self.area:.1f}, perimeter={self.perimeter:.1f})"

    def __eq__(self, other) -> bool:
        return isinstance(other, Contour) and np.array_equal(self._points, other._points)

    def __hash__(self) -> int:
        return hash(self._points.tobytes())

    @property
    def area(self) -> float:
        """float: the enclosed area in square pixels (positive)."""
        return float(abs(signed_area(self._points)))

    @property
    def perimeter(self) -> float:
        """float: the length of the closed outline in pixels."""
        return float(_edge_lengths(self._points).sum())

    @property
    def centroid(self) -> np.ndarray:
        """Ndarray of shape (2,), float64: the area centroid ``(x, y)``."""
        p, q = self._points, np.roll(self._points, -1, axis=0)
        cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
        a = cross.sum() / 2.0
        return ((p + q) * cross[:, None]).sum(axis=0) / (6.0 * a)

    # -- operations ---------------------------------------------------------------------
    def resample(self, n: int) -> Contour:
        """Return ``n`` points spaced evenly by arc length, starting at the first vertex.

        Every returned point lies exactly on this contour's outline.

        Parameters
        ----------
        n : int
            Number of points, at least 3.

        Returns
        -------
        Contour
            ``n`` vertices ``(x, y)`` in pixels.

        Examples
        --------
        >>> square = Contour([[0, 0], [0, 4], [4, 4], [4, 0]])
        >>> square.resample(8).points[:3]
        array([[0., 0.],
               [0., 2.],
               [0., 4.]])
        """
        n = _check_count(n, "n")
        return Contour._trusted(resample_closed(self._points, n))

    def smooth(self, sigma: float) -> Contour:
        """Return the contour smoothed by a circular Gaussian of ``sigma`` vertices.

        Parameters
        ----------
        sigma : float
            Standard deviation of the Gaussian, in vertices (not pixels); 0 returns a copy.

        Returns
        -------
        Contour
            Same number of vertices ``(x, y)`` in pixels.
        """
        if not np.isfinite(sigma) or sigma < 0:
            raise ValueError(f"sigma must be a finite number >= 0, got {sigma!r}")
        if sigma == 0:
            return self
        smoothed = gaussian_filter1d(self._points, sigma, axis=0, mode="wrap")
        return Contour(smoothed)

    def simplify(self, tolerance: float) -> Contour:
        """Return the Douglas-Peucker simplification (OpenCV ``approxPolyDP``).

        Parameters
        ----------
        tolerance : float
            Largest distance, in pixels, of a dropped vertex from the simplified outline.

        Returns
        -------
        Contour
            A subset of the vertices ``(x, y)`` in pixels (rounded to float32).

        Raises
        ------
        DegenerateContourError
            If the tolerance is so large that fewer than three vertices remain.

        Examples
        --------
        >>> c = Contour([[0, 0], [0, 5], [0, 10], [10, 10], [10, 0]])
        >>> len(c.simplify(0.5))
        4
        """
        if not np.isfinite(tolerance) or tolerance < 0:
            raise ValueError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
        # OpenCV's C++ implementation is ~100x faster than a Python loop; it takes float32,
        # which is exact for pixel contours and within 1e-7 relative otherwise.
        curve = self._points.astype(np.float32).reshape(-1, 1, 2)
        approx = cv2.approxPolyDP(curve, float(tolerance), True).reshape(-1, 2)
        approx = approx.astype(np.float64)
        # OpenCV may start the result elsewhere: keep this contour's start point first
        first = np.argmin(np.hypot(*(approx - self._points[0]).T))
        return Contour(np.roll(approx, -first, axis=0))

    def mirrored(self) -> Contour:
        """Return the mirror image about the vertical line through the centroid.

        The vertex order is reversed so the result still runs counter-clockwise on screen.

        Returns
        -------
        Contour
            Same vertices ``(x, y)`` in pixels, reflected.
        """
        pts = self._points.copy()
        pts[:, 0] = 2.0 * self.centroid[0] - pts[:, 0]
        return Contour(pts)

    def shifted(self, k: int) -> Contour:
        """Return the same outline starting at vertex ``k`` (any integer, taken mod N).

        Returns
        -------
        Contour
            Same vertices ``(x, y)``, cyclically shifted.
        """
        return Contour._trusted(np.roll(self._points, -int(k), axis=0))

    def transformed(self, *, rotation: float = 0.0, scale: float = 1.0, translation=(0.0, 0.0)):
        """Return the contour rotated about its centroid, scaled and translated.

        Parameters
        ----------
        rotation : float
            Angle in radians, counter-clockwise as seen on screen.
        scale : float
            Positive scale factor about the centroid.
        translation : tuple of float
            Offset ``(dx, dy)`` in pixels, applied last.

        Returns
        -------
        Contour
            Vertices ``(x, y)`` in pixels.
        """
        if not scale > 0:
            raise ValueError(f"scale must be positive, got {scale!r}")
        c = self.centroid
        # On screen (y down) a counter-clockwise turn by `rotation` is a clockwise one in
        # the maths convention, hence the sign.
        cos, sin = np.cos(-rotation), np.sin(-rotation)
        rot = np.array([[cos, -sin], [sin, cos]])
        pts = (self._points - c) @ rot.T * scale + c + np.asarray(translation, dtype=float)
        return Contour(pts)

    def normalized(self) -> Contour:
        """Return the contour moved to centroid (0, 0) and scaled to unit area.

        Returns
        -------
        Contour
            Vertices ``(x, y)`` in units of ``sqrt(area)``.
        """
        return Contour._trusted((self._points - self.centroid) / np.sqrt(self.area))

    # -- internals ----------------------------------------------------------------------
    @classmethod
    def _trusted(cls, pts: np.ndarray) -> Contour:
        """Wrap points already known to be valid and counter-clockwise (no checks)."""
        obj = cls.__new__(cls)
        pts = np.ascontiguousarray(pts, dtype=np.float64)
        pts.setflags(write=False)
        obj._points = pts
        return obj


def signed_area(points) -> float:
    """Shoelace area of a closed polygon in image coordinates (y down).

    Parameters
    ----------
    points : array_like of shape (N, 2)
        Vertices ``(x, y)``.

    Returns
    -------
    float
        Negative for a polygon that runs counter-clockwise on screen, positive for
        clockwise, 0 for fewer than three points.

    Examples
    --------
    >>> signed_area([[0, 0], [0, 1], [1, 1], [1, 0]])  # down, right, up: CCW on screen
    -1.0
    >>> signed_area([])
    0.0
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 3:
        return 0.0
    q = np.roll(p, -1, axis=0)
    return float((p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]).sum() / 2.0)


def equivalent_major_axis(contour) -> float:
    """Major axis length of the ellipse with the region's second moments (pixels).

    The report normalises fold-axis distances by it. Returns ``4 sqrt(lambda_max)`` of the
    region's covariance.

    Parameters
    ----------
    contour : Contour or array_like of shape (N, 2)
        The region's outline ``(x, y)``.

    Examples
    --------
    >>> round(equivalent_major_axis(Contour([[0, 0], [0, 10], [40, 10], [40, 0]])), 3)
    46.188
    """
    pts = contour.points if isinstance(contour, Contour) else np.asarray(contour, float)
    m = cv2.moments(pts.astype(np.float32).reshape(-1, 1, 2))  # exact (Green)
    cov = np.array([[m["mu20"], m["mu11"]], [m["mu11"], m["mu02"]]]) / m["m00"]
    return float(4.0 * np.sqrt(np.linalg.eigvalsh(cov).max()))


def polygon_region(points) -> shapely.Geometry:
    """Return the region a closed outline encloses, as a valid shapely geometry.

    A traced outline can touch itself at a pixel (a thin bridge of the mask), which makes
    an invalid polygon that GEOS refuses to clip; such a polygon is repaired with
    ``shapely.make_valid`` (it may become a MultiPolygon).

    Parameters
    ----------
    points : array_like of shape (N, 2) or Contour
        Vertices ``(x, y)``.

    Returns
    -------
    shapely Polygon or MultiPolygon

    Examples
    --------
    >>> bowtie = polygon_region([[0, 0], [2, 2], [2, 0], [0, 2]])
    >>> bowtie.geom_type, bowtie.area
    ('MultiPolygon', 2.0)
    """
    pts = points.points if isinstance(points, Contour) else np.asarray(points, dtype=float)
    poly = shapely.Polygon(pts)
    return poly if poly.is_valid else shapely.make_valid(poly)


def resample_closed(points: np.ndarray, n: int) -> np.ndarray:
    """Return ``n`` points evenly spaced by arc length along a closed polyline.

    Complexity O(N + n).

    Parameters
    ----------
    points : ndarray of shape (N, 2), float64
        Vertices ``(x, y)`` of a closed polyline with no repeated point.
    n : int
        Number of output points.

    Returns
    -------
    ndarray of shape (n, 2), float64
        Points ``(x, y)`` on the polyline; the first is ``points[0]``.
    """
    closed = np.vstack([points, points[:1]])
    s = np.concatenate([[0.0], np.cumsum(_edge_lengths(points))])
    t = np.arange(n) * (s[-1] / n)
    return np.column_stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])])


def _edge_lengths(pts: np.ndarray) -> np.ndarray:
    return np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)


def _as_points(points) -> np.ndarray:
    try:
        pts = np.array(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DegenerateContourError(f"contour points are not numeric: {exc}") from None
    if pts.size == 0:
        raise DegenerateContourError("contour is empty; at least 3 points are needed")
    if pts.ndim == 3 and pts.shape[1] == 1:  # OpenCV's (N, 1, 2)
        pts = pts[:, 0, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise DegenerateContourError(
            f"contour points must have shape (N, 2), got {pts.shape}"
        )
    if not np.isfinite(pts).all():
        raise DegenerateContourError("contour points must be finite (found NaN or inf)")
    return pts


def _drop_repeats(pts: np.ndarray) -> np.ndarray:
    keep = np.any(np.diff(pts, axis=0) != 0, axis=1)
    pts = pts[np.concatenate([[True], keep])]
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    return np.ascontiguousarray(pts)


def _check_count(n, name: str) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < MIN_POINTS:
        raise ValueError(f"{name} must be an integer >= {MIN_POINTS}, got {n!r}")
    return int(n)

"""A hanging towel read by folding a rectangle until it looks the same (beyond the report).

The report's rules and indicators name the edges one at a time. Where the towel shows
itself as flat layers (the sides at the lowest point ``L`` meet at a right angle), the
whole unfolded towel is known instead: it is the rectangle whose diagonal runs from the
grasp point ``G`` to ``L`` and whose sides at ``L`` run along the two seen there
(:func:`unfolded_rectangle`). The layer holding ``L`` never moves, and every fold that
starts at ``G`` turns the cloth on the far side of a line through ``G`` over onto the
near side, in front or behind (:func:`fold_stack`). So the folds can be searched for:
fold the rectangle along lines through ``G`` taken from the chains seen there, draw the
borders the folded stack shows (:func:`visible_borders`), and keep the folding whose
borders agree best with the edges seen (:func:`border_agreement`). A folding that
explains every edge names each edge (which side of the rectangle it is, or a fold) and
tells on which half of the unfolded towel each layer lies.

This is analysis by synthesis: it asks more of the image than the report's rules (flat
layers, straight borders, a right angle at ``L``) and answers only where the agreement
is near-perfect (:func:`explain_by_folds`); elsewhere the rules and indicators decide
alone.

The search (:func:`explain_by_folds`): the last fold through ``G`` bounds the whole
towel, so it lies along one of the two outermost chains at ``G``. An earlier fold's line
is seen at ``G`` as it was laid, or as the later folds turned it over; so each chain
seen at ``G``, turned back through the later folds in every way they could have turned
it, gives a candidate for the earlier line. Which way each flap went (in front or
behind) does not change the outline, so it is tried only for the foldings whose outline
matches the one seen. One fold lower down (not through ``G``, the held corner staying
put) may come last: its line lies along an outline edge the whole towel keeps to one
side of.

Every layer of a folded rectangle is convex (a convex polygon cut by a line, and turned
over, stays convex). The search keeps its stacks as arrays of convex polygons and
folds, hides and compares them in compiled kernels (:mod:`._folds_nb`); the public
functions take and give the same layers as ``(corners, map)`` pairs.
"""

from __future__ import annotations

import bisect
import functools
import itertools
import math
import typing
from dataclasses import dataclass

import numpy as np
import shapely

from garment_perception.towel._folds_nb import (
    agreement_kernel,
    border_share_kernel,
    clipped_areas_kernel,
    first_near_layer_kernel,
    flap_orders_agreement_kernel,
    flap_orders_kernel,
    fold_stack_kernel,
    labelled_stretches_kernel,
    layer_shadows_kernel,
    nearest_segments_kernel,
    overlap_rows_kernel,
    row_crossings_kernel,
)

__all__ = [
    "FoldExplanation",
    "border_agreement",
    "border_labels",
    "explain_by_folds",
    "fold_stack",
    "foldings",
    "layer_halves",
    "unfolded_rectangle",
    "visible_borders",
]

FOLD_LINE = -1  # the label of a border that is a fold, not a side of the rectangle
_MIN_AREA = 4.0  # square pixels: smaller pieces are not seen as layers
_GRID = 1e-6  # pixels: overlays snap-round to this (layer borders meet at a hair's breadth)


@dataclass(frozen=True)
class FoldExplanation:
    """A folding of the unfolded towel that shows the edges seen.

    Attributes
    ----------
    rectangle : ndarray of shape (4, 2), float64
        The unfolded towel's corners ``G, A, L, B`` (pixels, ``(x, y)``), ``A`` along
        the first side at ``L`` given to :func:`unfolded_rectangle`. Its sides are
        numbered 0 to 3: ``G-A``, ``A-L``, ``L-B``, ``B-G``.
    folds : tuple of (ndarray of shape (2,), ndarray of shape (2,))
        Each fold's line, in folding order: a point and a unit direction (pixels, in the
        frame of the layer holding ``L``).
    to_front : tuple of bool
        Whether each fold laid its flap in front of the rest.
    turned : bool
        Whether the stack is seen from its back (a flap holding ``L`` was lifted: seen
        from the front, that is the other flap lifted and the towel turned around).
    pieces : tuple of (ndarray of shape (K, 2), ndarray of shape (3, 3))
        The layers, front to back: each one's corners as it hangs (pixels) and the map
        from the unfolded towel to there.
    agreement : float
        :func:`border_agreement` of the borders shown and the edges seen, in [0, 1].
    residual : float
        Pixels: the farthest a point of the borders shown or of the edges seen lies from
        the other set, at most the agreement's tolerance (0 for borders laid exactly on
        the edges seen).
    """

    rectangle: np.ndarray
    folds: tuple
    to_front: tuple
    turned: bool
    pieces: tuple
    agreement: float
    residual: float = 0.0

    def borders(self) -> list:
        """Return the visible borders: :func:`visible_borders` of :attr:`pieces`."""
        return visible_borders(self.pieces, self.rectangle)

    def creases(self, *, tolerance: float = 0.5) -> list:
        """Return where the towel is folded, on the unfolded towel.

        Each layer's border, mapped back onto :attr:`rectangle` (the towel laid out
        flat, in its pixels), runs along a side of the towel or along a crease; the
        creases are the stretches along no side (within ``tolerance`` pixels). A crease
        bounds a layer on each side of it and is listed once; a fold across earlier
        folds leaves several stretches.

        Returns
        -------
        list of ndarray of shape (2, 2)
            Segments ``[[x0, y0], [x1, y1]]``, in pixels of :attr:`rectangle`.

        Examples
        --------
        A towel folded once, from ``G`` to the middle of side ``A-L``:

        >>> R = unfolded_rectangle([0, 0], [30, 40], np.arctan2(0, -1))
        >>> d = (R[1] + R[2]) / 2 - R[0]
        >>> pieces = tuple(fold_stack([(R, np.eye(3))], R[0], d, keep_xy=R[2],
        ...                           to_front=True))
        >>> once = FoldExplanation(R, ((R[0], d / np.hypot(*d)),), (True,), False, pieces,
        ...                        1.0)
        >>> [c.round(6).tolist() for c in once.creases()]
        [[[0.0, 0.0], [15.0, 40.0]]]
        """
        out = {}
        for corners, A in self.pieces:
            a = (np.asarray(corners) - A[:2, 2]) @ np.linalg.inv(A[:2, :2]).T
            b = np.roll(a, -1, axis=0)
            crease = _sides_of(a, b, self.rectangle, tolerance) == FOLD_LINE
            for p, q in zip(a[crease], b[crease], strict=True):
                p, q = sorted((p, q), key=tuple)
                out.setdefault((*np.round(p, 3), *np.round(q, 3)), np.array([p, q]))
        return [out[k] for k in sorted(out)]


def unfolded_rectangle(grasp_xy, lowest_xy, side_heading: float) -> np.ndarray:
    """Return the unfolded towel: the rectangle with diagonal ``G-L`` and a side at ``L``.

    Parameters
    ----------
    grasp_xy, lowest_xy : array_like of shape (2,)
        ``G`` and ``L`` in pixels.
    side_heading : float
        Radians: the image direction ``atan2(dy, dx)`` of one side leaving ``L``.

    Returns
    -------
    ndarray of shape (4, 2), float64
        Corners ``G, A, L, B`` in pixels, ``(x, y)``: ``A`` is the foot of the
        perpendicular from ``G`` onto the side's line, ``B = G + L - A``. A side along
        the diagonal gives a degenerate rectangle (``A == L``).

    Examples
    --------
    >>> unfolded_rectangle([0, 0], [3, 4], np.arctan2(0, -1)).round(9).tolist()
    [[0.0, 0.0], [0.0, 4.0], [3.0, 4.0], [3.0, 0.0]]
    """
    G = np.asarray(grasp_xy, dtype=np.float64)
    L = np.asarray(lowest_xy, dtype=np.float64)
    u = np.array([np.cos(side_heading), np.sin(side_heading)])
    A = L + ((G - L) @ u) * u
    return np.array([G, A, L, G + L - A])


def _corners(polygon) -> np.ndarray:
    """Return a layer's corners, (K, 2) float64, from a polygon or an array of them."""
    if isinstance(polygon, shapely.Polygon):
        return np.ascontiguousarray(shapely.get_coordinates(polygon.exterior)[:-1])
    return np.ascontiguousarray(polygon, dtype=np.float64)


def _area(geometry) -> shapely.Geometry:
    """Return the polygons of an overlay's result (snap-rounding can leave slivers as lines)."""
    return shapely.multipolygons([q for q in shapely.get_parts(geometry)
                                  if isinstance(q, shapely.Polygon)])


class _OutlineGate:
    """Whether a stack's outline overlaps a polygon well (intersection over union).

    Estimated by pixel rows (:func:`~._folds_nb.overlap_rows_kernel`: within 1.7e-3 of
    the overlay's value on the stacks of the layered development towels); an estimate
    within ``margin`` of the threshold is estimated again on ``fine`` rows a pixel
    (within 3e-5 there at 4), and only one within ``fine_margin`` of it is settled by
    GEOS. O(rows P V) a stack.
    """

    def __init__(self, polygon, threshold: float, margin: float = 3e-3,
                 fine_margin: float = 2e-4, fine: int = 4):
        self.polygon, self.threshold = polygon, threshold
        self.margins, self.fine = (margin, fine_margin), fine
        self.rings = [shapely.get_coordinates(r)[:-1] for r in shapely.get_rings(
            shapely.get_parts(polygon))]
        self.tables = [self._rows(1)]  # the fine rows' table is made when first needed

    def _rows(self, per_pixel: int) -> tuple:
        """Return the crossings of ``per_pixel`` rows a pixel with the polygon, and its area.

        The rows of the polygon stretched by ``per_pixel`` along y: the same
        intersection over union, on rows that lie closer.
        """
        stretch = np.array([1.0, per_pixel])
        xy = np.ascontiguousarray(np.concatenate(self.rings) * stretch) if self.rings \
            else np.zeros((0, 2))
        ring_starts = np.zeros(len(self.rings) + 1, dtype=np.int64)
        np.cumsum([len(r) for r in self.rings], out=ring_starts[1:])
        top, bottom = (xy[:, 1].min(), xy[:, 1].max()) if len(xy) else (0.0, 0.0)
        first_row = int(np.floor(top)) - 1
        xs, offsets = row_crossings_kernel(xy, ring_starts, first_row,
                                           int(np.ceil(bottom)) + 2 - first_row)
        # each row's crossings pair up (in, out): the rows' inside lengths, summed
        return stretch, xs, offsets, first_row, float(xs[1::2].sum() - xs[::2].sum())

    def _iou(self, table: tuple, xy: np.ndarray, starts: np.ndarray) -> float:
        stretch, xs, offsets, first_row, area = table
        xy = xy if stretch[1] == 1 else np.ascontiguousarray(xy * stretch)
        union, both = overlap_rows_kernel(xy, starts, xs, offsets, first_row)
        return both / max(union + area - both, 1e-12)

    def passes(self, xy: np.ndarray, starts: np.ndarray) -> bool:
        for level, margin in enumerate(self.margins):
            if level == len(self.tables):
                self.tables.append(self._rows(self.fine))
            iou = self._iou(self.tables[level], xy, starts)
            if abs(iou - self.threshold) > margin:
                return bool(iou >= self.threshold)
        layers = shapely.polygons(shapely.linearrings(
            xy, indices=np.repeat(np.arange(len(starts) - 1), np.diff(starts))))
        union = _area(shapely.union_all(layers, grid_size=_GRID))
        both = _overlap_area(union, self.polygon)
        return bool(both >= self.threshold * (shapely.area(union)
                                              + shapely.area(self.polygon) - both))


def _overlap_area(a, b) -> float:
    """Return the area of ``a`` and ``b``'s intersection, snap-rounded only if GEOS needs it."""
    try:
        return float(shapely.area(shapely.intersection(a, b)))
    except shapely.errors.GEOSException:  # edges a hair's breadth apart GEOS cannot node
        return float(shapely.area(shapely.intersection(a, b, grid_size=_GRID)))


def fold_stack(pieces: list, point, direction, *, keep_xy, to_front: bool) -> list | None:
    """Fold a stack of layers along a line, the side holding ``keep_xy`` staying put.

    Parameters
    ----------
    pieces : list of (ndarray of shape (K, 2) or shapely.Polygon, ndarray of shape (3, 3))
        The layers front to back: each one's corners as it hangs (a convex polygon, as
        every layer of a folded rectangle is) and the affine map from the unfolded
        towel to there.
    point, direction : array_like of shape (2,)
        The fold line: a point on it and its direction (any length).
    keep_xy : array_like of shape (2,)
        A point off the line on the side that stays (``L`` for a fold through ``G``,
        ``G`` for a fold lower down).
    to_front : bool
        Whether the flap is laid in front of the rest (else behind).

    Returns
    -------
    list of (ndarray of shape (K, 2), ndarray of shape (3, 3)) or None
        The folded stack front to back (turned over, the flap's layers come in reverse
        order; parts of at most 4 square pixels dropped); None if the line does not cut
        the stack in two.

    Notes
    -----
    Each convex layer is cut by the line in one pass over its corners: O(P V) for P
    layers of V corners.

    Examples
    --------
    A square folded in half along its diagonal leaves one triangle twice:

    >>> square = [(shapely.box(0, 0, 10, 10), np.eye(3))]
    >>> folded = fold_stack(square, (0, 0), (1, 1), keep_xy=(10, 0), to_front=True)
    >>> [round(shapely.Polygon(p).area) for p, _ in folded]
    [50, 50]
    >>> fold_stack(square, (20, 0), (0, 1), keep_xy=(0, 0), to_front=True) is None
    True
    """
    folded = _fold(_as_stack(pieces), point, direction, keep_xy, to_front)
    return None if folded is None else _as_pieces(folded)


def _as_stack(pieces) -> tuple:
    """Return layers as one stack of arrays: ``(xy, starts, maps, ids)``.

    ``xy`` (V, 2) holds the layers' corners one after the other, layer ``k`` at
    ``xy[starts[k]:starts[k + 1]]``; ``maps`` (P, 3, 3) their affine maps; ``ids`` (P,)
    their names, 0 to P - 1 (folds name the parts: :func:`~._folds_nb.fold_stack_kernel`).
    """
    corners = [_corners(p) for p, _ in pieces]
    starts = np.zeros(len(corners) + 1, dtype=np.int64)
    np.cumsum([len(c) for c in corners], out=starts[1:])
    xy = np.ascontiguousarray(np.concatenate(corners)) if corners else np.zeros((0, 2))
    return (xy, starts, np.array([A for _, A in pieces]).reshape(-1, 3, 3),
            np.arange(len(corners), dtype=np.int64))


def _as_pieces(stack: tuple) -> list:
    """Return a stack of arrays (:func:`_as_stack`) as a list of ``(corners, map)``."""
    xy, starts, maps, _ = stack
    return [(xy[starts[k]:starts[k + 1]], maps[k]) for k in range(len(maps))]


def _fold(stack: tuple, point, direction, keep_xy, to_front: bool) -> tuple | None:
    """:func:`fold_stack` on a stack of arrays (:func:`_as_stack`)."""
    d = np.asarray(direction, dtype=np.float64)
    folded = fold_stack_kernel(*stack, np.asarray(point, dtype=np.float64),
                               d / math.hypot(d[0], d[1]),
                               np.asarray(keep_xy, dtype=np.float64), bool(to_front),
                               _MIN_AREA)
    return folded if len(folded[2]) else None


def _sides_of(a: np.ndarray, b: np.ndarray, rectangle: np.ndarray,
              tolerance: float) -> np.ndarray:
    """Return the rectangle side (0 to 3) or :data:`FOLD_LINE` of each segment a[i]-b[i].

    O(n) for n segments.
    """
    p, q = rectangle, np.roll(rectangle, -1, axis=0)
    t = (q - p) / np.maximum(np.hypot(*(q - p).T), 1e-12)[:, None]

    def off(x):  # (n, 4): each point's distance from each side's line
        return np.abs(t[:, 0] * (x[:, 1, None] - p[:, 1]) - t[:, 1] * (x[:, 0, None] - p[:, 0]))

    along = np.maximum(off(a), off(b)) <= tolerance
    return np.where(along.any(axis=1), along.argmax(axis=1), FOLD_LINE)


def visible_borders(pieces, rectangle: np.ndarray, *, tolerance: float = 0.5) -> list:
    """Return the stretches of layer borders not hidden by a layer in front.

    Parameters
    ----------
    pieces : sequence of (shapely.Polygon or ndarray of shape (K, 2), ndarray of shape (3, 3))
        The layers front to back, as :func:`fold_stack` gives them.
    rectangle : ndarray of shape (4, 2)
        The unfolded towel (:func:`unfolded_rectangle`).
    tolerance : float, default 0.5
        Pixels: a border this close to a layer in front is hidden by it (a border
        along a front one's was drawn with it; fold lines measured on the image put
        them up to a fraction of a pixel apart).

    Returns
    -------
    list of (shapely.LineString, int)
        Each visible stretch (pixels) and the side of the rectangle it is (0 to 3, as in
        :class:`FoldExplanation`) or :data:`FOLD_LINE`.

    Notes
    -----
    Each side of a layer against each layer in front (a line meets a convex layer, and
    the band around it, in one interval): O(P^2 V^2) for P layers of V corners.
    """
    p, q, labels = _visible_stretches(pieces, rectangle, tolerance)
    lines = shapely.linestrings(np.stack([p, q], axis=1)) if len(p) else []
    return list(zip(lines, labels.tolist(), strict=True))


def _visible_stretches(pieces, rectangle: np.ndarray, tolerance: float) -> tuple:
    """:func:`visible_borders` as arrays: each stretch's two ends, (n, 2) each, and label."""
    if not len(pieces):
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
    xy, starts, maps, _ = _as_stack(pieces)
    # unfolded, a hem lies on its side to rounding: a fold line a hair's breadth from
    # a side (a sliver of a flap) is still a fold
    return labelled_stretches_kernel(xy, starts, maps, np.ascontiguousarray(rectangle,
                                                                            dtype=np.float64),
                                     float(tolerance), 1e-2)


def _sample(lines, step: float) -> np.ndarray:
    """Points every ``step`` pixels along each line (ends included). O(n) for n points."""
    lines = np.asarray(list(lines), dtype=object)
    if not len(lines):
        return np.zeros((0, 2))
    n = np.maximum(np.ceil(shapely.length(lines) / step).astype(int), 1)
    line = np.repeat(np.arange(len(lines)), n + 1)
    k = np.arange(len(line)) - np.repeat(np.cumsum(n + 1) - (n + 1), n + 1)
    return shapely.get_coordinates(shapely.line_interpolate_point(
        lines[line], k / n[line], normalized=True))


def _segments(lines) -> tuple:
    """Return the straight pieces of lines: their first and last points, each (n, 2)."""
    out = [np.stack([xy[:-1], xy[1:]], axis=1)
           for xy in (shapely.get_coordinates(line) for line in lines) if len(xy) > 1]
    pieces = np.concatenate(out) if out else np.zeros((0, 2, 2))
    return np.ascontiguousarray(pieces[:, 0]), np.ascontiguousarray(pieces[:, 1])


def border_agreement(shown, seen, *, tolerance: float = 2.0, step: float = 2.0) -> float:
    """How well two sets of lines cover each other, in [0, 1].

    Parameters
    ----------
    shown, seen : sequence of shapely.LineString
        Pixels.
    tolerance : float, default 2
        Pixels: a point this close to the other set is covered.
    step : float, default 2
        Pixels between the points sampled along the lines.

    Returns
    -------
    float
        The harmonic mean of the share of ``shown`` lying within ``tolerance`` of
        ``seen`` and the share of ``seen`` lying within it of ``shown`` (by length);
        0 if either is empty.

    Notes
    -----
    O(m s + n r) for m and n sampled points and r and s straight pieces of ``shown``
    and ``seen`` (pieces far from a point are passed over by their bounding boxes).

    Examples
    --------
    >>> a = [shapely.LineString([(0, 0), (10, 0)])]
    >>> border_agreement(a, a)
    1.0
    >>> round(border_agreement(a, [shapely.LineString([(0, 0), (21, 0)])]), 3)
    0.737
    >>> border_agreement(a, [])
    0.0
    """
    if not len(shown) or not len(seen):
        return 0.0
    return agreement_kernel(_sample(shown, step), *_segments(shown), _sample(seen, step),
                            *_segments(seen), float(tolerance))[0]


# --- the search ------------------------------------------------------------------------

# the search's angle bookkeeping is scalar: plain floats and math, not NumPy scalars

def _unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def _wrap(angle: float) -> float:
    """Return ``angle`` wrapped into (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def _left_of(angle: float, point) -> float:
    """Signed side of ``point`` (relative to G) of the line through G at ``angle``."""
    return math.cos(angle) * float(point[1]) - math.sin(angle) * float(point[0])


def _turned_back(heading: float, later: tuple, lowest: np.ndarray) -> set:
    """Where a ray from G seen at ``heading`` may have lain before the ``later`` folds.

    Each later fold through G left everything on the side of its line that holds L; a
    ray there after the fold either lay there before it or was turned over from the
    other side. O(2^f) for f later folds.
    """
    now = {heading}
    for fold in later[::-1]:
        keep, before = _left_of(fold, lowest), set()
        for h in now:
            if math.sin(h - fold) * keep < -1e-9:
                continue  # on the side the fold emptied: nothing lies there
            before |= {h, 2 * fold - h}
        now = before
    return {_wrap(h) for h in now}


def _distinct(angles, used: tuple, within: float = math.radians(0.2)) -> list:
    """Angles apart from each other and from the lines ``used`` (as lines, mod pi).

    The angles are taken in increasing order, each kept unless a line kept or used
    lies within ``within`` of it. O(n log n) (the nearest line kept is a neighbour
    in the order of the lines' angles mod pi).
    """
    out, lines = [], sorted(b % math.pi for b in used)
    for a in sorted(angles):
        m = a % math.pi
        if lines:  # (written out: this runs for every sequence of fold lines made)
            i = bisect.bisect_left(lines, m)
            below, above = abs(m - lines[i - 1]), abs(m - lines[i % len(lines)])
            if min(below, math.pi - below) <= within or min(above, math.pi - above) <= within:
                continue
        bisect.insort(lines, m)
        out.append(a)
    return out


def _outline(lines, gap: float = 2.0) -> shapely.Geometry:
    """Return the region the seen edges enclose, closing gaps up to ``gap`` pixels.

    Each edge is drawn ``gap`` longer at both ends before the faces are formed: a
    border seen ends a little short of the layer in front of it, and the overshoots
    dangle outside every face.
    """
    longer = []
    for line in lines:
        xy = shapely.get_coordinates(line)
        if len(xy) < 2 or shapely.length(line) < 1e-6:
            continue
        for end, inner in ((0, 1), (-1, -2)):
            d = xy[end] - xy[inner]
            xy[end] = xy[end] + gap * d / max(np.hypot(*d), 1e-12)
        longer.append(shapely.LineString(xy))
    faces = shapely.polygonize(shapely.get_parts(shapely.union_all(longer,
                                                                    grid_size=_GRID)))
    return shapely.union_all(shapely.get_parts(faces)).buffer(0)


def _line_sequences(headings: np.ndarray, outer: tuple, lowest: np.ndarray,
                    max_folds: int, sides: tuple = ()):
    """Fold lines through G (angles, folding order), last one along an outer chain.

    An earlier fold's line is a chain seen at G turned back through the later folds,
    or, where a flap in front hides it, the line that turned one of the rectangle's
    ``sides`` at G (headings) onto such a chain: the flap's hem is seen instead.
    Yields the sequences of each number of folds from 0 to ``max_folds``, each number's
    as an iterator of lists: each list grows one sequence of the number before by an
    earlier fold, made only when asked for (a search that stops within a number of
    folds does not make the rest). Each number's iterator must be run to its end
    before the next is asked for.
    """
    level = [()]
    yield iter([level])
    level = [(a,) for a in _distinct(outer, ())]
    yield iter([level])

    def grown(later_ones, level):
        for later in later_ones:
            options = set()
            for h in headings:
                back = _turned_back(float(h), later, lowest)
                options |= back | {(b + side) / 2 for b in back for side in sides}
            batch = [(a, *later) for a in _distinct(options, later)]
            level += batch
            yield batch

    for _ in range(2, max_folds + 1):
        later_ones, level = level, []
        yield grown(later_ones, level)


def _batches(lists, size: int = 256):
    """Join consecutive lists into lists of at least ``size`` items (the last shorter)."""
    batch = []
    for items in lists:
        batch += items
        if len(batch) >= size:
            yield batch
            batch = []
    if batch:
        yield batch


def _leave_rays_along(sequences: np.ndarray, headings: np.ndarray, sides: tuple,
                      lowest: np.ndarray, tolerance: float) -> np.ndarray:
    """Whether each sequence of folds through G leaves a ray along every heading.

    The towel's two ``sides`` leave G; each fold turns the rays on its flap's side
    over its line and adds the line, both ways (which way lies on cloth is not
    followed, so some rays may have no border along them). A sequence passes when
    each of ``headings`` lies within ``tolerance`` (radians) of one of its rays.
    ``sequences`` (N, f) angles, in folding order; returns (N,) bool.
    O(N f (f + k)) for k headings.
    """
    n, f = sequences.shape
    rays = np.tile(np.asarray(sides, dtype=np.float64), (n, 1))
    for i in range(f):
        fold = sequences[:, i:i + 1]
        keep = np.cos(fold) * lowest[1] - np.sin(fold) * lowest[0]
        rays = np.where(np.sin(rays - fold) * keep < -1e-9, 2 * fold - rays, rays)
        rays = np.hstack([rays, fold, fold + np.pi])
    off = np.remainder(headings[None, :, None] - rays[:, None, :] + np.pi, 2 * np.pi) - np.pi
    return np.abs(off).min(axis=2).max(axis=1, initial=0.0) <= tolerance


def _lower_lines(outline, seen, grasp: np.ndarray, lowest: np.ndarray,
                 tolerance: float, min_length: float = 20.0) -> list:
    """Lines of outline edges that keep the whole towel on G's side: lower folds."""
    corners = shapely.get_coordinates(outline.exterior) if isinstance(
        outline, shapely.Polygon) else np.zeros((0, 2))
    out = []
    for line in seen:
        xy = shapely.get_coordinates(line)
        p, q = xy[0], xy[-1]
        length = float(np.hypot(*(q - p)))
        if length < min_length or min(np.hypot(*(x - grasp)) for x in (p, q)) < 1.0:
            continue
        d = (q - p) / length
        off = d[0] * (corners[:, 1] - p[1]) - d[1] * (corners[:, 0] - p[0])
        g = d[0] * (grasp[1] - p[1]) - d[1] * (grasp[0] - p[0])
        at_l = abs(d[0] * (lowest[1] - p[1]) - d[1] * (lowest[0] - p[0]))
        if at_l > tolerance and np.all(off * np.sign(g) >= -tolerance):
            out.append((p, d))
    return out


class _Found(typing.NamedTuple):
    """A way the flaps of a sequence of fold lines went that agrees (not yet folded)."""

    folds: tuple
    names: tuple
    to_front: tuple
    turned: bool
    agreement: float
    residual: float


@dataclass
class _Search:
    """What the searches of :func:`foldings` on the same edges share.

    The unfolded towel, the outline gate, the edges seen sampled and as segments, the
    lower fold lines, the stack folded after each sequence of (line, way) tried, and
    what each sequence of fold lines tried showed.
    """

    rectangle: np.ndarray
    G: np.ndarray
    L: np.ndarray
    gate: _OutlineGate
    seen_points: np.ndarray
    seen_a: np.ndarray
    seen_b: np.ndarray
    lowers: list
    stacks: dict
    tried: dict

    def stack(self, lines, names, fronts) -> tuple | None:
        """Return the stack folded along ``lines`` each way ``fronts`` says, or None."""
        key = ()
        for (p, d), name, front in zip(lines, names, fronts, strict=True):
            last, key = key, (*key, name, front)
            if key not in self.stacks:  # sequences share their first folds: fold once
                self.stacks[key] = _fold(self.stacks[last], p, d,
                                         self.G if name[0] == "lower" else self.L, front)
            if self.stacks[key] is None:
                return None
        return self.stacks[key]

    def explanation(self, found: _Found) -> FoldExplanation:
        """Return a way the flaps went that agrees, folded."""
        pieces = _as_pieces(self.stack(found.folds, found.names, found.to_front))
        return FoldExplanation(self.rectangle, found.folds, found.to_front, found.turned,
                               tuple(pieces[::-1] if found.turned else pieces),
                               found.agreement, found.residual)


def _search_setup(seen: list, G, L, side_heading: float, outline, outline_iou: float,
                  tolerance: float) -> _Search | None:
    """Return what a search of :func:`foldings` works out first (None: no outline)."""
    rectangle = unfolded_rectangle(G, L, side_heading)
    outline = _outline(seen) if outline is None else outline
    if outline.is_empty or outline.area <= 0:
        return None
    # the gate compares areas: the half-pixel steps of a traced mask's outline change
    # its area by a few square pixels in a hundred thousand, and cost the overlay most
    # of its time
    return _Search(rectangle, G, L, _OutlineGate(outline.simplify(0.5), outline_iou),
                   _sample(seen, 2.0),  # border_agreement's own samples
                   *_segments(seen), _lower_lines(outline, seen, G, L, tolerance),
                   {(): _as_stack([(rectangle, np.eye(3))])}, {})


def foldings(seen, grasp_xy, lowest_xy, side_heading: float, headings, *, outer: tuple,
             max_folds: int = 3, tolerance: float = 2.0, outline_iou: float = 0.97,
             at_least: float = 0.0, hidden_folds: bool = False,
             ray_tolerance: float = np.radians(2.0), outline=None,
             budget: int | None = None):
    """Fold the unfolded towel every way the chains at G allow, and score each folding.

    Parameters
    ----------
    seen : sequence of shapely.LineString
        Every edge seen, in pixels.
    grasp_xy, lowest_xy : array_like of shape (2,)
        ``G`` and ``L``.
    side_heading : float
        Radians: one side leaving ``L`` (:func:`unfolded_rectangle`).
    headings : array_like of shape (k,)
        Radians: the direction in which each chain leaves ``G``.
    outer : tuple of float
        The headings of the two outermost chains at ``G`` (where the last fold through
        ``G`` lies).
    max_folds : int, default 3
        The most folds through ``G`` tried (a lower fold may come after them).
    tolerance : float, default 2
        Pixels: for :func:`border_agreement`.
    outline_iou : float, default 0.97
        A folding's outline must overlap the seen one this well (intersection over
        union) before the ways its flaps went are tried.
    at_least : float, default 0
        Only the ways a folding's flaps went that reach this agreement are yielded.
        None is tried when none can reach it (whatever the order, only the layers'
        borders show, so the share of ``seen`` near some border bounds every order's
        :func:`border_agreement`), and each one tried is dropped as soon as it is sure
        to fall short (most are, after a few of the points compared).
    hidden_folds : bool, default False
        Also try earlier fold lines that no chain at ``G`` shows: a flap in front may
        hide a fold line and show instead the side it turned onto a chain (about three
        times as many line sequences per earlier fold).
    ray_tolerance : float, default 2 degrees
        Radians: a sequence of fold lines is folded only when each of ``headings`` lies
        this close to a border that its folds leave at ``G`` (worked out from the
        angles alone: the sides at ``G`` turned over by the folds, and the fold lines).
    outline : shapely.Polygon, optional
        The towel's silhouette, where it is known (traced from a depth image's mask);
        by default the faces the edges seen close, gaps of 2 px closed. Near ``G`` the
        edges of a depth image often stop short of each other (they converge closer
        than the image resolves), which leaves those faces open.
    budget : int, optional
        The most sequences of fold lines folded (those the ray test passes, each also
        followed by a lower fold counted apart); the search stops there, the sequences
        with the fewest folds tried. By default every one is.

    Yields
    ------
    FoldExplanation
        Each folding whose outline matches, with each way its flaps went that
        reaches ``at_least`` (fewer folds through ``G`` first, each also followed by a
        lower fold), its :attr:`~FoldExplanation.agreement` with ``seen``.

    Notes
    -----
    For k chains at ``G`` and f folds, at most ``2 (2k)(4k)...(2^(f-1) k)`` line
    sequences are folded (O(f P V) each, P layers of V corners), and ``2^(f+1)`` flap
    orders of the few whose borders hold the edges seen and whose outline matches are
    drawn and compared, in one compiled call: where each layer comes near each other's
    sides once (O((P V)^2)), then each order's visible borders and their agreement
    with the m points seen (O(P^3 V + m s + n r), stopped once sure to fall
    short of ``at_least``). Only the orders yielded are folded each way.
    """
    memo = {}
    for found in _foldings(seen, grasp_xy, lowest_xy, side_heading, headings, outer=outer,
                           max_folds=max_folds, tolerance=tolerance,
                           outline_iou=outline_iou, at_least=at_least,
                           hidden_folds=hidden_folds, ray_tolerance=ray_tolerance,
                           outline=outline, budget=budget, memo=memo):
        yield memo["setup"].explanation(found)


def _foldings(seen, grasp_xy, lowest_xy, side_heading: float, headings, *, outer: tuple,
              max_folds: int = 3, tolerance: float = 2.0, outline_iou: float = 0.97,
              at_least: float = 0.0, hidden_folds: bool = False,
              ray_tolerance: float = np.radians(2.0), outline=None,
              budget: int | None = None, memo: dict | None = None):
    """:func:`foldings`, sharing what it works out with other searches in ``memo``.

    Searches on the same edges with the same options (``hidden_folds`` aside) given
    the same ``memo`` work out the search's setup (the unfolded towel, the gate, the
    points sampled, the lower fold lines) once, fold each sequence of fold lines once
    and take what a sequence one of them tried showed from it.
    """
    G = np.asarray(grasp_xy, dtype=np.float64)
    L = np.asarray(lowest_xy, dtype=np.float64)
    memo = {} if memo is None else memo
    if "setup" not in memo:
        memo["setup"] = _search_setup(list(seen), G, L, side_heading, outline, outline_iou,
                                      tolerance)
    if memo["setup"] is None:
        return
    search = memo["setup"]
    rectangle, gate, lowers, tried = search.rectangle, search.gate, search.lowers, search.tried
    seen_points, seen_a, seen_b = search.seen_points, search.seen_a, search.seen_b
    fold = search.stack

    def shown(lines, names):  # the ways the flaps of a sequence went that agree
        shape = fold(lines, names, [True] * len(lines))  # the same outline either way
        if shape is None:
            return
        # the flap order moves the layers, not their borders: the share of the edges
        # seen that lie on some border caps the agreement of every order
        xy, starts, _, ids = shape
        on = border_share_kernel(seen_points, xy, starts, tolerance, at_least)
        if 2 * on / (1 + on) < at_least or not gate.passes(xy, starts):
            return
        # every flap order stacks the same layers (each is cut the same way whichever
        # side its flaps went): where each one would hide each other's sides is worked
        # out once, and every order is drawn from it (and folded only when asked for)
        scores, residuals = flap_orders_agreement_kernel(
            xy, starts, flap_orders_kernel(search.stacks[()][3], ids, len(lines)),
            layer_shadows_kernel(xy, starts, 0.5), seen_points, seen_a, seen_b,
            tolerance, 2.0, at_least)
        for m, fronts in enumerate(itertools.product((True, False), repeat=len(lines))):
            for back, turned in enumerate((False, True)):
                if scores[m, back] >= at_least:
                    yield _Found(tuple(lines), tuple(names), fronts, turned,
                                 float(scores[m, back]), float(residuals[m, back]))

    sides = tuple(float(np.arctan2(*(rectangle[k] - G)[::-1])) for k in (1, 3))
    headings = np.asarray(headings, float)
    levels = _line_sequences(headings, tuple(outer), L - G, max_folds,
                             sides if hidden_folds else ())
    for level in itertools.chain.from_iterable(_batches(lists) for lists in levels):
        # every chain seen at G runs along a border leaving G: a sequence that leaves
        # none along one cannot show it, and is not folded (the costly part)
        passed = _leave_rays_along(np.array(level, dtype=np.float64).reshape(
            len(level), -1), headings, sides, L - G, ray_tolerance)
        for angles in itertools.compress(level, passed):
            through_g = [(G, _unit(a)) for a in angles]
            at_g = [("through G", a) for a in angles]  # each line's name, for the cache
            tries = [(through_g, at_g)] + [([*through_g, lower], [*at_g, ("lower", i)])
                                           for i, lower in enumerate(lowers)]
            for lines, names in tries:
                if budget is not None:
                    if budget <= 0:
                        return
                    budget -= 1
                key = tuple(names)
                if key not in tried:
                    tried[key] = list(shown(lines, names))
                yield from tried[key]


def explain_by_folds(seen, grasp_xy, lowest_xy, side_heading: float, headings, *,
                     outer: tuple, agreement: float = 0.98, tie: float = 1e-3,
                     confident: float = 0.995, near: float = 1.0,
                     residual_tie: float = 0.25, **options) -> tuple:
    """Return the foldings of the unfolded towel that best show the edges seen.

    Parameters
    ----------
    seen, grasp_xy, lowest_xy, side_heading, headings, outer
        As in :func:`foldings`.
    agreement : float, default 0.98
        The least :func:`border_agreement` a folding must reach.
    tie : float, default 1e-3
        Foldings this close to the best agreement are as good as it.
    confident, near : float, default 0.995 and 1
        A folding from the fold lines seen at ``G`` that agrees this well, its
        :attr:`~FoldExplanation.residual` at most ``near`` pixels, ends the search;
        otherwise fold lines hidden behind a flap are tried as well.
    residual_tie : float, default 0.25
        Pixels: of the foldings tied by agreement, those whose residual is this close
        to the least are kept (borders laid closer on the edges seen explain them
        better, where the edges are known that well).
    **options
        ``max_folds``, ``tolerance``, ``outline_iou``, ``outline`` and ``budget`` of
        :func:`foldings` (the budget is each search's: the second may fold as many
        sequences again).

    Returns
    -------
    tuple of FoldExplanation
        Every folding that reaches ``agreement`` and ties with the best with as few
        folds as it has, and lays its borders about as close (``residual_tie``); empty
        if none reaches it. Several foldings can show the same edges (a fold may hide
        what another shows): what they disagree on is not known. A folding with a fold
        more that shows nothing more is left out.

    Notes
    -----
    The fold lines seen at ``G`` are tried first; only when no folding of theirs
    reaches ``confident`` within ``near`` pixels is the search run again with fold
    lines hidden behind a flap as well (:func:`foldings` with ``hidden_folds=True``,
    about three times as many sequences per earlier fold), and its best kept. That
    second search holds the first one's sequences and takes what they showed from it.

    Examples
    --------
    A flat towel, held by a corner, shows its four sides; no folding is needed (seen
    from its front or its back, the two tie):

    >>> G, L = np.array([320.0, 40.0]), np.array([300.0, 340.0])
    >>> rect = unfolded_rectangle(G, L, np.arctan2(-0.6, -0.8))
    >>> seen = [shapely.LineString(rect[[k, (k + 1) % 4]]) for k in range(4)]
    >>> heads = [np.arctan2(*(rect[k] - G)[::-1]) for k in (1, 3)]
    >>> best = explain_by_folds(seen, G, L, np.arctan2(-0.6, -0.8), heads, outer=heads)
    >>> [(len(e.folds), round(e.agreement, 3)) for e in best]
    [(0, 1.0), (0, 1.0)]
    """
    G = np.asarray(grasp_xy, dtype=np.float64)
    seen = list(seen)
    # fold lines hidden behind a flap are tried only when the lines seen explain the
    # edges less than well: they triple the search, and most towels show their fold
    # lines at G (the second search holds the first's sequences: not folded again)
    memo = {}
    for hidden in (False, True):
        found, perfect = [], None
        for e in _foldings(seen, grasp_xy, lowest_xy, side_heading, headings, outer=outer,
                           at_least=agreement - tie, hidden_folds=hidden, memo=memo,
                           **options):
            # the foldings come with ever more folds through G: once one shows every
            # edge exactly, none after it can beat it or tie with as few folds
            if perfect is not None and sum(np.hypot(*(p - G)) < 1e-9
                                           for p, _ in e.folds) > perfect:
                break
            found.append(e)
            if e.agreement >= 1.0 - 1e-12:
                perfect = len(e.folds) if perfect is None else min(perfect, len(e.folds))
        found.sort(key=lambda e: (-round(e.agreement / tie), len(e.folds)))
        if not found or found[0].agreement < agreement:
            continue
        # a fold more that shows nothing more is not seen: the fewest folds explain it;
        # of those, the ones that lay their borders closest on the edges seen
        best = [e for e in found if e.agreement >= found[0].agreement - tie
                and len(e.folds) == len(found[0].folds)]
        closest = min(e.residual for e in best)
        if hidden or (found[0].agreement >= confident and closest <= near):
            return tuple(memo["setup"].explanation(e) for e in best
                         if e.residual <= closest + residual_tie)
    return ()


# --- what an explanation says ------------------------------------------------------------

def border_labels(explanation: FoldExplanation, polylines, *, tolerance: float = 2.0,
                  step: float = 2.0) -> list:
    """Return which border of the folding each seen polyline lies along.

    Parameters
    ----------
    explanation : FoldExplanation
    polylines : sequence of ndarray of shape (N, 2)
        Pixels.
    tolerance, step : float
        Pixels: a sampled point takes the label of the visible border this close
        (the nearest); points farther from every border vote for nothing.

    Returns
    -------
    list of int or None
        Per polyline, the majority label of its points (a rectangle side 0 to 3 or
        :data:`FOLD_LINE`), None when fewer than half of them lie on a border.
    """
    starts, ends, labels = _visible_stretches(explanation.pieces, explanation.rectangle, 0.5)
    if not len(starts) or not len(polylines):
        return [None] * len(polylines)
    # the foldings tied for a towel are read on the same chains, and many show the same
    # borders: the chains are sampled once and each set of borders is read once
    return list(_labels_along(np.c_[starts, ends, labels].tobytes(), tuple(
        np.asarray(xy, dtype=np.float64).tobytes() for xy in polylines), tolerance, step))


@functools.lru_cache(maxsize=64)
def _labels_along(borders: bytes, polylines: tuple, tolerance: float, step: float) -> tuple:
    """:func:`border_labels` of borders (bytes of rows ``x0, y0, x1, y1, label``)."""
    borders = np.frombuffer(borders).reshape(-1, 5)
    starts, ends = np.ascontiguousarray(borders[:, :2]), np.ascontiguousarray(borders[:, 2:4])
    labels = borders[:, 4].astype(np.int64)
    points, counts = _polyline_samples(polylines, step)
    d, nearest = nearest_segments_kernel(points, starts, ends)
    out = []
    for at, n in zip(np.cumsum(counts) - counts, counts, strict=True):
        near = d[at:at + n] <= tolerance
        if near.mean() < 0.5:
            out.append(None)
            continue
        # the majority, the least label of those tied (labels from FOLD_LINE = -1 up)
        votes = np.bincount(labels[nearest[at:at + n][near]] - FOLD_LINE)
        out.append(int(np.argmax(votes)) + FOLD_LINE)
    return tuple(out)


def _polygons(rings) -> np.ndarray:
    """Return polygons from their corners (each (K, 2), not closed), as one array. O(V)."""
    rings = [np.asarray(r, dtype=np.float64).reshape(-1, 2) for r in rings]
    if not rings:
        return np.array([], dtype=object)
    closed = [np.vstack([r, r[:1]]) for r in rings]
    return shapely.polygons(shapely.linearrings(
        np.concatenate(closed), indices=np.repeat(np.arange(len(closed)),
                                                  [len(r) for r in closed])))


@functools.lru_cache(maxsize=8)
def _polyline_samples(polylines: tuple, step: float) -> tuple:
    """Return :func:`_sample` of polylines and the count of points on each.

    The polylines are given as the bytes of their (N, 2) float64 points; cached (the
    arrays returned are read-only).
    """
    lines = np.array([shapely.LineString(np.frombuffer(b).reshape(-1, 2))
                      for b in polylines], dtype=object)
    counts = np.maximum(np.ceil(shapely.length(lines) / step).astype(int), 1) + 1
    points = _sample(lines, step)
    points.flags.writeable = counts.flags.writeable = False
    return points, counts


@functools.lru_cache(maxsize=8)
def _seen_layers(polygons: tuple) -> tuple:
    """Return seen layers (the bytes of their (K, 2) float64 corners) made valid.

    As ``(areas, xy, starts, part_of)``: each layer's area, and the outer rings of its
    parts (a layer whose outline crosses itself falls apart) as a stack, each part's
    layer in ``part_of``. Cached: the foldings tied for a towel are compared with the
    same layers (the arrays returned are read-only).
    """
    found = shapely.buffer(_polygons([np.frombuffer(b).reshape(-1, 2) for b in polygons]), 0)
    parts, part_of = shapely.get_parts(found, return_index=True)
    rings = [shapely.get_coordinates(shapely.get_exterior_ring(q))[:-1] for q in parts]
    starts = np.zeros(len(rings) + 1, dtype=np.int64)
    np.cumsum([len(r) for r in rings], out=starts[1:])
    out = (shapely.area(found), np.concatenate(rings) if rings else np.zeros((0, 2)),
           starts, part_of)
    for a in out:
        a.flags.writeable = False
    return out


def layer_halves(explanation: FoldExplanation, polygons, *, overlap: float = 0.5) -> dict:
    """Return the half of the unfolded towel each seen layer lies on.

    Each seen layer is the folding's piece whose outline it matches best
    (intersection over union, at least ``overlap`` of it inside that piece); the
    piece's half is the side of the diagonal ``G -> L`` its part of the unfolded towel
    lies on (its centroid), or the diagonal itself for the piece holding ``L``.

    Returns
    -------
    dict
        Layer index -> ``"left"``, ``"right"`` (image sides of ``G -> L``, y down) or
        ``"diagonal"``; layers that match no piece (a region of several layers' visible
        parts, not a layer of the folding) are left out.
    """
    if not explanation.pieces or not len(polygons):
        return {}
    G, _, L, _ = explanation.rectangle
    axis = L - G
    xy, starts, maps, _ = _as_stack(explanation.pieces)
    after = np.arange(1, len(xy) + 1)  # each corner's next one round its layer
    after[starts[1:] - 1] = starts[:-1]
    areas = 0.5 * np.abs(np.add.reduceat(xy[:, 0] * xy[after, 1] - xy[after, 0] * xy[:, 1],
                                         starts[:-1]))
    # each corner mapped back onto the unfolded towel by its layer's map
    back = np.linalg.inv(maps)[np.repeat(np.arange(len(maps)), np.diff(starts))]
    flat = np.ascontiguousarray(np.einsum("nij,nj->ni", back[:, :2, :2], xy)
                                + back[:, :2, 2])
    holding = first_near_layer_kernel(np.asarray(L, dtype=np.float64), flat, starts, 1e-3)
    # the area of each seen layer inside each piece (a piece is convex): the seen
    # layer's parts clipped by it, summed
    seen_areas, rings, ring_starts, part_of = _seen_layers(tuple(
        np.asarray(r, dtype=np.float64).tobytes() for r in polygons))
    clipped = clipped_areas_kernel(rings, ring_starts, xy, starts)
    out = {}
    for i, seen in enumerate(seen_areas):
        if seen <= 0:
            continue
        both = clipped[part_of == i].sum(axis=0)
        k = int(np.argmax(both / (seen + areas - both)))  # intersection over union
        if both[k] < overlap * seen:
            continue
        c = shapely.get_coordinates(shapely.centroid(shapely.Polygon(
            flat[starts[k]:starts[k + 1]])))[0] - G
        out[i] = "diagonal" if k == holding else \
            "left" if axis[0] * c[1] - axis[1] * c[0] > 0 else "right"
    return out

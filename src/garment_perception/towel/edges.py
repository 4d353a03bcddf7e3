"""Depth front end: a hanging towel's edges and folds from one depth image (report 3.2.1).

The towel is the object nearest the camera. Its visible edges are where the depth jumps:
the silhouette, and inside it the occluding contours where a fold turns the cloth away
or a hem lies over cloth further back (the near side of each jump is the edge). The edge
pixels are thinned, a probabilistic Hough transform finds their straight runs, each run
takes one of the report's four direction categories, edge pixels near runs of one
category are grouped into connected pieces, each piece becomes a segment, and the
pieces are joined into edges and junctions
(:func:`~garment_perception.towel.junctions.link_edges`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import shortest_path

from garment_perception.imaging.depth import (
    depth_band_mask,
    depth_noise,
    depth_to_metres,
    object_depth_range,
)
from garment_perception.imaging.masks import bounding_slices
from garment_perception.towel.graph import (
    HORIZONTAL,
    LEFT,
    RIGHT,
    VERTICAL,
    EdgeGraph,
    direction_category,
)
from garment_perception.towel.junctions import link_edges

__all__ = ["EdgeParameters", "EdgeDetection", "hough_segments", "piece_polyline", "split_at_turns",
           "depth_edge_pixels", "segment_towel", "detect_towel_edges", "edge_rise"]

CATEGORIES = (VERTICAL, RIGHT, LEFT, HORIZONTAL)


@dataclass(frozen=True)
class EdgeParameters:
    """Settings of :func:`detect_towel_edges`.

    Attributes
    ----------
    jump : float
        Metres: a depth step at least this large between neighbouring pixels is an edge.
    jump_sigmas : float or None
        Where the depth is noisy, the step must also be this many times the noise
        measured on the towel (:func:`~garment_perception.imaging.depth.depth_noise`),
        so that the noise does not break into edges. The sensor-noise model's noise is
        3.5 mm at 1.43 m (the jump stays 1.5 cm or goes up to 1.7 cm) and 11 mm at
        2.6 m (4.4 cm). Chosen on the development towels seen from 1.1 to 2.6 m (2.5 to
        6 tried); on the held-out layered towels from noisy depth it changed no reading
        at 1.1 and 1.43 m and raised the first grasp within 5 cm from 75 / 61 / 11 % to
        81 / 80 / 79 % at 1.8 / 2.2 / 2.6 m (BENCHMARKS.md). None: always ``jump``.
    tolerance : float
        Degrees, for the direction categories.
    hough_threshold, min_run, max_gap : int
        :func:`cv2.HoughLinesP`'s votes, shortest run and largest gap, in pixels.
    min_piece : int
        Pixels: shorter pieces are noise.
    join_distance : float
        Pixels, for :func:`~garment_perception.towel.junctions.link_edges`.
    epsilon : float
        Pixels: how far a piece's polyline may stray from its pixels
        (:func:`piece_polyline`).
    """

    jump: float = 0.015
    jump_sigmas: float | None = 4.0
    tolerance: float = 20.0
    hough_threshold: int = 12
    min_run: int = 10
    max_gap: int = 3
    min_piece: int = 8
    join_distance: float = 8.0
    epsilon: float = 2.0


@dataclass(frozen=True, eq=False)
class EdgeDetection:
    """What :func:`detect_towel_edges` found.

    Attributes
    ----------
    graph : EdgeGraph
    mask : ndarray of shape (H, W), bool
        The towel.
    edge_pixels : ndarray of shape (H, W), bool
        Thinned edge pixels (silhouette and depth jumps).
    categories : ndarray of shape (H, W), int8
        Per edge pixel, the index into :data:`CATEGORIES` of its Hough run (-1: none).
    seconds : dict
        Time per stage.
    noise : float
        Metres: the depth noise measured on the towel.
    jump : float
        Metres: the depth step taken for an edge (:attr:`EdgeParameters.jump`, or more
        where the depth is noisy).
    """

    graph: EdgeGraph
    mask: np.ndarray
    edge_pixels: np.ndarray
    categories: np.ndarray
    seconds: dict = field(default_factory=dict)
    noise: float = 0.0
    jump: float = EdgeParameters.jump


def hough_segments(edge_pixels, *, threshold: int = 12, min_run: int = 10,
                   max_gap: int = 3) -> np.ndarray:
    """Straight runs of edge pixels by the probabilistic Hough transform.

    Parameters
    ----------
    edge_pixels : ndarray of shape (H, W), bool or uint8
    threshold, min_run, max_gap : int
        As :func:`cv2.HoughLinesP`.

    Returns
    -------
    ndarray of shape (N, 4), float64
        ``x0, y0, x1, y1`` per run; OpenCV 4 returns shape ``(N, 1, 4)`` and OpenCV 5
        ``(N, 4)`` (or None when there is none): normalised here.

    Examples
    --------
    >>> img = np.zeros((50, 50), np.uint8); img[10:40, 25] = 1
    >>> hough_segments(img).shape[1]
    4
    """
    img = (np.asarray(edge_pixels) > 0).astype(np.uint8) * 255
    lines = cv2.HoughLinesP(img, 1, np.pi / 180, int(threshold), minLineLength=int(min_run),
                            maxLineGap=int(max_gap))
    if lines is None:
        return np.zeros((0, 4))
    return np.asarray(lines, dtype=np.float64).reshape(-1, 4)


def piece_polyline(pixels, *, epsilon: float = 2.0, step: float = 4.0,
                   end_run: float = 30.0) -> np.ndarray:
    """Trace a piece of edge pixels of one direction category as a polyline.

    The pixels of one category run one way (within the category's range of directions),
    so their order along the piece's main direction is their order along the edge. They
    are averaged across the edge in bins of ``step`` pixels along it (a thinned edge
    has spurs and steps) and the resulting line is simplified by Douglas-Peucker
    (:func:`cv2.approxPolyDP`) with tolerance ``epsilon`` pixels (the report's
    polylines). With ``epsilon=np.inf``, the straight run between the piece's two
    extreme pixels.

    Parameters
    ----------
    pixels : array_like of shape (N, 2)
        ``(x, y)`` of the piece's pixels, ``N >= 2``.
    epsilon, step : float
        Pixels.
    end_run : float
        Pixels: an end stretch shorter than this is merged into the next one when the
        merged stretch still follows the pixels within ``2 * epsilon`` (the tolerance
        and an end pixel's own offset). An end pixel lies a pixel or two off the edge,
        where the thin outline rounds a corner; over a short end stretch that offset
        would turn the edge's heading at its junction, which the corner tests read
        20 px along it (2 px over 30 px: under 4 degrees).

    Returns
    -------
    ndarray of shape (K, 2), float64
        From one end of the piece to the other, ``K >= 2``; the two ends are the
        extreme pixels along the main direction.

    Notes
    -----
    O(N) for the bins, O(M^2) at worst for Douglas-Peucker over the M bins.

    Examples
    --------
    An arc of pixels bends, so its polyline keeps a middle vertex:

    >>> x = np.arange(0, 61); y = np.round(0.01 * (x - 30) ** 2)
    >>> piece_polyline(np.c_[x, y]).shape[0] > 2
    True
    >>> piece_polyline(np.c_[x, y], epsilon=np.inf).tolist()
    [[0.0, 9.0], [60.0, 9.0]]
    """
    part = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    centre, axes = _principal_axes(part)
    t = (part - centre) @ axes[0]
    ends = part[[np.argmin(t), np.argmax(t)]]
    if not np.isfinite(epsilon) or t.max() - t.min() < 2 * step:
        return ends
    # mean point of each bin along the main direction, between the two extreme pixels
    mean, _ = _bin_means(part, np.floor((t - t.min()) / step).astype(np.int64))
    line = np.vstack([ends[0], mean[1:-1], ends[1]])
    simple = cv2.approxPolyDP(line.astype(np.float32).reshape(-1, 1, 2), float(epsilon),
                              False).reshape(-1, 2).astype(np.float64)
    at = [int(np.argmin(np.hypot(*(line - v).T))) for v in simple]  # vertices in `line`
    for end, inward in ((0, 1), (-1, -1)):  # the head, then the tail
        while len(at) > 2 \
                and np.hypot(*(line[at[end]] - line[at[end + inward]])) < end_run \
                and _straying(line, at[end], at[end + 2 * inward]) <= 2 * epsilon:
            del at[end + inward]
    out = line[at]
    # the end pixels are where the outline rounds a corner: a chord from them lies that
    # offset off the edge all along, so each end is put on the line fitted to the bins
    # next to it (its own stretch, up to end_run along it, the end bin left out)
    run = np.r_[0.0, np.cumsum(np.hypot(*np.diff(line, axis=0).T))]
    last = len(line) - 1
    head = line[1:min(at[1] + 1, last, int(np.searchsorted(run, end_run)) + 1)]
    tail = line[max(at[-2], 1, int(np.searchsorted(run, run[-1] - end_run))):last]
    for end, stretch in ((0, head), (-1, tail)):
        if len(stretch) >= 3:
            out[end] = _onto_fitted_line(out[end], stretch)
    return out


def _onto_fitted_line(point: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Project a point onto the total-least-squares line through ``points``. O(n)."""
    centre, axes = _principal_axes(points)
    return centre + ((point - centre) @ axes[0]) * axes[0]


def _principal_axes(points: np.ndarray) -> tuple:
    """Return the points' centre and their main and cross directions (rows). O(n)."""
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    return centre, vt


def _bin_means(points: np.ndarray, bins: np.ndarray) -> tuple:
    """Return the mean point of each non-empty bin, in bin order, and which are. O(n)."""
    counts = np.bincount(bins)
    keep = counts > 0
    return np.stack([np.bincount(bins, points[:, k])[keep] / counts[keep] for k in (0, 1)],
                    axis=1), keep


def split_at_turns(pixels, *, epsilon: float = 2.0, step: float = 4.0,
                   spread: float = 4.0, turn: float = 60.0) -> list:
    """Cut a piece of edge pixels of one category where it turns sharply.

    Two edges of one direction category that leave one junction (the folds of a narrow
    flap at G) make one connected piece shaped like a V, which
    :func:`piece_polyline` would trace as a line running between them. A piece is
    such a V when, in some bin of ``step`` pixels along its main direction, its pixels
    lie more than ``spread`` apart across it. It is then ordered along the curve (by
    distance through its own pixels from one end), traced by Douglas-Peucker, and cut
    at the vertex that turns most if that turn exceeds ``turn`` degrees; each part is
    cut again the same way.

    Parameters
    ----------
    pixels : array_like of shape (N, 2)
        ``(x, y)`` of an 8-connected piece.
    epsilon, step, spread : float
        Pixels.
    turn : float
        Degrees.

    Returns
    -------
    list of ndarray of shape (n, 2)
        The parts (the pixels at a cut are dropped); ``[pixels]`` when there is no cut.

    Notes
    -----
    O(N) for the spread test; a V costs two breadth-first searches over its pixels
    (:func:`scipy.sparse.csgraph.shortest_path`) and a sort, O(N log N).

    Examples
    --------
    A V: two strokes leaving (30, 0) downwards, 20 degrees apart:

    >>> t = np.arange(0, 80)
    >>> left = np.c_[30 - np.round(t * np.tan(np.radians(10))), t]
    >>> right = np.c_[30 + np.round(t * np.tan(np.radians(10))), t]
    >>> parts = split_at_turns(np.unique(np.vstack([left, right]), axis=0))
    >>> len(parts), sorted(int(p[:, 0].min() < 30) for p in parts)
    (2, [0, 1])
    """
    part = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    if len(part) < 3:
        return [part]
    centre, axes = _principal_axes(part)
    t, across = (part - centre) @ axes[0], (part - centre) @ axes[1]
    bins = np.floor((t - t.min()) / step).astype(np.int64)
    high, low = np.full(bins.max() + 1, -np.inf), np.full(bins.max() + 1, np.inf)
    np.maximum.at(high, bins, across)
    np.minimum.at(low, bins, across)
    if (high - low).max() <= spread:
        return [part]
    along = _along_curve(part)
    order = np.argsort(along, kind="stable")
    d = along[order]
    means, keep = _bin_means(part[order], np.floor(d / step).astype(np.int64))
    if len(means) < 3:
        return [part]
    at = cv2.approxPolyDP(means.astype(np.float32).reshape(-1, 1, 2), float(epsilon),
                          False).reshape(-1, 2).astype(np.float64)
    if len(at) < 3:
        return [part]
    u, v = at[1:-1] - at[:-2], at[2:] - at[1:-1]
    cos = np.einsum("ij,ij->i", u, v) / np.maximum(np.hypot(*u.T) * np.hypot(*v.T), 1e-12)
    i = int(np.argmin(cos))
    if cos[i] > np.cos(np.radians(turn)):
        return [part]
    cut = float(np.flatnonzero(keep)[int(np.argmin(np.hypot(*(means - at[i + 1]).T)))]
                * step + step / 2)
    head, tail = part[along < cut - step / 2], part[along > cut + step / 2]
    return [q for piece in (head, tail) if len(piece)
            for q in split_at_turns(piece, epsilon=epsilon, step=step, spread=spread,
                                    turn=turn)]


def _along_curve(part: np.ndarray) -> np.ndarray:
    """Return each pixel's distance through the piece from its far end (8-neighbour steps).

    The far end is the pixel farthest from an arbitrary one (a double sweep). O(N).
    """
    xy = part.astype(np.int64)
    lo = xy.min(axis=0) - 1
    shape = tuple(xy.max(axis=0) - lo + 2)
    index = np.full(shape, -1, np.int64)
    index[xy[:, 0] - lo[0], xy[:, 1] - lo[1]] = np.arange(len(xy))
    rows, cols = [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        other = index[xy[:, 0] - lo[0] + dx, xy[:, 1] - lo[1] + dy]
        rows.append(np.flatnonzero(other >= 0))
        cols.append(other[other >= 0])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r)), (r, c)), shape=(len(xy), len(xy))).tocsr()
    first = shortest_path(graph, directed=False, unweighted=True, indices=0)
    far = int(np.argmax(np.where(np.isfinite(first), first, -1)))
    d = shortest_path(graph, directed=False, unweighted=True, indices=far)
    return np.where(np.isfinite(d), d, d[np.isfinite(d)].max() + 1.0)


def _straying(line: np.ndarray, i: int, j: int) -> float:
    """Largest distance of ``line[i..j]`` (either order) from the segment between them."""
    i, j = sorted((i, j))
    a, d = line[i], line[j] - line[i]
    t = np.clip((line[i:j + 1] - a) @ d / max(d @ d, 1e-12), 0.0, 1.0)
    return float(np.hypot(*(line[i:j + 1] - a - t[:, None] * d).T).max())


def depth_edge_pixels(depth_m: np.ndarray, mask: np.ndarray, *, jump: float) -> np.ndarray:
    """Edge pixels of a towel in depth: its silhouette and the near side of depth jumps.

    Parameters
    ----------
    depth_m : ndarray of shape (H, W), float32
        Metres, NaN where invalid.
    mask : ndarray of shape (H, W), bool
        The towel.
    jump : float
        Metres.

    Returns
    -------
    ndarray of shape (H, W), bool
        One pixel wide. O(HW).
    """
    z = depth_m.copy()
    holes = mask & ~np.isfinite(z)
    z[~np.isfinite(z)] = 0.0
    if holes.any():  # the towel's missing pixels are not jumps: fill them
        z = _fill_from_nearest(z, mask & ~holes, holes)
    # background (and beyond the image border): far behind
    far = np.pad(np.where(mask, z, np.float32(1e3)), 1, constant_values=1e3)
    centre = far[1:-1, 1:-1]
    # a pixel is on an edge when a neighbour lies at least `jump` further away
    behind = np.zeros(mask.shape, bool)
    for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        behind |= far[1 + dy:far.shape[0] - 1 + dy, 1 + dx:far.shape[1] - 1 + dx] \
            - centre >= jump
    edges = mask & behind
    outline = mask & ~cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    thin = cv2.ximgproc.thinning((edges | outline).astype(np.uint8) * 255)
    return thin > 0


def _fill_from_nearest(z: np.ndarray, valid: np.ndarray, holes: np.ndarray) -> np.ndarray:
    """Give each hole the depth of its nearest valid pixel (float32).

    A structured-light sensor loses its pattern next to depth jumps, so the holes of a
    towel's depth lie along the very edges sought. A smooth fill (inpainting) ramps
    across the hole and halves the step on either side of it, under the jump; the
    nearest surface keeps the step whole, within a pixel of where it was (edge recall
    from the sensor-noise model's depth: 89 -> 94 % on 200 layered development towels,
    77 -> 84 % on 50 physically simulated ones). O(HW): OpenCV's distance transform
    labels each pixel with its nearest valid one, numbered in raster order.
    """
    _, nearest = cv2.distanceTransformWithLabels((~valid).astype(np.uint8), cv2.DIST_L2,
                                                 3, labelType=cv2.DIST_LABEL_PIXEL)
    values = np.concatenate([[0.0], z[valid]]).astype(np.float32)
    return np.where(holes, values[nearest], z).astype(np.float32)


def segment_towel(depth_m: np.ndarray, grasp_pixel=None, *,
                  holes: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """Return a hanging towel's depth and mask, apart from what is behind it.

    With the grasp pixel, the towel is the nearest depth band within the depths of the
    surface grown from it (:func:`~garment_perception.imaging.depth.object_depth_range`:
    a wall close behind is left out), and whatever lies farther is set to NaN, as if the
    camera saw nothing there (a wall seen through a gap between layers then makes no
    edge, as no return does not). Without it, the whole nearest depth band
    (:func:`~garment_perception.imaging.depth.depth_band_mask`: growing from the nearest
    point instead could stop at a layer hanging in front of the rest).

    Parameters
    ----------
    depth_m : ndarray of shape (H, W), float32
        Metres, NaN where invalid.
    grasp_pixel : array_like of shape (2,), optional
    holes : int, default 64
        Pixels: when the mask's clean-up would wear the towel away, patches of lost
        pixels up to this large inside it are the towel's
        (:func:`~garment_perception.imaging.depth.depth_band_mask`). A flat towel with
        20-40 % of its pixels lost at random is read right (tested); with 50 % it
        often is not. Of the benchmarks' simulated frames one comes to it (a noisy
        frame whose lost pixels cut the towel's tip off).

    Returns
    -------
    (ndarray of shape (H, W), ndarray of shape (H, W) bool)
        The depth (a copy where changed) and the towel's mask. O(HW).
    """
    if grasp_pixel is None:
        return depth_m, depth_band_mask(depth_m, holes=holes)
    near, far = object_depth_range(depth_m, grasp_pixel)
    with np.errstate(invalid="ignore"):
        z = np.where(depth_m <= far, depth_m, np.float32(np.nan))
    return z, depth_band_mask(z, near=near, far=far, holes=holes)


def detect_towel_edges(depth, *, mask=None, grasp_pixel=None,
                       params: EdgeParameters | None = None) -> EdgeDetection:
    """Find a hanging towel's edges and junctions in a depth image.

    Parameters
    ----------
    depth : ndarray of shape (H, W)
        uint16 millimetres (0 invalid) or float metres (NaN invalid).
    mask : ndarray of shape (H, W), bool, optional
        The towel; by default :func:`segment_towel`.
    grasp_pixel : array_like of shape (2,), optional
        Recorded in the graph.
    params : EdgeParameters, optional

    Returns
    -------
    EdgeDetection

    Raises
    ------
    InvalidDepthError
        If the depth image has no valid pixel, or none in the towel's band.

    Notes
    -----
    O(HW) for the mask and the Hough transform; the edge pixels, their categories and
    the pieces cost O(area of the towel's bounding box) (the same result as over the
    whole frame: about half the time of a 640 x 480 frame on the simulated towels).
    """
    p = params or EdgeParameters()
    t0 = time.perf_counter()
    z = depth_to_metres(depth)
    if mask is None:
        z, m = segment_towel(z, grasp_pixel)
    else:
        m = np.asarray(mask, dtype=bool)
    t1 = time.perf_counter()
    # the towel fills a fraction of the frame (a sixth on the simulated towels): every
    # step below runs on its bounding box and the results are placed back in the frame
    # (the holes are filled from the towel's own pixels, all inside it: the same fill)
    box = bounding_slices(m, margin=4) or (slice(0, m.shape[0]), slice(0, m.shape[1]))
    noise = depth_noise(z[box], m[box])
    jump = p.jump if p.jump_sigmas is None else max(p.jump, p.jump_sigmas * noise)
    edge_pixels = np.zeros(m.shape, bool)
    edge_pixels[box] = pixels = depth_edge_pixels(z[box], m[box], jump=jump)
    offset = np.array([box[1].start, box[0].start], dtype=np.float64)
    t2 = time.perf_counter()
    # over the whole frame: the probabilistic transform visits the pixels in an order
    # that depends on the image's size, so a crop would find slightly different runs
    runs = hough_segments(edge_pixels, threshold=p.hough_threshold, min_run=p.min_run,
                          max_gap=p.max_gap) - np.tile(offset, 2)
    categories = np.full(pixels.shape, -1, np.int8)
    votes = np.zeros((len(CATEGORIES),) + pixels.shape, np.uint8)
    for x0, y0, x1, y1 in runs:
        if x0 == x1 and y0 == y1:
            continue
        c = CATEGORIES.index(direction_category((x0, y0), (x1, y1), tolerance=p.tolerance))
        cv2.line(votes[c], (int(x0), int(y0)), (int(x1), int(y1)), 1, 3)
    ys, xs = np.nonzero(pixels)
    pv = votes[:, ys, xs]
    voted = pv.any(axis=0)
    ys, xs = ys[voted], xs[voted]
    cat = np.argmax(pv[:, voted], axis=0)
    categories[ys, xs] = cat
    t3 = time.perf_counter()
    pieces = []
    for c in range(len(CATEGORIES)):
        mine = categories == c
        cy, cx = ys[cat == c], xs[cat == c]
        # edges of one category that cross or branch (three pieces of a Y) are one
        # connected piece: cut it where it branches, or its polyline would run
        # between them
        fork = _branch_points(mine, cy, cx)
        if fork.any():
            h, w = mine.shape
            for dy in (-1, 0, 1):
                for dx in (-1, 0, 1):
                    mine[np.clip(cy[fork] + dy, 0, h - 1), np.clip(cx[fork] + dx, 0, w - 1)] \
                        = False
        _, labels = cv2.connectedComponents(mine.astype(np.uint8), connectivity=8)
        lab = labels[cy, cx]
        cy, cx, lab = cy[lab > 0], cx[lab > 0], lab[lab > 0]
        order = np.argsort(lab, kind="stable")
        _, starts = np.unique(lab[order], return_index=True)
        # frame coordinates before the arithmetic: the same ends as over the whole frame
        for piece in np.split(np.stack([cx, cy], axis=1)[order] + offset, starts[1:]):
            for part in split_at_turns(piece, epsilon=p.epsilon):
                if len(part) >= p.min_piece:
                    pieces.append(piece_polyline(part, epsilon=p.epsilon))
    graph = link_edges(pieces, join_distance=p.join_distance, tolerance=p.tolerance,
                       grasp_pixel=grasp_pixel)
    t4 = time.perf_counter()
    cat_map = np.full(m.shape, -1, np.int8)
    cat_map[box] = categories
    return EdgeDetection(graph, m, edge_pixels, cat_map,
                         {"segmentation": t1 - t0, "edge_pixels": t2 - t1,
                          "hough": t3 - t2, "pieces_and_junctions": t4 - t3,
                          "total": t4 - t0}, noise, jump)


def _branch_points(skeleton: np.ndarray, ys: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """Tell which of the given skeleton pixels are where three or more branches meet.

    A pixel's crossing number is the number of background-to-skeleton steps in a walk
    round its eight neighbours: 1 at an end, 2 along a line, 3 or more where it
    branches (corners of a staircase, which have three neighbours, count 2). The eight
    neighbours are read as one byte and looked up. O(n) for the n pixels asked about.
    """
    on = np.pad(np.asarray(skeleton, dtype=bool), 1)
    code = np.zeros(len(ys), np.uint8)
    for k, (dy, dx) in enumerate(((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1),
                                  (0, -1), (-1, -1))):
        code |= on[ys + 1 + dy, xs + 1 + dx].astype(np.uint8) << k
    return _BRANCHING[code]


# by the byte of a pixel's neighbours (N, NE, ..., NW as bits 0 to 7): does it branch?
_BRANCHING = np.array([sum(not (c >> k) & 1 and (c >> ((k + 1) % 8)) & 1 for k in range(8))
                       >= 3 for c in range(256)])


def edge_rise(depth_m: np.ndarray, polyline: np.ndarray, *, step: float = 3.0,
              near: tuple = (1, 3), far: tuple = (5, 10)) -> float:
    """Return how far the cloth bends away from the camera just inside an edge, in metres.

    Beyond the report. A fold is where the cloth turns over: seen from the front, the
    surface bends away from the camera as it nears the fold, so just inside the edge the
    depth rises above the surface further in. A hem ends a sheet that stays flat up to
    it. At points every ``step`` pixels along the edge, the depth is read across it; the
    nearer side is the cloth the edge bounds. A line fitted to that side's depth ``far``
    pixels in is extrapolated to ``near`` pixels in, and the point's rise is the largest
    excess of the depth there over the line. The edge's rise is the median over its
    points.

    On the true edges of the simulated development towels (exact depth, 835 hems and 748
    folds) the median rise was 1.5 mm at folds and 0.5 mm at hems (area under the ROC
    curve 0.68): evidence to weigh, not a label
    (:func:`~garment_perception.towel.indicators.fold_profile_indicator`).

    Parameters
    ----------
    depth_m : ndarray of shape (H, W)
        Depth in metres; 0 or NaN where nothing was measured.
    polyline : ndarray of shape (n, 2)
        The edge, ``(x, y)`` pixels.
    step : float, default 3
        Pixels between the points read.
    near, far : tuple of int
        Pixel offsets from the edge (first and last, inclusive) where the rise is read
        and where the surface is fitted.

    Returns
    -------
    float
        Metres; NaN when no point has enough depth on its near side.

    Notes
    -----
    O(n) in the edge's length.

    Examples
    --------
    A sheet 1 m away whose last 3 pixels before its edge (x = 50) bend away by 4 mm:

    >>> z = np.zeros((40, 80))
    >>> z[:, :50] = 1.0
    >>> z[:, 47:50] += [0.001, 0.002, 0.004]
    >>> edge = np.array([[50.0, 5.0], [50.0, 35.0]])
    >>> round(edge_rise(z, edge) * 1000, 1)
    4.0
    >>> z[:, 47:50] = 1.0  # a hem: flat up to the edge
    >>> round(edge_rise(z, edge) * 1000, 1)
    0.0
    """
    p = np.asarray(polyline, dtype=np.float64)
    run = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
    if len(p) < 2 or run[-1] < step:
        return float("nan")
    t = np.arange(0.0, run[-1] + 1e-9, step)
    pts = np.c_[np.interp(t, run, p[:, 0]), np.interp(t, run, p[:, 1])]
    tangent = np.gradient(pts, axis=0)
    tangent /= np.maximum(np.hypot(*tangent.T), 1e-12)[:, None]
    normal = np.c_[-tangent[:, 1], tangent[:, 0]]
    offsets = np.arange(-far[1], far[1] + 1)
    q = pts[:, None, :] + offsets[None, :, None] * normal[:, None, :]
    h, w = depth_m.shape
    xi = np.clip(np.round(q[..., 0]).astype(int), 0, w - 1)
    yi = np.clip(np.round(q[..., 1]).astype(int), 0, h - 1)
    profile = np.asarray(depth_m[yi, xi], dtype=np.float64)  # (points, offsets)
    profile[~(profile > 0)] = np.nan  # 0 and NaN: nothing measured
    back = _row_nanmedian(profile[:, offsets <= -near[1]])
    front = _row_nanmedian(profile[:, offsets >= near[1]])
    flip = np.isnan(front) | (back < front)  # the nearer side is the cloth
    profile = np.where(flip[:, None], profile[:, ::-1], profile)
    fit = (offsets >= far[0]) & (offsets <= far[1])
    x, y = offsets[fit].astype(np.float64), profile[:, fit]
    ok = np.isfinite(y)
    n = ok.sum(axis=1)
    y = np.where(ok, y, 0.0)
    sx, sy, sxx, sxy = (ok * x).sum(axis=1), y.sum(axis=1), (ok * x * x).sum(axis=1), \
        (x * y).sum(axis=1)
    den = n * sxx - sx * sx
    fitted = (n >= 4) & (den > 0)
    slope = (n * sxy - sx * sy) / np.where(fitted, den, 1.0)
    intercept = (sy - slope * sx) / np.maximum(n, 1)
    at = (offsets >= near[0]) & (offsets <= near[1])
    excess = profile[:, at] - (slope[:, None] * offsets[at] + intercept[:, None])
    excess = np.where(fitted[:, None] & np.isfinite(excess), excess, -np.inf).max(axis=1)
    rise = _row_nanmedian(np.where(np.isfinite(excess), excess, np.nan)[None, :])[0]
    return float(rise)


def _row_nanmedian(a: np.ndarray) -> np.ndarray:
    """Median of each row, NaNs left out (NaN for a row of NaNs). O(r c log c).

    ``numpy.nanmedian`` takes a slow path on small rows; sorting puts NaNs last.
    """
    s = np.sort(a, axis=1)
    n = np.isfinite(s).sum(axis=1)
    lo, hi = np.maximum((n - 1) // 2, 0), np.maximum(n // 2, 0)
    rows = np.arange(len(s))
    out = 0.5 * (s[rows, lo] + s[rows, hi]) if s.shape[1] else np.full(len(s), np.nan)
    return np.where(n > 0, out, np.nan)

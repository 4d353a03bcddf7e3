"""Fold-axis hypotheses from partial matches, and their aggregation (report section 5.2).

The fold line of a garment folded once lies on its folded outline, so every side of the
folded polygon is a candidate. A fragment of the rest of the outline that matches the
unfolded prototype fixes a similarity transform from the observed outline onto the
prototype; the same transform carries the candidate side onto the prototype, where it must
lie inside the garment to be the fold. Each such mapped side is one hypothesis, scored by
the fragment's affinity times ``R_axis = exp(-L_out / L_in)``; hypotheses that agree are
merged as connected components in ``(theta, rho)`` and averaged.

Points are ``(x, y)`` in pixels, origin top-left, y down; lines ``(theta, rho)`` as in
:mod:`garment_perception.geometry.lines`, with ``rho`` measured from the image origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from garment_perception.geometry import Line, apply_transform, fit_similarity
from garment_perception.shape.delta import PartialMatches

__all__ = ["AxisHypothesis", "aggregate_hypotheses", "axis_hypotheses", "candidate_sides"]


@dataclass(frozen=True)
class AxisHypothesis:
    """A fold axis on the prototype, proposed by one fragment or merged from several.

    Attributes
    ----------
    line : Line
        The axis on the prototype (pixels of the prototype's image).
    segment : ndarray of shape (2, 2), float64
        The candidate side mapped onto the prototype, end points ``(x, y)``.
    confidence : float
        ``affinity * R_axis`` (for a merged hypothesis: the sum over its members).
    side : int
        Index of the candidate side of the observed outline (-1 when merged from several).
    members : int
        How many single hypotheses it stands for.
    """

    line: Line
    segment: np.ndarray
    confidence: float
    side: int = -1
    members: int = 1


def candidate_sides(points, *, tolerance: float, min_points: int = 4) -> np.ndarray:
    """Sides of the polygon approximating a sampled outline: the candidate fold axes.

    Parameters
    ----------
    points : array_like of shape (n, 2)
        The folded outline's sample points ``(x, y)``, closed, in order.
    tolerance : float
        Douglas-Peucker tolerance in pixels.
    min_points : int, default 4
        Fewest samples a side must span (shorter sides cannot be told from corners).

    Returns
    -------
    ndarray of shape (k, 2), int64
        ``(first, last)`` sample index of each side, ``last`` possibly wrapped below
        ``first``; in order along the outline.

    Examples
    --------
    >>> square = np.array([[0, i] for i in range(10)] + [[i, 10] for i in range(10)]
    ...                   + [[10, 10 - i] for i in range(10)] + [[10 - i, 0] for i in range(10)])
    >>> candidate_sides(square, tolerance=0.5).tolist()
    [[0, 10], [10, 20], [20, 30], [30, 0]]
    """
    pts = np.asarray(points, dtype=np.float64)
    n = len(pts)
    approx = cv2.approxPolyDP(pts.astype(np.float32).reshape(-1, 1, 2), float(tolerance),
                              True)
    # approxPolyDP returns vertices, not indices: find each one among the samples
    corners = np.unique([int(np.argmin(((pts - v) ** 2).sum(axis=1)))
                         for v in approx.reshape(-1, 2)])
    if len(corners) < 2:
        return np.zeros((0, 2), np.int64)
    sides = np.column_stack([corners, np.roll(corners, -1)])
    spans = (sides[:, 1] - sides[:, 0]) % n
    return sides[spans >= min_points].astype(np.int64)


def axis_hypotheses(observed, prototype, matches: PartialMatches, sides, *,
                    eroded, spacing: float, max_rms: float = 1.5,
                    side_margin: int = 3, min_fit: int = 8,
                    min_bend: float = 0.25) -> list[AxisHypothesis]:
    """Map each candidate side onto the prototype with each fragment: one hypothesis each.

    Parameters
    ----------
    observed : ndarray of shape (n, 2)
        Sample points ``(x, y)`` of the folded outline.
    prototype : ndarray of shape (m, 2) or (P, m, 2)
        Sample points of the prototype (per phase), the indices ``matches`` refer to.
    matches : PartialMatches
        Fragments of ``observed`` matched to ``prototype``.
    sides : ndarray of shape (k, 2), int64
        Candidate sides (:func:`candidate_sides`).
    eroded : shapely Polygon
        The prototype shrunk inwards; a mapped side entirely outside it is no fold.
    spacing : float
        Sample spacing in pixels (of the observed outline).
    max_rms : float, default 1.5
        A fragment whose similarity fit leaves a larger RMS residual (in spacings) is
        discarded: it is no rigid copy.
    side_margin : int, default 3
        Samples at each end of a side that a fragment may share with it: where the fold
        line meets the rest of the outline the corner is rounded by the sampling, and a
        fragment of the rest often starts a point or two on the fold line.
    min_fit : int, default 8
        A fragment that runs onto a side places it with its other points only (the report
        matches "the open contour formed by the remaining sides"), if at least this many
        are left. A fold line that continues a straight edge of the garment makes one
        side out of that edge and the fold, and the edge's part of the side matches.
    min_bend : float, default 0.25
        A fragment whose points stay within this RMS distance (in spacings) of a straight
        line is skipped: a straight piece matches every straight piece of the prototype
        (and slides along it), so it proposes axes everywhere and fixes none.

    Returns
    -------
    list of AxisHypothesis
        Hypotheses with ``R_axis > 0`` (some of the mapped side inside ``eroded``).

    Notes
    -----
    One Umeyama fit per fragment (and one more per side it runs onto), then one
    vectorised clip of every mapped side against ``eroded``: O(f k L) at worst for ``f``
    fragments of ``L`` points and ``k`` sides.
    """
    n = len(observed)
    phased = prototype if prototype.ndim == 3 else prototype[None]
    sides = np.asarray(sides, dtype=np.int64)
    # the samples strictly inside each side (its corners excepted)
    inside = np.zeros((len(sides), n), bool)
    for s, (a, b) in enumerate(sides):
        span = (b - a) % n
        inside[s, (a + side_margin + np.arange(max(span - 2 * side_margin + 1, 0))) % n] = True
    side_samples = [(a + np.arange((b - a) % n + 1)) % n for a, b in sides]
    segments, tested, scores, side_of = [], [], [], []
    for i in range(len(matches)):
        qi, pi = matches.pairs(i)
        if _straightness(observed[qi]) < min_bend * spacing:
            continue
        proto_pts = phased[matches.phase[i]][pi]
        mirror = bool(matches.reversed[i])
        matrix, rms = fit_similarity(observed[qi], proto_pts, reflection=mirror)
        if rms > max_rms * spacing:
            continue
        shared = inside[:, qi]
        on_fragment = np.zeros(n, bool)
        on_fragment[qi] = True
        for s in range(len(sides)):
            m, keep = matrix, ~shared[s]
            ends = observed[sides[s]]
            if not keep.all():
                # the fragment runs onto this side: only the rest of it may place the side
                if keep.sum() < min_fit:
                    continue
                m, rms = fit_similarity(observed[qi[keep]], proto_pts[keep],
                                        reflection=mirror)
                if rms > max_rms * spacing:
                    continue
                # the side's matched samples are the prototype's own edge; the rest of
                # it is what must lie inside the prototype to be a fold
                free = side_samples[s][~on_fragment[side_samples[s]]]
                if len(free) < 2:
                    continue
                ends = observed[free[[0, -1]]]
            segments.append(apply_transform(m, observed[sides[s]]))
            tested.append(apply_transform(m, ends))
            scores.append(matches.affinity[i] * keep.mean())
            side_of.append(s)
    if not segments:
        return []
    segs = np.array(segments)
    lines = shapely.linestrings(np.array(tested))
    length = shapely.length(lines)
    l_in = shapely.length(shapely.intersection(lines, eroded))
    l_out = np.maximum(length - l_in, 0.0)
    out = []
    for k in np.nonzero((l_in > 0) & (length > 1e-9))[0]:
        r_axis = float(np.exp(-l_out[k] / l_in[k]))
        out.append(AxisHypothesis(Line.through(segs[k, 0], segs[k, 1]), segs[k],
                                  float(scores[k] * r_axis), int(side_of[k])))
    return out


def aggregate_hypotheses(hypotheses, *, origin, scale: float,
                         theta_tolerance: float = np.radians(2.0),
                         rho_tolerance: float = 0.015, min_support: float = 0.02,
                         max_hypotheses: int = 8) -> list[AxisHypothesis]:
    """Merge agreeing hypotheses, as connected components in ``(theta, rho)``.

    Two hypotheses are linked when their angles differ by at most ``theta_tolerance`` and
    their distances from ``origin`` by at most ``rho_tolerance * scale`` (lines near
    ``theta = 0`` and ``pi`` compared with ``rho`` negated, so no component is cut at the
    seam the report's binary image has). Each component's confidences are summed; a
    component below ``min_support`` is dropped; the rest become one hypothesis each, the
    confidence-weighted mean line.

    Parameters
    ----------
    hypotheses : sequence of AxisHypothesis
    origin : array_like of shape (2,)
        Where ``rho`` is measured from for the comparison (the prototype's centroid).
    scale : float
        Length ``rho_tolerance`` is relative to (the prototype's major axis).
    theta_tolerance : float, default 2 degrees
    rho_tolerance : float, default 0.015
    min_support : float, default 0.02
        Smallest summed confidence of a kept component.
    max_hypotheses : int, default 8
        Most merged hypotheses returned, highest support first.

    Returns
    -------
    list of AxisHypothesis
        Highest summed confidence first; ``line`` measured from the image origin again.

    Notes
    -----
    O(h^2) for ``h`` hypotheses (all pairs compared at once).
    """
    if not hypotheses:
        return []
    origin = np.asarray(origin, dtype=np.float64)
    local = [h.line.shifted_origin(origin) for h in hypotheses]
    theta = np.array([ln.theta for ln in local])
    rho = np.array([ln.rho for ln in local])
    conf = np.array([h.confidence for h in hypotheses])
    d_theta = np.abs(theta[:, None] - theta[None, :])
    wrapped = d_theta > np.pi / 2
    d_theta = np.where(wrapped, np.pi - d_theta, d_theta)
    d_rho = np.where(wrapped, np.abs(rho[:, None] + rho[None, :]),
                     np.abs(rho[:, None] - rho[None, :]))
    linked = (d_theta <= theta_tolerance) & (d_rho <= rho_tolerance * scale)
    i, j = np.nonzero(linked)
    _, labels = connected_components(coo_matrix((np.ones(len(i)), (i, j)),
                                                shape=(len(conf),)*2), directed=False)
    merged = []
    for c in np.unique(labels):
        members = np.nonzero(labels == c)[0]
        support = float(conf[members].sum())
        if support < min_support:
            continue
        lead = members[np.argmax(conf[members])]
        # express every member in the lead's half of the (theta, rho) seam, then average
        flip = wrapped[lead, members]
        t = np.where(flip, theta[members] + np.where(theta[members] < theta[lead], np.pi,
                                                     -np.pi), theta[members])
        r = np.where(flip, -rho[members], rho[members])
        w = conf[members]
        mean = Line(float((w * t).sum() / w.sum()), float((w * r).sum() / w.sum()))
        line = Line(mean.theta, mean.rho + float(origin @ mean.normal))
        merged.append(AxisHypothesis(line, hypotheses[lead].segment, support, -1,
                                     len(members)))
    merged.sort(key=lambda h: -h.confidence)
    return merged[:max_hypotheses]


def _straightness(points: np.ndarray) -> float:
    """RMS distance of points from their best-fitting straight line."""
    centred = points - points.mean(axis=0)
    return float(np.linalg.svd(centred, compute_uv=False)[-1] / np.sqrt(len(points)))

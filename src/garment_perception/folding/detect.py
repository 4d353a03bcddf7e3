"""Where was a flat garment folded? Hypotheses, then verification by virtual folding.

:func:`detect_fold` is the report's section 5 end to end: candidate sides of the folded
outline, partial matches (delta descriptor) against each unfolded prototype, axis
hypotheses aggregated in ``(theta, rho)``, and verification: each surviving axis folds the
prototype virtually (the smaller part laid over, or each part in turn), the folded
prototype is matched to the observed outline by IDSC, and the cheapest wins. The unfolded
prototype itself competes too, so an outline that is better explained unfolded is
reported as not folded.

Points are ``(x, y)`` in pixels, origin top-left, y down; axes ``(theta, rho)`` with
``x cos(theta) + y sin(theta) = rho``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import shapely

from garment_perception.errors import DegenerateContourError
from garment_perception.folding.hypotheses import (
    AxisHypothesis,
    aggregate_hypotheses,
    axis_hypotheses,
    candidate_sides,
)
from garment_perception.folding.parameters import FoldParameters
from garment_perception.geometry import (
    AXIS,
    Contour,
    FoldedPolygon,
    Line,
    apply_transform,
    equivalent_major_axis,
    fit_similarity,
    fold_polygon,
    polygon_region,
)
from garment_perception.imaging.segmentation import garment_outline
from garment_perception.recognition.prototypes import PrototypeSet
from garment_perception.shape.delta import partial_matches
from garment_perception.shape.matching import describe, match

__all__ = ["FoldCandidate", "FoldDetection", "detect_fold"]

#: The flap choices each ``FoldParameters.flaps`` value verifies.
_FLAPS = {"smaller": ("smaller",), "both": ("positive", "negative")}


@dataclass(frozen=True, eq=False)
class FoldCandidate:
    """One verified hypothesis: a prototype folded along an axis, matched to the outline.

    Attributes
    ----------
    prototype : int
        Index in the prototype set.
    label : str
        Its garment type.
    axis : Line or None
        The fold axis on the prototype (pixels of the prototype's image); None for the
        unfolded prototype.
    flap : str
        ``"positive"`` or ``"negative"``: which side of ``axis`` was laid over (``""``
        when unfolded).
    cost : float
        IDSC verification cost against the observed outline.
    support : float
        Summed confidence of the hypothesis (0 for the unfolded prototype).
    """

    prototype: int
    label: str
    axis: Line | None
    flap: str
    cost: float
    support: float


@dataclass(frozen=True, eq=False)
class FoldDetection:
    """What :func:`detect_fold` found.

    Attributes
    ----------
    folded : bool
        Whether a fold explains the outline better than any unfolded prototype and within
        ``max_cost``.
    label : str
        Garment type of the best candidate.
    prototype : int
        Its index in the prototype set.
    axis : Line or None
        Fold axis on the prototype (None when not folded).
    axis_segment : ndarray of shape (2, 2), float64
        The axis's longest piece inside the prototype, end points ``(x, y)`` in the
        prototype's pixels (empty (0, 2) when not folded).
    observed_axis : ndarray of shape (2, 2), float64
        The same piece mapped into the observed image (empty when not folded).
    flap : str
        Which side of ``axis`` (on the prototype) was laid over.
    cost : float
        Verification cost of the best candidate.
    transform : ndarray of shape (2, 3), float64
        Similarity (possibly mirrored) from the prototype's pixels to the observed image,
        fitted to the verification's correspondences.
    points : ndarray of shape (n, 2), float64
        Sample points ``(x, y)`` of the observed outline (``verify_points`` of them).
    fragments : ndarray of shape (n,), int8
        For each of ``points``: 0 (BASE, the part left in place), 1 (FLAP, the part laid
        over) or 2 (AXIS, the fold line), from the matched virtual fold; -1 unmatched.
    predicted : ndarray of shape (k, 2), float64
        The virtually folded prototype mapped into the observed image.
    flap_region, base_region : ndarray of shape (k, 2), float64
        Outlines, in the observed image, of the part laid over (in its folded place) and
        of the part left in place (empty when not folded).
    contour : Contour
        The observed outline.
    alternatives : tuple of FoldCandidate
        Every candidate verified, unfolded prototypes included (``axis`` None), in the
        order they were ranked (the best is the first).
    reason : str
        Why no fold was reported, or ``""``.
    timings : dict of str to float
        Seconds spent in "hypotheses" and "verification".
    """

    folded: bool
    label: str
    prototype: int
    axis: Line | None
    axis_segment: np.ndarray
    observed_axis: np.ndarray
    flap: str
    cost: float
    transform: np.ndarray
    points: np.ndarray
    fragments: np.ndarray
    predicted: np.ndarray
    flap_region: np.ndarray
    base_region: np.ndarray
    contour: Contour
    alternatives: tuple
    reason: str = ""
    timings: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Return a JSON-ready dict (the CLI's ``--json``)."""
        def axis_dict(line):
            return None if line is None else {"theta": line.theta, "rho": line.rho,
                                              "theta_degrees": float(np.degrees(line.theta))}
        return {
            "folded": self.folded, "label": self.label, "prototype": self.prototype,
            "cost": self.cost, "reason": self.reason, "flap": self.flap,
            "axis": axis_dict(self.axis),
            "axis_segment": self.axis_segment.round(2).tolist(),
            "observed_axis": self.observed_axis.round(2).tolist(),
            "transform": self.transform.round(6).tolist(),
            "fragments": {"points": self.points.round(2).tolist(),
                          "labels": self.fragments.tolist()},
            "alternatives": [
                {"label": c.label, "prototype": c.prototype, "axis": axis_dict(c.axis),
                 "flap": c.flap, "cost": c.cost, "support": c.support}
                for c in self.alternatives],
            "timings": self.timings,
        }


def detect_fold(shape, prototypes: PrototypeSet, *,
                parameters: FoldParameters | None = None) -> FoldDetection:
    """Find the fold axis of a garment folded once, and its type, against unfolded prototypes.

    Parameters
    ----------
    shape : Contour, ndarray of shape (H, W) bool, or ndarray of shape (H, W, 3) uint8
        The folded garment's outline, mask or photo (as for
        :func:`~garment_perception.recognition.classify`).
    prototypes : PrototypeSet
        Unfolded outlines of the garment types to consider, **in the same units** as the
        folded outline (one camera at one height, or metres): the delta descriptor
        compares fragments sampled at one fixed spacing.
    parameters : FoldParameters, optional
        Thresholds; the defaults when None.

    Returns
    -------
    FoldDetection
        The axis on the prototype and in the image, the type, the verification cost, the
        fragments of the outline assigned to the folded and unfolded parts, and the ranked
        alternatives. ``folded`` is False, with a ``reason``, when no hypothesis survives,
        or the best explanation is an unfolded prototype, or the best cost exceeds
        ``max_cost``.

    Raises
    ------
    BadImageError, EmptyMaskError, MultipleBlobsError, ShapeTooSmallError,
    DegenerateContourError
        If the input holds no usable outline.

    Notes
    -----
    Per prototype: partial matching O(m (n + L)^2) in both orientations (m, n about 120,
    ``L`` the longest fragment), hypotheses O(f k), aggregation O(h^2); verification
    folds the prototype (O(m log m)) and describes and matches it by IDSC (O(v^3), v =
    ``verify_points``) for at most ``2 * max_hypotheses`` candidates.

    Examples
    --------
    >>> from garment_perception.geometry import fold_polygon, Line
    >>> shirt = Contour([[0, 0], [0, 40], [30, 40], [30, 12], [60, 12], [60, 40], [90, 40],
    ...                  [90, 0]])
    >>> ps = PrototypeSet(("thing",), (shirt,), ("made up",))
    >>> folded = fold_polygon(shirt, Line(0.0, 22.0)).outline   # the left part laid over
    >>> found = detect_fold(folded, ps)
    >>> found.folded, round(np.degrees(found.axis.theta)), round(found.axis.rho)
    (True, 0, 22)
    """
    params = parameters or FoldParameters()
    contour, _ = garment_outline(shape)
    observed_outline = contour.simplify(0.5)
    t0 = time.perf_counter()
    hypotheses = {}
    for k, proto in enumerate(prototypes.contours):
        hypotheses[k] = _prototype_hypotheses(observed_outline, proto, params)
    t1 = time.perf_counter()
    observed = describe(observed_outline, n_points=params.verify_points)
    candidates = []
    for k, proto in enumerate(prototypes.contours):
        label = prototypes.labels[k]
        cost, m = _verify(proto, observed, params)
        candidates.append((FoldCandidate(k, label, None, "", cost, 0.0), None, m))
        for h in hypotheses[k]:
            for flap in _FLAPS[params.flaps]:
                try:
                    folded = fold_polygon(proto, h.line, flap=flap)
                except DegenerateContourError:
                    continue
                cost, m = _verify(folded.outline, observed, params)
                candidates.append((FoldCandidate(k, label, h.line, flap, cost,
                                                 h.confidence), folded, m))
    t2 = time.perf_counter()
    candidates.sort(key=lambda c: c[0].cost)
    timings = {"hypotheses": t1 - t0, "verification": t2 - t1}
    best, folded, m = candidates[0]
    n_hyp = sum(len(h) for h in hypotheses.values())
    reason = ""
    if n_hyp == 0:
        reason = "no fold hypothesis survived (no side of the outline maps inside a prototype)"
    elif best.axis is None:
        reason = "an unfolded prototype explains the outline better than any fold"
    elif best.cost > params.max_cost:
        reason = f"the best fold costs {best.cost:.3f}, above max_cost = {params.max_cost}"
    is_folded = not reason
    if best.axis is None:
        return _unfolded_result(best, m, contour, candidates, reason, timings,
                                prototypes.contours[best.prototype])
    return _folded_result(best, folded, m, contour, candidates, reason, timings,
                          prototypes.contours[best.prototype], is_folded)


def _prototype_hypotheses(observed: Contour, prototype: Contour,
                          params: FoldParameters) -> list[AxisHypothesis]:
    """Partial matches, hypotheses and their aggregation for one prototype."""
    spacing = prototype.perimeter / params.samples
    dense = prototype.resample(params.samples * params.phases).points
    proto_pts = np.stack([np.roll(dense, -k, axis=0)[:: params.phases]
                          for k in range(params.phases)])
    eroded = polygon_region(prototype).buffer(-params.erosion * spacing)
    if eroded.is_empty:
        return []
    # the folded outline as it is (same units), or at each assumed share of the
    # prototype's area (units unknown); the mapped sides land on the prototype either way
    scales = [1.0] if not params.area_ratios else [
        float(np.sqrt(r * prototype.area / observed.area)) for r in params.area_ratios]
    singles = []
    for scale in scales:
        outline = observed if scale == 1.0 else observed.transformed(scale=scale)
        n_obs = max(int(round(outline.perimeter / spacing)), params.min_match_length + 2)
        obs_pts = outline.resample(n_obs).points
        max_length = min(n_obs, params.samples) - 1
        if max_length < params.min_match_length:
            continue
        matches = partial_matches(obs_pts, proto_pts, max_cost=params.max_match_cost,
                                  max_step_cost=params.max_step_cost,
                                  min_length=params.min_match_length, max_length=max_length)
        sides = candidate_sides(obs_pts, tolerance=params.side_tolerance * spacing,
                                min_points=params.min_side)
        singles += axis_hypotheses(obs_pts, proto_pts, matches, sides, eroded=eroded,
                                   spacing=spacing, max_rms=params.max_rms,
                                   side_margin=params.side_margin, min_fit=params.min_fit,
                                   min_bend=params.min_bend)
    return aggregate_hypotheses(singles, origin=prototype.centroid,
                                scale=equivalent_major_axis(prototype),
                                theta_tolerance=params.theta_tolerance,
                                rho_tolerance=params.rho_tolerance,
                                min_support=params.min_support,
                                max_hypotheses=params.max_hypotheses)


def _verify(predicted: Contour, observed, params: FoldParameters):
    """IDSC cost of a predicted outline against the observed one's descriptor."""
    m = match(describe(predicted, n_points=params.verify_points), observed,
              mirror=params.mirror)
    return m.cost, m


def _folded_result(best: FoldCandidate, folded: FoldedPolygon, m, contour, candidates,
                   reason, timings, prototype: Contour, is_folded: bool) -> FoldDetection:
    # m pairs (i on the folded prototype's samples, j on the observed samples)
    pred_pts, obs_pts = m.points_a, m.points_b
    transform, _ = fit_similarity(pred_pts[m.pairs[:, 0]], obs_pts[m.pairs[:, 1]],
                                  reflection=m.mirrored)
    fragments = np.full(len(obs_pts), -1, np.int8)
    fragments[m.pairs[:, 1]] = _labels_at(folded, pred_pts)[m.pairs[:, 0]]
    segment = best.axis.segments_inside(prototype.points)
    segment = segment[0] if len(segment) else np.zeros((0, 2))
    observed_axis = _observed_axis(folded, transform, segment, obs_pts, fragments)
    return FoldDetection(
        folded=is_folded, label=best.label, prototype=best.prototype, axis=best.axis,
        axis_segment=segment, observed_axis=observed_axis, flap=best.flap, cost=best.cost,
        transform=transform, points=obs_pts, fragments=fragments,
        predicted=apply_transform(transform, folded.outline.points),
        flap_region=apply_transform(transform, _exterior(folded.flap)),
        base_region=apply_transform(transform, _exterior(folded.base)), contour=contour,
        alternatives=tuple(c[0] for c in candidates), reason=reason, timings=timings)


def _unfolded_result(best, m, contour, candidates, reason, timings, prototype):
    transform, _ = fit_similarity(m.points_a[m.pairs[:, 0]], m.points_b[m.pairs[:, 1]],
                                  reflection=m.mirrored)
    return FoldDetection(
        folded=False, label=best.label, prototype=best.prototype, axis=None,
        axis_segment=np.zeros((0, 2)), observed_axis=np.zeros((0, 2)), flap="",
        cost=best.cost, transform=transform, points=m.points_b,
        fragments=np.full(len(m.points_b), -1, np.int8),
        predicted=apply_transform(transform, prototype.points), flap_region=np.zeros((0, 2)),
        base_region=np.zeros((0, 2)), contour=contour,
        alternatives=tuple(c[0] for c in candidates), reason=reason, timings=timings)


def _exterior(region) -> np.ndarray:
    """Exterior vertices of a region's largest polygon."""
    largest = max(shapely.get_parts(region), key=lambda g: g.area)
    return np.asarray(largest.exterior.coords)[:-1]


def _labels_at(folded: FoldedPolygon, points) -> np.ndarray:
    """Label of the folded outline's edge nearest each point."""
    outline = folded.outline.points
    edges = shapely.linestrings(np.stack([outline, np.roll(outline, -1, axis=0)], axis=1))
    tree = shapely.STRtree(edges)
    nearest = tree.query_nearest(shapely.points(points), all_matches=False)[1]
    return folded.labels[nearest]


def _observed_axis(folded: FoldedPolygon, transform, segment, points,
                   fragments) -> np.ndarray:
    """Locate the fold line in the observed image.

    The fold line is part of the observed outline, so where the verification assigned a
    run of observed points to it, the line is fitted to those points themselves (exact
    whatever the prototype's shape); otherwise the prototype's visible fold edges are
    mapped through ``transform``.
    """
    run = _longest_run(fragments == AXIS)
    if len(run) >= 3:
        pts = points[run]
        centre = pts.mean(axis=0)
        direction = np.linalg.svd(pts - centre)[2][0]
        t = (pts - centre) @ direction
        return centre + np.outer([t.min(), t.max()], direction)
    outline = folded.outline.points
    on_axis = folded.labels == AXIS
    if not on_axis.any():
        return apply_transform(transform, segment) if len(segment) else np.zeros((0, 2))
    ends = np.concatenate([outline[on_axis], np.roll(outline, -1, axis=0)[on_axis]])
    t = ends @ folded.line.direction
    return apply_transform(transform, ends[[np.argmin(t), np.argmax(t)]])


def _longest_run(flags: np.ndarray) -> np.ndarray:
    """Return the indices of the longest cyclic run of True values (empty if none)."""
    n = len(flags)
    if not flags.any():
        return np.zeros(0, np.int64)
    if flags.all():
        return np.arange(n)
    start = int(np.argmin(flags))  # a False position: runs do not wrap past it
    order = (start + np.arange(n)) % n
    best, current = [], []
    for i in order:
        if flags[i]:
            current.append(i)
            if len(current) > len(best):
                best = list(current)
        else:
            current = []
    return np.array(best, dtype=np.int64)

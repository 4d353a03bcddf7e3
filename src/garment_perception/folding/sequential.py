"""Two folds in a row: the report's suggested extension of the verification stage.

The last fold's axis lies on the outline; the first one's lies on it too wherever the
second fold did not cover it, and fragments of the unfolded outline survive both folds. So
the single-fold hypotheses against the unfolded prototype contain candidates for either
axis. Each of the best is tried as the first fold: the prototype is folded along it and
becomes the prototype of a second single-fold search. The pair whose double fold
verifies cheapest wins, if it beats the best single fold by a margin (a second fold can
always shave a little off the cost).

Points are ``(x, y)`` in pixels, origin top-left, y down.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from garment_perception.errors import DegenerateContourError
from garment_perception.folding.detect import _prototype_hypotheses, _verify, detect_fold
from garment_perception.folding.parameters import FoldParameters
from garment_perception.geometry import Contour, Line, fit_similarity, fold_polygon
from garment_perception.imaging.segmentation import garment_outline
from garment_perception.recognition.prototypes import PrototypeSet
from garment_perception.shape.matching import describe

__all__ = ["FoldSequence", "detect_folds"]


@dataclass(frozen=True, eq=False)
class FoldSequence:
    """What :func:`detect_folds` found.

    Attributes
    ----------
    folded : bool
        Whether at least one fold was verified.
    label : str
        Garment type.
    prototype : int
        Index of the prototype.
    axes : tuple of Line
        The fold axes in the order they were made, each on the prototype as the folds
        before it left it (the part that stays in place keeps the prototype's frame).
    observed_axes : tuple of Line
        The same axes in the observed image, through the similarity fitted to the final
        verification's correspondences (a first axis that the second fold moved is shown
        where it was before).
    cost : float
        Verification cost of the whole sequence.
    single_cost : float
        Cost of the best single fold, for comparison.
    contour : Contour
        The observed outline.
    reason : str
        Why no fold was reported, or ``""``.
    timings : dict of str to float
    """

    folded: bool
    label: str
    prototype: int
    axes: tuple
    observed_axes: tuple
    cost: float
    single_cost: float
    contour: Contour
    reason: str = ""
    timings: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Return a JSON-ready dict."""
        return {"folded": self.folded, "label": self.label, "prototype": self.prototype,
                "axes": [_line_dict(a) for a in self.axes],
                "observed_axes": [_line_dict(a) for a in self.observed_axes],
                "cost": self.cost, "single_cost": self.single_cost, "reason": self.reason,
                "timings": self.timings}


def detect_folds(shape, prototypes: PrototypeSet, *, parameters: FoldParameters | None = None,
                 first_candidates: int = 6, min_gain: float = 0.15) -> FoldSequence:
    """Find up to two folds of a flat garment, and its type.

    Parameters
    ----------
    shape : Contour, ndarray (H, W) bool, or ndarray (H, W, 3) uint8
        The folded garment's outline, mask or photo.
    prototypes : PrototypeSet
        Unfolded outlines, in the same units as the observed one.
    parameters : FoldParameters, optional
        Thresholds of each single-fold search.
    first_candidates : int, default 6
        Single-fold hypotheses per prototype tried as the first fold.
    min_gain : float, default 0.15
        Two folds are reported only when their cost is below ``(1 - min_gain)`` times
        the best single fold's.

    Returns
    -------
    FoldSequence
        One axis or two; ``folded`` False (with the reason) when not even one verifies.

    Notes
    -----
    One single-fold search on the unfolded prototypes, then up to ``first_candidates``
    further searches per prototype against the once-folded prototype: about
    ``1 + first_candidates`` times the cost of :func:`detect_fold`.

    Examples
    --------
    >>> from garment_perception.geometry import Line, fold_polygon
    >>> towel = Contour([[0, 0], [0, 60], [100, 60], [100, 0]])
    >>> once = fold_polygon(towel, Line(0.0, 30.0)).outline
    >>> twice = fold_polygon(once, Line(np.pi / 2, 20.0)).outline
    >>> found = detect_folds(twice, PrototypeSet(("towel",), (towel,), ("made up",)))
    >>> len(found.axes)
    2
    """
    params = parameters or FoldParameters()
    t0 = time.perf_counter()
    single = detect_fold(shape, prototypes, parameters=params)
    contour, _ = garment_outline(shape)
    outline = contour.simplify(0.5)
    observed = describe(outline, n_points=params.verify_points)
    best = None  # (cost, prototype index, (axis1, axis2))
    for k, proto in enumerate(prototypes.contours):
        firsts = _prototype_hypotheses(outline, proto, params)[:first_candidates]
        for h1 in firsts:
            try:
                once = fold_polygon(proto, h1.line).outline
            except DegenerateContourError:
                continue
            for h2 in _prototype_hypotheses(outline, once, params):
                try:
                    twice = fold_polygon(once, h2.line).outline
                except DegenerateContourError:
                    continue
                cost, m = _verify(twice, observed, params)
                if best is None or cost < best[0]:
                    best = (cost, k, (h1.line, h2.line), m)
    timings = {"single": sum(single.timings.values()), "total": time.perf_counter() - t0}
    if best is not None and best[0] < (1.0 - min_gain) * single.cost \
            and best[0] <= params.max_cost:
        cost, k, axes, m = best
        transform, _ = fit_similarity(m.points_a[m.pairs[:, 0]], m.points_b[m.pairs[:, 1]],
                                      reflection=m.mirrored)
        return FoldSequence(True, prototypes.labels[k], k, axes,
                            tuple(a.transformed(transform) for a in axes), float(cost),
                            single.cost, contour, "", timings)
    axes = (single.axis,) if single.folded else ()
    seen = (Line.through(*single.observed_axis),) if single.folded else ()
    return FoldSequence(single.folded, single.label, single.prototype, axes, seen,
                        single.cost, single.cost, contour, single.reason, timings)


def _line_dict(line: Line) -> dict:
    return {"theta": line.theta, "rho": line.rho, "theta_degrees": float(np.degrees(line.theta))}

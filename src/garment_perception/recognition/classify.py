"""Garment type from a silhouette: nearest prototype by shape matching (report section 4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from garment_perception.geometry import Contour
from garment_perception.imaging.segmentation import garment_outline
from garment_perception.recognition.prototypes import SAME_OUTLINE, PrototypeSet
from garment_perception.shape.matching import match

__all__ = ["Classification", "classify", "UNKNOWN"]

UNKNOWN = "unknown"


@dataclass(frozen=True, eq=False)
class Classification:
    """What :func:`classify` found.

    Attributes
    ----------
    label : str
        The type of the best prototype, or ``"unknown"`` when its cost is above the set's
        threshold.
    best_type : str
        The type of the best prototype, whatever the threshold.
    cost : float
        Matching cost against the best prototype (mean per point; 0 = identical).
    ranking : dict of str to float
        Best cost per type, cheapest first.
    prototype : int
        Index of the best prototype in the set.
    prototype_source : str
        Where that prototype came from.
    mirrored : bool
        Whether the outline matched as its mirror image.
    pairs : ndarray of shape (k, 2), int64
        Corresponding indices into ``points`` and ``prototype_points``.
    points, prototype_points : ndarray of shape (n, 2), float64
        Sample points ``(x, y)`` of the outline (pixels of the input) and of the
        prototype (pixels of its own image).
    contour : Contour
        The outline classified.
    threshold : float
        The set's "unknown" threshold.
    same_outline : tuple of str
        Garments that share this type's outline and cannot be told apart by it.
    method : str
        Matching method.
    cut_by_border : bool or None
        Whether the garment touches the image border (its outline there is the image's,
        not the garment's, and the answer is less sure); None for a contour input.
    """

    label: str
    best_type: str
    cost: float
    ranking: dict
    prototype: int
    prototype_source: str
    mirrored: bool
    pairs: np.ndarray
    points: np.ndarray
    prototype_points: np.ndarray
    contour: Contour
    threshold: float
    same_outline: tuple
    method: str
    cut_by_border: bool | None = None

    @property
    def known(self) -> bool:
        """bool: whether the best cost is within the threshold."""
        return self.label != UNKNOWN

    def to_dict(self) -> dict:
        """Return a JSON-ready dict (the CLI's ``--json``)."""
        return {
            "label": self.label, "best_type": self.best_type, "cost": self.cost,
            "known": self.known,
            "threshold": None if np.isinf(self.threshold) else self.threshold,
            "ranking": self.ranking, "prototype": self.prototype,
            "prototype_source": self.prototype_source, "mirrored": self.mirrored,
            "same_outline": list(self.same_outline), "method": self.method,
            "cut_by_border": self.cut_by_border,
            "correspondences": [
                {"point": self.points[i].round(2).tolist(),
                 "prototype_point": self.prototype_points[j].round(2).tolist()}
                for i, j in self.pairs],
        }


def classify(shape, prototypes: PrototypeSet) -> Classification:
    """Recognise a garment's type from its outline, mask or photo.

    Parameters
    ----------
    shape : Contour, ndarray of shape (H, W) bool, or ndarray of shape (H, W, 3) uint8
        The garment's outline; or a mask (True on the garment; its dominant component
        is traced); or an RGB photo, segmented by
        :func:`~garment_perception.imaging.segmentation.segment_image`.
    prototypes : PrototypeSet
        Labelled prototypes (for example
        :func:`~garment_perception.recognition.default_prototypes`).

    Returns
    -------
    Classification
        Type, costs per type, best prototype and the point correspondences to it.

    Raises
    ------
    BadImageError, EmptyMaskError, MultipleBlobsError, ShapeTooSmallError
        If the input holds no usable garment outline.

    Notes
    -----
    One description of the outline (O(n^3) for IDSC's shortest paths, n = 100 points)
    and one DP match per prototype (O(n^2 log n) each, mirror included).

    Examples
    --------
    >>> sq = Contour([[0, 0], [0, 30], [30, 30], [30, 0]])
    >>> tri = Contour([[0, 0], [15, 30], [30, 0]])
    >>> ps = PrototypeSet(("towel", "skirt"), (sq, tri), ("a", "b"), n_points=30)
    >>> r = classify(Contour([[0, 0], [0, 60], [62, 60], [60, 0]]), ps)
    >>> r.label, list(r.ranking)
    ('towel', ['towel', 'skirt'])
    """
    contour, cut = garment_outline(shape)
    matcher = prototypes.matcher
    query = matcher.describe(contour)
    costs = matcher.costs(query)
    best = int(np.argmin(costs))
    ranking = {}
    for i in np.argsort(costs, kind="stable"):
        ranking.setdefault(prototypes.labels[i], float(costs[i]))
    m = match(query, matcher.descriptors[best], method=prototypes.method)
    best_type = prototypes.labels[best]
    cost = float(costs[best])
    return Classification(
        label=best_type if cost <= prototypes.threshold else UNKNOWN, best_type=best_type,
        cost=cost, ranking=ranking, prototype=best,
        prototype_source=prototypes.sources[best], mirrored=m.mirrored, pairs=m.pairs,
        points=m.points_a, prototype_points=m.points_b, contour=contour,
        threshold=prototypes.threshold, same_outline=SAME_OUTLINE.get(best_type, ()),
        method=prototypes.method, cut_by_border=cut)

"""Prototype sets: a few labelled outlines per garment type, chosen from data.

The report matches a garment against a few prototypes per type and proposes, as future
work, to choose them by clustering; :func:`select_prototypes` does so by k-medoids on
the matrix of shape-matching costs within each type, with the number of prototypes per
type chosen by the silhouette width (Rousseeuw 1987).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from garment_perception.errors import DatasetError
from garment_perception.geometry import Contour
from garment_perception.shape._dp_nb import pairwise_kernel
from garment_perception.shape.matching import DEFAULT_PENALTY, METHODS, Matcher, describe

__all__ = [
    "PrototypeSet",
    "SAME_OUTLINE",
    "cost_matrix",
    "select_prototypes",
    "load_prototypes",
    "default_prototypes",
]

FORMAT = "garment-perception/prototypes/1"

#: Garments a silhouette cannot tell apart, listed under the type that stands for them.
SAME_OUTLINE = {
    "longsleeve": ("long-sleeved shirt", "long-sleeved top", "sweater"),
    "tshirt": ("T-shirt", "short-sleeved shirt", "polo"),
}

_DATA = Path(__file__).parent / "data"


@dataclass(frozen=True, eq=False)
class PrototypeSet:
    """Labelled prototype outlines, described once for matching.

    Attributes
    ----------
    labels : tuple of str
        The type of each prototype.
    contours : tuple of Contour
        The outlines, in pixels ``(x, y)`` of the image each came from.
    sources : tuple of str
        Where each outline came from (an image file, a simulated sample).
    method : str
        Matching method the descriptors are made for (one of ``METHODS``).
    n_points : int
        Sample points per outline.
    threshold : float
        Best costs above this mean "unknown" (``inf``: never).
    info : dict
        How the set was made (data, K per type, silhouette widths), JSON-ready.

    Examples
    --------
    >>> sq = Contour([[0, 0], [0, 30], [30, 30], [30, 0]])
    >>> tri = Contour([[0, 0], [15, 30], [30, 0]])
    >>> ps = PrototypeSet(("towel", "skirt"), (sq, tri), ("a", "b"), n_points=30)
    >>> ps.types
    ('skirt', 'towel')
    """

    labels: tuple
    contours: tuple
    sources: tuple
    method: str = "idsc"
    n_points: int = 100
    threshold: float = float("inf")
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        if not (len(self.labels) == len(self.contours) == len(self.sources)):
            raise ValueError("labels, contours and sources must have the same length")
        if not self.labels:
            raise ValueError("a prototype set needs at least one prototype")
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")

    def __len__(self) -> int:
        return len(self.labels)

    @property
    def types(self) -> tuple:
        """Tuple of str: the distinct types, sorted."""
        return tuple(sorted(set(self.labels)))

    @cached_property
    def matcher(self) -> Matcher:
        """Matcher: the prototypes described for ``method`` (computed once)."""
        return Matcher(self.contours, method=self.method, n_points=self.n_points)

    def with_method(self, method: str) -> PrototypeSet:
        """Return the same prototypes to be matched with another method.

        The "unknown" threshold belongs to the set's own method; another method gets none.
        """
        return PrototypeSet(self.labels, self.contours, self.sources, method, self.n_points,
                            self.threshold if method == self.method else float("inf"),
                            dict(self.info))

    def save(self, path) -> Path:
        """Write the set to a ``.npz`` file (outlines and a JSON header)."""
        path = Path(path)
        points = [c.points for c in self.contours]
        header = {"format": FORMAT, "labels": list(self.labels), "sources": list(self.sources),
                  "method": self.method, "n_points": self.n_points,
                  "threshold": self.threshold, "info": self.info}
        np.savez_compressed(path, header=np.array(json.dumps(header)),
                            points=np.concatenate(points).astype(np.float32),
                            offsets=np.cumsum([0] + [len(p) for p in points]))
        return path


def load_prototypes(path) -> PrototypeSet:
    """Read a prototype set written by :meth:`PrototypeSet.save`.

    Raises
    ------
    DatasetError
        If the file is missing or not a prototype set.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            if header.get("format") != FORMAT:
                raise DatasetError(f"{path}: unknown prototype format "
                                   f"{header.get('format')!r}")
            points, offsets = data["points"].astype(np.float64), data["offsets"]
    except (OSError, KeyError, ValueError, AttributeError) as exc:
        if isinstance(exc, DatasetError):
            raise
        raise DatasetError(f"{path}: not a prototype set ({exc})") from None
    contours = tuple(Contour(points[a:b]) for a, b in zip(offsets[:-1], offsets[1:],
                                                          strict=True))
    return PrototypeSet(tuple(header["labels"]), contours, tuple(header["sources"]),
                        header["method"], int(header["n_points"]), float(header["threshold"]),
                        header.get("info", {}))


def default_prototypes(kind: str = "flat") -> PrototypeSet:
    """Load a prototype set shipped with the package.

    Parameters
    ----------
    kind : {"flat", "hanging", "folding"}
        ``"flat"``: garments lying flat, chosen from the CC0 photos of the clothing
        dataset (train split). ``"hanging"``: garments held at two points after
        lowest-point regrasps, chosen from the simulated data. ``"folding"``: one clean,
        unfolded outline per type (T-shirt, long sleeves, trousers, shorts, skirt) from
        the same CC0 photos (validation split, masks reviewed by eye), each scaled to an
        area of 300^2 px, for :func:`~garment_perception.folding.detect_fold`.

    Returns
    -------
    PrototypeSet
    """
    kinds = ("flat", "hanging", "folding")
    if kind not in kinds:
        raise ValueError(f"kind must be one of {kinds}, got {kind!r}")
    return load_prototypes(_DATA / f"{kind}.npz")


def cost_matrix(contours, *, method: str = "idsc", n_points: int = 100,
                penalty: float = DEFAULT_PENALTY) -> np.ndarray:
    """Compute the matching cost of every pair of outlines (symmetric, zero diagonal).

    Parameters
    ----------
    contours : sequence of Contour
    method : {"idsc", "sc"}
        A DP method (its costs are symmetric).
    n_points : int
        Sample points per outline.
    penalty : float
        DP cost of an unmatched point.

    Returns
    -------
    ndarray of shape (N, N), float64
        Mean cost per point, as :func:`~garment_perception.shape.match` reports it.

    Notes
    -----
    O(N^2 (n^2 K + n^2 log n)) for N outlines of n points: each unordered pair is
    matched once, mirror included.

    Examples
    --------
    >>> sq = Contour([[0, 0], [0, 30], [30, 30], [30, 0]])
    >>> c = cost_matrix([sq, sq.transformed(scale=2.0)], n_points=20)
    >>> c.shape, float(c[0, 1]) < 1e-6
    ((2, 2), True)
    """
    if method not in ("idsc", "sc"):
        raise ValueError(f"method must be 'idsc' or 'sc', got {method!r}")
    ds = [describe(c, method=method, n_points=n_points) for c in contours]
    n = len(ds)
    out = np.zeros((n, n))
    if n < 2:
        return out
    hist = np.stack([d.histograms for d in ds])
    rows, cols = np.triu_indices(n, k=1)
    vals = np.empty(len(rows))
    pairwise_kernel(hist, np.stack([d.mirrored for d in ds]),
                    np.ascontiguousarray(hist.transpose(0, 2, 1)), rows.astype(np.int64),
                    cols.astype(np.int64), float(penalty), True, vals)
    out[rows, cols] = out[cols, rows] = vals / n_points
    return out


def select_prototypes(costs, *, k="auto", k_max: int = 6, seed: int = 0) -> dict:
    """Choose representative members of one type by k-medoids on their costs.

    Parameters
    ----------
    costs : ndarray of shape (N, N)
        Symmetric dissimilarities within one type (:func:`cost_matrix`).
    k : int or "auto"
        Number of prototypes; ``"auto"`` tries 2 to ``k_max`` and keeps the K with the
        widest mean silhouette.
    k_max : int
        Largest K tried by ``"auto"``.
    seed : int
        Seeds FasterPAM's initialisation.

    Returns
    -------
    dict
        ``medoids`` (indices, list of int), ``k``, ``loss`` and ``silhouette`` (mean
        width per K tried, ``{K: width}``; empty when K is given or N < 3).

    Notes
    -----
    FasterPAM (Schubert & Rousseeuw 2021), O(N^2) per swap pass, from the ``kmedoids``
    package; the silhouette is O(N^2) per K.

    Examples
    --------
    >>> pts = np.array([0.0, 0.1, 0.2, 5.0, 5.1, 5.2])
    >>> out = select_prototypes(np.abs(pts[:, None] - pts[None]), k="auto", k_max=3)
    >>> out["k"], sorted(out["medoids"])
    (2, [1, 4])
    """
    import kmedoids

    d = np.asarray(costs, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] != d.shape[1] or len(d) == 0:
        raise ValueError(f"costs must be a non-empty square matrix, got shape {d.shape}")
    n = len(d)
    if k != "auto" and not (isinstance(k, int | np.integer) and 1 <= k <= n):
        raise ValueError(f"k must be 'auto' or an int in [1, {n}], got {k!r}")
    widths = {}
    if k == "auto":
        if n < 3:
            k = 1
        else:
            for kk in range(2, min(k_max, n - 1) + 1):
                fit = kmedoids.fasterpam(d, kk, init="build", random_state=seed)
                widths[kk] = float(kmedoids.silhouette(d, fit.labels)[0])
            k = max(widths, key=lambda kk: (widths[kk], -kk))
    fit = kmedoids.fasterpam(d, int(k), init="build", random_state=seed)
    return {"medoids": [int(i) for i in fit.medoids], "k": int(k), "loss": float(fit.loss),
            "silhouette": widths}

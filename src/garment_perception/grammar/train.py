"""Learning a grammar's attribute ranges, nearest-neighbour samples and mean shapes.

Training (report section 6.5) parses each labelled outline with its own type's rules
only, keeps its best complete configuration, and records the attribute ratios, which
become per-type ranges and the samples of the nearest-neighbour inference, and the
positions of the role points, whose Procrustes mean and spread drive the top-down
prediction of hidden parts.
"""

from __future__ import annotations

import json
from dataclasses import replace
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from garment_perception.errors import DatasetError, GarmentPerceptionError
from garment_perception.geometry.transforms import apply_transform, fit_similarity
from garment_perception.grammar.parse import (
    ParseParameters,
    parse,
    scored_candidates,
)
from garment_perception.grammar.primitives import PI, extract_primitives
from garment_perception.grammar.rules import (
    Grammar,
    attribute_space,
    from_attribute_space,
    report_grammar,
)
from garment_perception.grammar.topdown import _point_getter

__all__ = ["train_grammar", "default_grammar", "load_grammar", "save_grammar",
           "role_points"]

#: Learned range: these quantiles of the training values, widened by this share of the
#: range (in :func:`~garment_perception.grammar.rules.attribute_space`).
RANGE_QUANTILES = (0.02, 0.98)
RANGE_MARGIN = 0.1
#: Nearest-neighbour scale (attribute space) of an attribute too few parses had.
DEFAULT_SCALE = 0.3
#: The smallest nearest-neighbour scale (attribute space): garments vary by 20 % or more.
MIN_SCALE = 0.2


def role_points(grammar: Grammar, gtype) -> list[str]:
    """Name the points of a type's mean shape: each Pi's two corners, each Lambda's apex."""
    names = []
    for role in grammar.roles(gtype.symbol):
        pi = grammar.role_kind(gtype.symbol, role) == PI
        names += [role + ".left", role + ".right"] if pi else [role]
    return names


def _best_candidate(grammar, gtype, contour, params):
    """Find an outline's cheapest configuration of its own type, hand-set ranges.

    Complete or partial; returns its cost, attribute values, role points (None unless
    complete) and whether it is complete.
    """
    sets = [extract_primitives(contour, **kw) for kw in (params.primitives, *params.scales)]
    hand = replace(params, ranges="hand")
    best = min(scored_candidates(grammar, [gtype], sets, hand), key=lambda c: c.cost,
               default=None)
    if best is None:
        return None
    pts = None
    if best.complete:
        point = _point_getter(best.prims, best.binding)
        pts = np.array([point(n) for n in role_points(grammar, gtype)])
    return best.cost, best.values, pts, best.complete


def _procrustes_mean(shapes: np.ndarray, iterations: int = 5):
    """Generalised Procrustes mean of (S, P, 2) point sets; per-point residual spread."""
    mean = shapes[0] - shapes[0].mean(axis=0)
    mean /= np.sqrt((mean**2).sum())
    for _ in range(iterations):
        aligned = np.array([apply_transform(fit_similarity(s, mean)[0], s) for s in shapes])
        mean = aligned.mean(axis=0)
        mean -= mean.mean(axis=0)
        mean /= np.sqrt((mean**2).sum())
    aligned = np.array([apply_transform(fit_similarity(s, mean)[0], s) for s in shapes])
    std = np.sqrt(((aligned - mean) ** 2).sum(axis=2).mean(axis=0))
    return mean, std


def train_grammar(outlines, labels, grammar: Grammar | None = None, *,
                  params: ParseParameters | None = None, cost_quantile: float = 0.99):
    """Learn attribute ranges, samples and mean shapes from labelled outlines.

    Parameters
    ----------
    outlines : sequence of Contour or (N, 2) arrays
    labels : sequence of str
        Type names; outlines of types the grammar lacks are skipped.
    grammar : Grammar, optional
        Defaults to :func:`~garment_perception.grammar.rules.report_grammar`.
    params : ParseParameters, optional
        Orientation and primitive settings used to parse the training outlines.
    cost_quantile : float
        The "unknown" threshold is this quantile of the training outlines' fits, each
        scored without its own sample (leave one out).

    Returns
    -------
    grammar : Grammar
        With :attr:`Grammar.learned` filled.
    report : dict
        Per type: ``n`` outlines, ``parsed`` (with a complete parse), ``failed`` files.

    Raises
    ------
    DatasetError
        If no type got at least three parses, complete or partial.

    Examples
    --------
    >>> from garment_perception.datasets.synthetic import garment_outline
    >>> kinds = ("trousers", "tshirt")
    >>> outlines = [garment_outline(k, rng=np.random.default_rng(s)) * 150
    ...             for k in kinds for s in range(4)]
    >>> g, report = train_grammar(outlines, [k for k in kinds for _ in range(4)])
    >>> report["trousers"]["parsed"], g.learned["trousers"]["n"]
    (4, 4)
    """
    grammar = grammar or report_grammar()
    params = params or ParseParameters()
    names = {t.name for t in grammar.types}
    collected = {t: {"values": [], "shapes": []} for t in names}
    report = {t: {"n": 0, "parsed": 0} for t in names}
    owners = []  # (outline, label, its row among the label's samples)
    for outline, label in zip(outlines, labels, strict=True):
        if label not in names:
            continue
        report[label]["n"] += 1
        try:
            best = _best_candidate(grammar, grammar.type(label), outline, params)
        except GarmentPerceptionError:
            best = None
        if best is None:
            continue
        report[label]["parsed"] += best[3]
        report[label]["partial"] = report[label].get("partial", 0) + (not best[3])
        owners.append((outline, label, len(collected[label]["values"])))
        collected[label]["values"].append(best[1])
        if best[3]:
            collected[label]["shapes"].append(best[2])
    learned = {}
    for gtype in grammar.types:
        got = collected[gtype.name]
        attrs = [a.name for a in gtype.attributes]
        samples = attribute_space([[v.get(a, np.nan) for a in attrs]
                                   for v in got["values"]]).reshape(-1, len(attrs))
        counts = np.isfinite(samples).sum(axis=0)
        if len(samples) < 3:
            continue
        # an attribute fewer than three training parses had keeps its hand-set range
        few = counts < 3
        hand = attribute_space([a.hand_range for a in gtype.attributes])
        lo, hi = np.where(few, hand[:, 0], 0.0), np.where(few, hand[:, 1], 0.0)
        if (~few).any():
            q = np.nanquantile(samples[:, ~few], RANGE_QUANTILES, axis=0)
            lo[~few], hi[~few] = q[0], q[1]
        # widened by a share of their width, and never narrower than MIN_SCALE
        width = np.where(few, 0.0, np.maximum(hi - lo, MIN_SCALE))
        spread = np.array([np.nanstd(samples[:, k]) if not few[k] else DEFAULT_SCALE
                           for k in range(len(attrs))])
        entry = {
            "attributes": attrs,
            "ranges": {a: [float(max(from_attribute_space(lo[k] - RANGE_MARGIN * width[k]),
                                     0.0)),
                           float(from_attribute_space(hi[k] + RANGE_MARGIN * width[k]))]
                       for k, a in enumerate(attrs)},
            # NaN (an attribute a partial parse lacks) is written as null
            "samples": [[None if not np.isfinite(x) else round(float(x), 5) for x in row]
                        for row in samples],
            "scale": np.maximum(spread, MIN_SCALE).round(5).tolist(),
            "points": role_points(grammar, gtype),
            "n": len(samples),
            "n_complete": len(got["shapes"]),
        }
        if len(got["shapes"]) >= 3:
            mean, std = _procrustes_mean(np.asarray(got["shapes"]))
            entry["mean_shape"] = np.round(mean, 6).tolist()
            entry["shape_std"] = np.round(std, 6).tolist()
        learned[gtype.name] = entry
    if not learned:
        raise DatasetError("no garment type had three outlines with a parse: "
                           "nothing to learn")
    # the "unknown" threshold from leave-one-out costs: with its own sample in the
    # nearest-neighbour set every training outline would look perfect
    costs = []
    for outline, label, k in owners:
        if label not in learned:
            continue
        entry = dict(learned[label])
        entry["samples"] = entry["samples"][:k] + entry["samples"][k + 1:]
        try:
            costs.append(parse(outline, grammar.with_learned({**learned, label: entry}),
                               params=params).fit)
        except GarmentPerceptionError:
            pass
    finite = [c for c in costs if np.isfinite(c)]
    learned["max_cost"] = float(np.quantile(finite, cost_quantile)) if finite else 1.5
    return grammar.with_learned(learned), report


def save_grammar(grammar: Grammar, path) -> Path:
    """Write a grammar (rules, types and what it learnt) as JSON."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(grammar.to_dict()))
    return path


def load_grammar(path) -> Grammar:
    """Read a grammar written by :func:`save_grammar`.

    Raises
    ------
    DatasetError
        If the file is missing or not a grammar.
    """
    try:
        return Grammar.from_dict(json.loads(Path(path).read_text()))
    except FileNotFoundError:
        raise DatasetError(f"no grammar file at {path}") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise DatasetError(f"{path} is not a grammar file: {exc}") from None


@lru_cache(maxsize=1)
def default_grammar() -> Grammar:
    """Return the shipped grammar, its attributes learnt on the clothing train split.

    Falls back to the untrained :func:`~garment_perception.grammar.rules.report_grammar`
    if the data file is absent.
    """
    ref = resources.files("garment_perception.grammar") / "data" / "clothing.json"
    if not ref.is_file():
        return report_grammar()
    return Grammar.from_dict(json.loads(ref.read_text()))

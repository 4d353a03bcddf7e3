"""The report's fold-detection protocol (section 5.3) on real garment outlines, and beyond it.

Protocol: each garment's outline (from a photo, segmented and reviewed by eye) is folded
virtually along lines through random pairs of its outline points (the smaller part laid
over), turned and moved at random, and handed to :func:`detect_fold`. A fold is detected
when the axis found on the prototype is within ``0.1`` (distance normalised by the major
axis of the prototype's equivalent ellipse, measured from its centroid) and 5 degrees of
the true one.

Beyond the report: the same folds against a *different* garment of the type (scored in
the image, where no common frame exists), all types competing, two folds in a row, and
the CTU CloPeMa pants folded for real (scored against the annotated fold lines).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from garment_perception.bench._parallel import parallel_map
from garment_perception.errors import DatasetError, GarmentPerceptionError
from garment_perception.folding.detect import detect_fold
from garment_perception.folding.parameters import FoldParameters
from garment_perception.folding.sequential import detect_folds
from garment_perception.geometry import (
    Contour,
    Line,
    apply_transform,
    equivalent_major_axis,
    fold_polygon,
    line_difference,
)
from garment_perception.geometry.folding import random_fold_line
from garment_perception.imaging.io import read_image
from garment_perception.imaging.segmentation import garment_outline
from garment_perception.recognition.prototypes import PrototypeSet

__all__ = ["FOLD_TOLERANCE", "draw_fold_sheet", "fold_prototypes", "fold_trials",
           "load_fold_garments", "run_ctu_folds", "run_fold_benchmark", "score_axis"]

#: Detection tolerance of the report: (normalised distance, degrees).
FOLD_TOLERANCE = (0.1, 5.0)

#: Every garment is scaled to this square root of its area (pixels), standing in for the
#: metric scale a calibrated camera gives, so that garments from different photos compare.
GARMENT_SIZE = 300.0


def load_fold_garments(listing, data) -> list[dict]:
    """Segment and trace the garments a listing names.

    Parameters
    ----------
    listing : path-like
        CSV with columns ``file`` (relative to ``data``), ``type`` and ``role``
        (``prototype`` or ``second``).
    data : path-like
        The photo folder.

    Returns
    -------
    list of dict
        ``file``, ``type``, ``role`` and ``contour`` (scaled to :data:`GARMENT_SIZE`).

    Raises
    ------
    DatasetError
        If the listing or a photo is missing.
    """
    listing, data = Path(listing), Path(data)
    if not listing.is_file():
        raise DatasetError(f"{listing}: no such garment listing")
    out = []
    with listing.open(newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            path = data / row["file"]
            if not path.is_file():
                raise DatasetError(f"{path}: photo named in {listing.name} is missing")
            contour, _ = garment_outline(read_image(path))
            contour = contour.simplify(0.5)
            scale = GARMENT_SIZE / np.sqrt(contour.area)
            out.append({"file": row["file"], "type": row["type"], "role": row["role"],
                        "contour": contour.transformed(scale=scale)})
    return out


def fold_prototypes(garments: list[dict], *, source: str = "") -> PrototypeSet:
    """Return the ``prototype`` garments of a listing as a set (the shipped "folding")."""
    protos = [g for g in garments if g["role"] == "prototype"]
    if not protos:
        raise DatasetError("the listing has no garment with role 'prototype'")
    return PrototypeSet(tuple(g["type"] for g in protos), tuple(g["contour"] for g in protos),
                        tuple(g["file"] for g in protos),
                        info={"listing": source, "garment_size_px": GARMENT_SIZE,
                              "data": "clothing-dataset-small (CC0)"})


def fold_trials(contour: Contour, n: int, *, seed: int, twice: bool = False) -> list[dict]:
    """Draw ``n`` seeded random folds of one outline, as the report's protocol does.

    Returns
    -------
    list of dict
        ``lines`` (one or two :class:`Line`, in the garment's frame), ``outline`` (the
        folded outline, turned and moved at random) and ``transform`` (the 2x3 matrix from
        the garment's frame to the outline's).
    """
    rng = np.random.default_rng(seed)
    trials = []
    while len(trials) < n:
        line = random_fold_line(contour, rng)
        folded = fold_polygon(contour, line).outline
        lines = [line]
        if twice:
            try:
                second = random_fold_line(folded, rng)
                folded = fold_polygon(folded, second).outline
            except GarmentPerceptionError:
                continue
            lines.append(second)
        angle, shift = rng.uniform(0, 2 * np.pi), rng.uniform(-100, 100, size=2)
        rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        centre = folded.centroid
        matrix = np.column_stack([rot, centre + shift - rot @ centre])
        trials.append({"lines": lines, "outline": Contour(apply_transform(matrix, folded.points)),
                       "transform": matrix})
    return trials


def score_axis(found: Line | None, truth: Line, *, origin, scale: float) -> tuple[float, float]:
    """Normalised distance and angle (degrees) between two axes; ``inf`` when none found."""
    if found is None:
        return float("inf"), float("inf")
    d_rho, d_theta = line_difference(found.shifted_origin(origin), truth.shifted_origin(origin))
    return d_rho / scale, float(np.degrees(d_theta))


def _within(d_rho: float, d_theta: float) -> bool:
    return d_rho <= FOLD_TOLERANCE[0] and d_theta <= FOLD_TOLERANCE[1]


def _run_trial(job) -> dict:
    """One folded outline through detection; scored on the prototype and in the image."""
    trial, garment, prototypes, truth_index, params, twice = job
    contour = garment["contour"]
    origin, scale = contour.centroid, equivalent_major_axis(contour)
    record = {"type": garment["type"], "file": garment["file"]}
    try:
        if twice:
            found = detect_folds(trial["outline"], prototypes, parameters=params)
            axes = list(found.axes)
            record.update(label=found.label, folded=found.folded, cost=found.cost,
                          seconds=found.timings.get("total", 0.0))
            scores = [[score_axis(a, t, origin=origin, scale=scale) for a in axes]
                      for t in trial["lines"]]
            # the order of two folds is not observable when they do not overlap: score
            # the better assignment of found axes to true ones
            both = 0
            for order in ((0, 1), (1, 0)):
                if len(axes) == 2 and all(_within(*scores[t][order[t]]) for t in (0, 1)):
                    both = 1
            record.update(both=both, n_found=len(axes))
            return record
        found = detect_fold(trial["outline"], prototypes, parameters=params)
    except GarmentPerceptionError as exc:
        record.update(error=str(exc), detected=False, label=None)
        return record
    truth = trial["lines"][0]
    d_rho, d_theta = score_axis(found.axis, truth, origin=origin, scale=scale)
    same_prototype = truth_index is not None and found.prototype == truth_index
    if not same_prototype:  # scored in the image only
        d_rho = d_theta = float("inf")
    # in the image: the visible axis found against the true line carried into the image
    matrix = trial["transform"]
    true_image = truth.transformed(matrix)
    found_image = (Line.through(*found.observed_axis) if len(found.observed_axis) == 2
                   else None)
    i_rho, i_theta = score_axis(found_image, true_image,
                                origin=trial["outline"].centroid, scale=scale)
    record.update(
        label=found.label, folded=found.folded, cost=found.cost,
        d_rho=d_rho, d_theta=d_theta,
        detected=bool(found.folded and same_prototype and _within(d_rho, d_theta)),
        image_d_rho=i_rho, image_d_theta=i_theta,
        image_detected=bool(found.folded and _within(i_rho, i_theta)),
        seconds=sum(found.timings.values()),
        verification_seconds=found.timings.get("verification", 0.0))
    return record


def run_fold_benchmark(garments: list[dict], *, mode: str = "same", folds: int = 60,
                       seed: int = 0, parameters: FoldParameters | None = None,
                       jobs: int = 1, quiet: bool = False) -> dict:
    """Fold every ``prototype`` garment ``folds`` times and detect the folds.

    Parameters
    ----------
    garments : list of dict
        From :func:`load_fold_garments`.
    mode : {"same", "cross", "cross-many", "types", "twice"}
        ``same``: the garment is its own and only prototype (the report's protocol);
        ``cross``: the ``second`` garment of the type is folded, the ``prototype`` one
        detects; ``cross-many``: the same, with every other listed garment of the type
        (``prototype`` and ``third``) as prototypes; ``types``: all prototypes compete
        (type discrimination); ``twice``: two folds in a row, the garment its own
        prototype, both axes must be found.
    folds, seed
        Folds per garment and the seed they are drawn from (garment ``i`` uses
        ``seed + i``).
    parameters : FoldParameters, optional
    jobs : int
        Worker processes.

    Returns
    -------
    dict
        ``records`` (one per fold), ``per_type`` and ``overall`` summaries, JSON-ready.
    """
    if mode not in ("same", "cross", "cross-many", "types", "twice"):
        raise ValueError(f"mode must be same, cross, cross-many, types or twice, got {mode!r}")
    params = parameters or FoldParameters()
    everyone = fold_prototypes(garments)
    protos = [g for g in garments if g["role"] == "prototype"]
    jobs_list = []
    for i, proto in enumerate(protos):
        folded = proto
        if mode.startswith("cross"):
            folded = next((g for g in garments
                           if g["role"] == "second" and g["type"] == proto["type"]), None)
            if folded is None:
                raise DatasetError(f"no second garment of type {proto['type']!r}")
        if mode == "types":
            prototypes, truth_index = everyone, i
        elif mode == "cross-many":
            others = [g for g in garments if g["type"] == proto["type"] and g is not folded]
            prototypes = PrototypeSet(tuple(g["type"] for g in others),
                                      tuple(g["contour"] for g in others),
                                      tuple(g["file"] for g in others))
            truth_index = None
        else:
            prototypes = PrototypeSet((proto["type"],), (proto["contour"],), (proto["file"],))
            truth_index = 0 if mode != "cross" else None
        for trial in fold_trials(folded["contour"], folds, seed=seed + i,
                                 twice=mode == "twice"):
            jobs_list.append((trial, folded, prototypes, truth_index, params,
                              mode == "twice"))
    records = parallel_map(_run_trial, jobs_list, jobs=jobs, label=f"folds ({mode})",
                           quiet=quiet)
    return {"mode": mode, "folds_per_garment": folds, "seed": seed,
            "tolerance": {"d_rho": FOLD_TOLERANCE[0], "d_theta_degrees": FOLD_TOLERANCE[1]},
            "parameters": dict(params.__dict__),
            "garments": [{"type": g["type"], "file": g["file"], "role": g["role"]}
                         for g in garments],
            "per_type": _summaries(records, mode), "overall": _summary(records, mode),
            "records": records}


def _mismatch(record: dict, mode: str) -> bool:
    """Tell whether a verified fold is far from the truth (twice the tolerance) or mistyped.

    The report's "mismatches": a wrong hypothesis verified, not an axis found a little
    off. ``cross`` is judged in the image (there is no common frame on the prototype).
    """
    if not record.get("folded"):
        return False
    if record.get("label") != record["type"]:
        return True
    d_rho, d_theta = ((record["image_d_rho"], record["image_d_theta"])
                      if mode.startswith("cross")
                      else (record["d_rho"], record["d_theta"]))
    return d_rho > 2 * FOLD_TOLERANCE[0] or d_theta > 2 * FOLD_TOLERANCE[1]


def _summaries(records, mode) -> dict:
    types = sorted({r["type"] for r in records})
    return {t: _summary([r for r in records if r["type"] == t], mode) for t in types}


def _summary(records, mode) -> dict:
    n = len(records)
    out = {"folds": n, "errors": sum("error" in r for r in records)}
    if mode == "twice":
        out["both_detected"] = float(np.mean([r.get("both", 0) for r in records]))
        out["seconds_mean"] = float(np.mean([r.get("seconds", 0.0) for r in records]))
        return out
    hits = [r for r in records if r.get("detected")]
    out.update(
        mismatches=sum(1 for r in records if _mismatch(r, mode)),
        detected=len(hits) / n if n else 0.0,
        image_detected=float(np.mean([r.get("image_detected", False) for r in records])),
        type_right=float(np.mean([r.get("label") == r["type"] for r in records])),
        not_folded=sum(1 for r in records if r.get("folded") is False),
        seconds_mean=float(np.mean([r.get("seconds", 0.0) for r in records])),
        verification_share=float(np.sum([r.get("verification_seconds", 0.0)
                                         for r in records])
                                 / max(np.sum([r.get("seconds", 0.0) for r in records]),
                                       1e-12)))
    if hits and not mode.startswith("cross"):
        # the report's table: mean and std over the detected folds (its outliers dropped)
        dr = np.array([r["d_rho"] for r in hits])
        dt = np.array([r["d_theta"] for r in hits])
        out.update(d_rho_mean=float(dr.mean()), d_rho_std=float(dr.std()),
                   d_theta_mean=float(dt.mean()), d_theta_std=float(dt.std()))
    return out


def run_ctu_folds(folder, *, flat: str = "cloA00023.yaml", folded: str = "cloA02321.yaml",
                  parameters: FoldParameters | None = None) -> dict:
    """Detect the folds of the CTU CloPeMa folded pants against their own flat view.

    The two pictures were taken by the same camera over the same floor, so the flat
    pants, segmented the same way, are a prototype in the same units. Dark pants on a
    light floor whose right edge is in shadow: the silhouettes are the darkest class of a
    three-class Otsu threshold of the grey image (two-class Otsu takes in the shadow,
    GrabCut the spot-lit floor). Each annotated fold line (the two vertices named
    ``fold_k``) is compared with the nearest detected axis in the image; distances are
    normalised by the major axis of the flat pants.

    Returns
    -------
    dict
        The detected axes, their errors against each annotated fold, timings; JSON-ready.
    """
    from garment_perception.datasets.ctu import read_ctu_annotation

    root = Path(folder)
    root = root / "example" if (root / "example").is_dir() else root
    params = parameters or FoldParameters()
    outlines, notes = {}, {}
    for key, name in (("flat", flat), ("folded", folded)):
        notes[key] = read_ctu_annotation(root / name)
        outlines[key] = ctu_outline(root / notes[key].rgb)
    prototypes = PrototypeSet((notes["flat"].type,), (outlines["flat"],), (flat,))
    found = detect_folds(outlines["folded"], prototypes, parameters=params)
    scale = equivalent_major_axis(outlines["flat"])
    origin = outlines["folded"].centroid
    truths = notes["folded"].fold_lines
    errors = {}
    for name, (line, _) in truths.items():
        scored = [score_axis(a, line, origin=origin, scale=scale) for a in found.observed_axes]
        d_rho, d_theta = min(scored, key=lambda e: e[1] + 100 * e[0]) if scored else (
            float("inf"), float("inf"))
        errors[name] = {"d_rho": d_rho, "d_theta_degrees": d_theta,
                        "detected": _within(d_rho, d_theta)}
    return {"flat": flat, "folded": folded, "result": found.to_dict(),
            "annotated_folds": {n: {"theta_degrees": float(np.degrees(ln.theta)),
                                    "rho": ln.rho, "ends": ends.round(1).tolist()}
                                for n, (ln, ends) in truths.items()},
            "errors": errors, "normalised_by": "major axis of the flat pants",
            "flat_major_axis_px": scale}


def ctu_outline(path) -> Contour:
    """Return the garment's outline in a CTU CloPeMa colour image.

    The garment is the darkest class of a three-class Otsu threshold of the grey image
    (dark garments on the lighter floor; two-class Otsu takes in the shadowed edge,
    GrabCut the spot-lit floor). The CTU garments lie inside the view, so where that
    class reaches the image border (a grey polo joined to the dark vignetted corners),
    GrabCut (:func:`~garment_perception.imaging.segmentation.segment_image`) is used.
    """
    import cv2
    from skimage.filters import threshold_multiotsu

    from garment_perception.imaging.masks import binary_mask
    from garment_perception.imaging.segmentation import garment_outline, segment_image

    photo = read_image(path)
    grey = cv2.cvtColor(photo, cv2.COLOR_RGB2GRAY)
    dark = binary_mask(grey, polarity="dark",
                       threshold=float(threshold_multiotsu(grey, classes=3)[0]))
    outline, cut = garment_outline(dark)
    if cut:
        outline, _ = garment_outline(segment_image(photo))
    return outline.simplify(0.5)


def outline_mask(contour: Contour, *, margin: int = 20) -> tuple[np.ndarray, Contour]:
    """Fill an outline into a mask just large enough, and the outline moved to match it."""
    import cv2

    pts = contour.points - contour.points.min(axis=0) + margin
    mask = np.zeros(tuple(int(v) + margin for v in pts.max(axis=0)[::-1]), np.uint8)
    cv2.fillPoly(mask, [np.round(pts).astype(np.int32)], 1)
    return mask.astype(bool), Contour(pts)


def draw_fold_sheet(garments: list[dict], *, seed: int = 1000, per_type: int = 2,
                    size: int = 300) -> np.ndarray:
    """Picture the protocol: for each type, a few folds and what was found (the report's fig. 17).

    Returns an RGB array: one row per type; each cell is the folded outline drawn as a
    mask with the detection (:func:`~garment_perception.draw.draw_fold`) and the prototype
    with the axis found on it.
    """
    import cv2

    from garment_perception.draw import draw_fold

    rows = []
    for i, g in enumerate(x for x in garments if x["role"] == "prototype"):
        ps = PrototypeSet((g["type"],), (g["contour"],), (g["file"],))
        cells = []
        for trial in fold_trials(g["contour"], per_type, seed=seed + i):
            mask, outline = outline_mask(trial["outline"])
            found = detect_fold(outline, ps)
            cell = draw_fold(mask, found, prototype=g["contour"], panel=mask.shape[0])
            cells.append(cv2.resize(cell, (2 * size, size), interpolation=cv2.INTER_AREA))
        rows.append(np.hstack(cells))
    return np.vstack(rows)

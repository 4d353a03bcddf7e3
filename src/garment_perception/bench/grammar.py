"""The grammar on real photos, on the CTU CloPeMa examples, and its top-down predictions.

- :func:`run_grammar_benchmark`: photo to type on a labelled folder (the whole chain,
  segmentation included), five types and the report's two-kind setting (trousers against
  tops), beside the IDSC classifier on the same outlines.
- :func:`run_grammar_ctu`: landmark errors against the annotated polygon nodes.
- :func:`run_topdown`: fold one leg or sleeve of flat outlines virtually and measure how
  far the predicted hidden corners fall from the true ones.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

from garment_perception.bench.recognition import dataset_contours
from garment_perception.errors import GarmentPerceptionError
from garment_perception.geometry import Contour, Line
from garment_perception.geometry.folding import fold_polygon
from garment_perception.grammar.parse import (
    GarmentParse,
    ParseParameters,
    parse,
    unknown_threshold,
)
from garment_perception.grammar.rules import Grammar

__all__ = ["BINARY_TYPES", "run_grammar_benchmark", "run_grammar_ctu", "run_topdown",
           "ctu_landmark_name"]

#: The report's two-kind setting: trousers against tops (T-shirts and long sleeves).
BINARY_TYPES = ("trousers", "tshirt", "longsleeve")


def _binary_right(result: GarmentParse, label: str) -> bool:
    return result.known and (result.type == "trousers") == (label == "trousers")


def run_grammar_benchmark(folder, grammar: Grammar, *, split: str | None = "validation",
                          label_column: str = "type", masks=None, jobs: int = 1,
                          params: ParseParameters | None = None, idsc: bool = True,
                          quiet: bool = False) -> dict:
    """Parse every labelled image of a folder and score the types.

    Parameters
    ----------
    folder : str or path-like
        Images with a ``manifest.csv``.
    grammar : Grammar
    split, label_column, masks, jobs
        As in :func:`~garment_perception.bench.recognition.dataset_contours`.
    params : ParseParameters, optional
    idsc : bool
        Also classify the same outlines with the shipped ``flat`` IDSC prototypes.

    Returns
    -------
    dict
        ``accuracy`` (five types; "unknown" and failures count wrong),
        ``trousers_vs_tops_accuracy`` (images labelled trousers, tshirt or longsleeve,
        parsed with those types only and no "unknown" threshold, the report's two-kind
        setting: right when trousers are called trousers and tops a top; an image with
        no parse at all counts wrong), ``trousers_vs_tops_accuracy_unknown_counted``
        (the same with answers above the threshold counted wrong), ``per_class_recall``,
        ``confusion`` (true -> answer -> count), ``n_images``, ``ms_per_image`` (parsing,
        segmentation apart), ``complete_share``, ``failures``, and with ``idsc`` the
        classifier's ``idsc_accuracy`` and ``idsc_trousers_vs_tops_accuracy``.
    """
    params = params or ParseParameters()
    data = dataset_contours(folder, split=split, label_column=label_column, masks=masks,
                            jobs=jobs, quiet=quiet)
    labels = data["labels"]
    types = {t.name for t in grammar.types}
    # the report's two-kind setting: only trousers and tops exist, so the cheaper of the
    # two always answers (no "unknown" threshold); with the threshold counted apart
    forced = replace(params, max_cost=float("inf"))
    limit = unknown_threshold(grammar, params)
    confusion: dict = {}
    right = binary_right = binary_strict = binary_n = complete = 0
    seconds = []
    for contour, label in zip(data["contours"], labels, strict=True):
        row = confusion.setdefault(label, Counter())
        if contour is None:
            row["failed"] += 1
            binary_n += label in BINARY_TYPES
            continue
        t0 = time.perf_counter()
        result = parse(contour, grammar, params=params)
        seconds.append(time.perf_counter() - t0)
        row[result.type] += 1
        right += result.type == label
        complete += result.complete
        if label in BINARY_TYPES:
            binary_n += 1
            two = parse(contour, grammar, types=BINARY_TYPES, params=forced)
            right_kind = _binary_right(two, label)
            binary_right += right_kind
            binary_strict += right_kind and two.fit <= limit
    n = len(labels)
    out = {
        "accuracy": right / n if n else 0.0,
        "trousers_vs_tops_accuracy": binary_right / binary_n if binary_n else 0.0,
        "trousers_vs_tops_accuracy_unknown_counted": binary_strict / binary_n if binary_n
        else 0.0,
        "n_binary": binary_n,
        "per_class_recall": {c: confusion[c].get(c, 0) / sum(confusion[c].values())
                             for c in sorted(confusion)},
        "confusion": {c: dict(confusion[c]) for c in sorted(confusion)},
        "n_images": n,
        "ms_per_image": 1000 * float(np.mean(seconds)) if seconds else 0.0,
        "complete_share": complete / max(len(seconds), 1),
        "types_without_rules": sorted(set(labels) - types),
        "failures": data["failures"],
        "ranges": params.ranges,
        "orientation": params.orientation,
    }
    if idsc:
        out.update(_idsc_scores(data["contours"], labels))
    return out


def _idsc_scores(contours, labels) -> dict:
    from garment_perception.recognition.classify import classify
    from garment_perception.recognition.prototypes import default_prototypes

    protos = default_prototypes("flat")
    right = binary_right = binary_n = 0
    for contour, label in zip(contours, labels, strict=True):
        answer = classify(contour, protos).label if contour is not None else None
        right += answer == label
        if label in BINARY_TYPES:
            binary_n += 1
            top = answer in ("tshirt", "longsleeve")
            binary_right += (answer == "trousers") if label == "trousers" else top
    return {"idsc_accuracy": right / len(labels) if labels else 0.0,
            "idsc_trousers_vs_tops_accuracy": binary_right / binary_n if binary_n else 0.0}


def ctu_landmark_name(name: str) -> str:
    """Return a CTU landmark name in our spelling (the files write "rigth", "sleave")."""
    return name.replace("rigth", "right").replace("sleave", "sleeve")


def run_grammar_ctu(folder, grammar: Grammar, *, out_dir=None) -> dict:
    """Landmark errors on the CTU CloPeMa examples; hidden parts of the folded pants.

    Each garment is parsed twice, ``orientation="any"`` (the garments lie at any angle):
    from its segmented photo (:func:`~garment_perception.bench.folding.ctu_outline`),
    and from the annotated polygon itself (segmentation taken out). Each landmark the
    parse names is compared with the annotated node of the same name.

    Parameters
    ----------
    folder : str or path-like
        The ``ctu-examples`` folder (or its ``example`` subfolder).
    grammar : Grammar
    out_dir : path-like, optional
        Write a picture of each parse here.

    Returns
    -------
    dict
        Per annotation file: ``type`` annotated and parsed, ``landmark_error_px`` per name,
        their ``mean``, the hidden parts predicted; JSON-ready.
    """
    from garment_perception.bench.folding import ctu_outline
    from garment_perception.datasets.ctu import read_ctu_annotation
    from garment_perception.draw import draw_parse, save_image
    from garment_perception.imaging import read_image

    root = Path(folder)
    root = root / "example" if (root / "example").is_dir() else root
    params = ParseParameters(orientation="any")
    out = {}
    for path in sorted(root.glob("*.yaml")):
        note = read_ctu_annotation(path)
        truth = {ctu_landmark_name(k): v for k, v in note.landmarks().items()}
        entry = {"annotated_type": note.type, "shape": note.shape}
        for source in ("photo", "polygon"):
            outline = ctu_outline(root / note.rgb) if source == "photo" else \
                Contour(note.polygon)
            result = parse(outline, grammar, params=params)
            errors = {name: float(np.hypot(*(np.asarray(p) - truth[name])))
                      for name, p in result.landmarks.items() if name in truth}
            entry[source] = {
                "type": result.type, "complete": result.complete,
                "cost": result.cost if np.isfinite(result.cost) else None,
                "landmark_error_px": {k: round(v, 1) for k, v in errors.items()},
                "mean_error_px": float(np.mean(list(errors.values()))) if errors else None,
                "landmarks_named": len(errors), "landmarks_annotated": len(truth),
                "predicted_landmarks": list(result.predicted_landmarks),
                "hidden": [h.to_dict() for h in result.hidden],
            }
            if out_dir is not None and source == "photo":
                picture = draw_parse(read_image(root / note.rgb), result, truth=truth)
                save_image(Path(out_dir) / f"grammar-ctu-{path.stem}.jpg", picture)
        out[path.name] = entry
    return out


#: Limb roles of each type family that :func:`run_topdown` folds away.
LIMBS = {"Trousers": (("left_hem", "crotch"), ("right_hem", "crotch")),
         "Shirt": (("left_sleeve", "left_armpit"), ("right_sleeve", "right_armpit"))}


def run_topdown(contours, labels, grammar: Grammar, *, depth: float = 0.5,
                params: ParseParameters | None = None) -> dict:
    """Fold one leg or sleeve of each completely parsed outline; score the prediction.

    For every outline whose parse is complete and of its labelled type, and for each of
    its two limbs (legs, sleeves), the limb's end is folded back onto the garment along
    the line across the limb ``depth`` of the way from its Lambda (crotch, armpit) to its
    Pi (hem, sleeve end), with :func:`~garment_perception.geometry.folding.fold_polygon`.
    The folded outline is parsed again; where the limb's role is then predicted
    top-down, the error is the mean distance of the predicted corners from the limb's
    true corners, over ``sqrt(area)`` of the flat outline.

    Returns
    -------
    dict
        ``n_outlines`` (complete and right), ``n_folds``, ``hidden_predicted`` (share of
        folds whose limb came back as a predicted hidden part), ``type_kept`` (share
        still parsed as the same type), ``error_median``, ``error_mean``, ``error_p90``
        (normalised), ``within_0_1`` (share under 0.1), ``records``.
    """
    params = params or ParseParameters()
    records = []
    n_outlines = 0
    for contour, label in zip(contours, labels, strict=True):
        if contour is None:
            continue
        try:
            flat = parse(contour, grammar, params=params)
        except GarmentPerceptionError:
            continue
        if not (flat.complete and flat.type == label):
            continue
        n_outlines += 1
        symbol = grammar.type(label).symbol
        size = float(np.sqrt(abs(contour.area)))
        for limb, joint in LIMBS.get(symbol, ()):
            end = flat.roles[limb]
            apex = flat.roles[joint].centre
            axis = end.centre - apex
            if np.hypot(*axis) < 1e-6:
                continue
            at = apex + depth * axis
            theta = float(np.arctan2(axis[1], axis[0]) % np.pi)
            line = Line(theta, float(at[0] * np.cos(theta) + at[1] * np.sin(theta)))
            side = "positive" if line.signed_distance(end.centre[None])[0] > 0 else "negative"
            record = {"label": label, "limb": limb}
            try:
                folded = fold_polygon(contour, line, flap=side)
                again = parse(folded.outline, grammar, params=params)
            except GarmentPerceptionError as exc:
                record["error"] = str(exc)
                records.append(record)
                continue
            record["type"] = again.type
            hidden = {h.role: h for h in again.hidden}
            if limb in hidden:
                guess = hidden[limb].points
                true = {"left": end.corners[np.argmin(end.corners[:, 0])],
                        "right": end.corners[np.argmax(end.corners[:, 0])]}
                pts = [np.hypot(*(guess[f"{limb}.{k}"] - true[k])) for k in ("left", "right")]
                record["normalised_error"] = float(np.mean(pts)) / size
                record["uncertainty"] = hidden[limb].uncertainty / size
            records.append(record)
    errors = np.array([r["normalised_error"] for r in records if "normalised_error" in r])
    n = len(records)
    return {
        "n_outlines": n_outlines,
        "n_folds": n,
        "hidden_predicted": len(errors) / n if n else 0.0,
        "type_kept": float(np.mean([r.get("type") == r["label"] for r in records])) if n
        else 0.0,
        "error_median": float(np.median(errors)) if len(errors) else None,
        "error_mean": float(errors.mean()) if len(errors) else None,
        "error_p90": float(np.quantile(errors, 0.9)) if len(errors) else None,
        "within_0_1": float((errors < 0.1).mean()) if len(errors) else None,
        "depth": depth,
        "records": records,
    }

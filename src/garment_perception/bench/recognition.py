"""Garment recognition on a labelled image folder: prototypes from one split, accuracy on another.

The whole chain is measured, photo to type: segmentation (GrabCut, or a mask given),
tracing, description and matching against the prototypes.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

from garment_perception.bench._parallel import parallel_map
from garment_perception.datasets import load_dataset
from garment_perception.errors import DatasetError, GarmentPerceptionError
from garment_perception.geometry import Contour
from garment_perception.imaging import read_image, trace_contour
from garment_perception.imaging.segmentation import segment_image
from garment_perception.recognition.classify import classify
from garment_perception.recognition.prototypes import (
    PrototypeSet,
    cost_matrix,
    select_prototypes,
)

__all__ = ["dataset_contours", "build_prototype_set", "run_recognition", "THRESHOLD_QUANTILE"]

#: Best costs of the training outlines below this quantile count as known garments.
THRESHOLD_QUANTILE = 0.99


def _outline_of(task):
    path, mask_path = task
    t0 = time.perf_counter()
    try:
        if mask_path is not None:
            mask = read_image(mask_path)
            mask = (mask if mask.ndim == 2 else mask[:, :, 0]) > 0
        else:
            mask = segment_image(read_image(path))
        return trace_contour(mask).points, None, time.perf_counter() - t0
    except GarmentPerceptionError as exc:
        return None, str(exc), time.perf_counter() - t0


def dataset_contours(folder, *, split: str | None = None, label_column: str = "type",
                     masks=None, jobs: int = 1, limit_per_class: int | None = None,
                     seed: int = 0, quiet: bool = False) -> dict:
    """Segment and trace the garments of a labelled image folder.

    Parameters
    ----------
    folder : str or path-like
        Images with a ``manifest.csv``.
    split : str, optional
        Rows of the manifest's ``split`` column to use.
    label_column : str
        The label column; rows with an empty label are skipped.
    masks : str or path-like, optional
        A folder of masks with the same relative file names (``.png``) and, optionally,
        a ``review.csv`` (``file,ok``) listing the masks a person checked; only masks
        marked ``ok = 1`` are used. Without it, images are segmented by
        :func:`~garment_perception.imaging.segmentation.segment_image` (GrabCut for
        photos, a threshold for silhouettes).
    jobs : int
        Worker processes.
    limit_per_class : int, optional
        Use at most this many files per label, drawn with ``seed``.
    seed : int
        Seeds the draw.
    quiet : bool
        Hide the progress bar.

    Returns
    -------
    dict
        ``files``, ``labels``, ``contours`` (Contour, or None where it failed),
        ``seconds`` (per file) and ``failures`` (``{"file", "error"}``).
    """
    data = load_dataset(folder, label_column=label_column, split=split, skip_unlabelled=True)
    order = np.arange(len(data))
    if limit_per_class is not None:
        rng = np.random.default_rng(seed)
        keep = []
        for label in sorted(set(data.labels)):
            idx = [i for i in order if data.labels[i] == label]
            keep += sorted(rng.permutation(idx)[:limit_per_class].tolist())
        order = np.array(sorted(keep), dtype=int)
    files = [data.files[i] for i in order]
    labels = [data.labels[i] for i in order]
    mask_paths = [None] * len(files)
    if masks is not None:
        masks = Path(masks)
        reviewed = _reviewed(masks)
        mask_paths = [masks / Path(f).with_suffix(".png") for f in files]
        keep = [i for i, f in enumerate(files)
                if mask_paths[i].is_file() and (reviewed is None or reviewed.get(f, False))]
        files, labels = [files[i] for i in keep], [labels[i] for i in keep]
        mask_paths = [str(mask_paths[i]) for i in keep]
        if not files:
            raise DatasetError(f"{masks}: no usable mask for the files of {data.root}")
    tasks = [(str(data.root / f), m) for f, m in zip(files, mask_paths, strict=True)]
    out = parallel_map(_outline_of, tasks, jobs=jobs, label="segment", quiet=quiet)
    return {
        "files": files, "labels": labels,
        "contours": [None if pts is None else Contour(pts) for pts, _, _ in out],
        "seconds": [t for _, _, t in out],
        "failures": [{"file": f, "error": err} for f, (_, err, _) in zip(files, out, strict=True)
                     if err is not None],
    }


def _reviewed(masks: Path):
    review = masks / "review.csv"
    if not review.is_file():
        return None
    with review.open(newline="", encoding="utf-8") as fh:
        return {row["file"]: row.get("ok", "").strip() == "1" for row in csv.DictReader(fh)}


def build_prototype_set(folder, *, split: str | None = "train", label_column: str = "type",
                        per_class="auto", k_max: int = 6, max_per_class: int = 100,
                        method: str = "idsc", n_points: int = 100, seed: int = 0,
                        jobs: int = 1, masks=None, random: bool = False,
                        quiet: bool = False) -> PrototypeSet:
    """Choose prototypes per type from a labelled folder (k-medoids + silhouette).

    Parameters
    ----------
    folder : str or path-like
        Labelled images (``manifest.csv``) or masks.
    split, label_column, masks, jobs, seed, quiet
        As :func:`dataset_contours`.
    per_class : int or "auto"
        Prototypes per type; ``"auto"`` chooses K by the silhouette width.
    k_max : int
        Largest K tried.
    max_per_class : int
        Outlines per type clustered (drawn with ``seed``): the cost matrix grows with
        its square.
    method : {"idsc", "sc"}
        Matching method of the costs and of the set.
    n_points : int
        Sample points per outline.
    random : bool
        Draw ``per_class`` prototypes per type at random (with ``seed``) instead of
        clustering: the baseline k-medoids is measured against (no "unknown"
        threshold is learnt).

    Returns
    -------
    PrototypeSet
        With ``threshold`` the :data:`THRESHOLD_QUANTILE` quantile of the best costs of
        the clustered outlines that were not chosen, and ``info`` recording K, the
        silhouette widths and the data.
    """
    if random:
        if per_class == "auto":
            raise ValueError("random prototypes need a number per type, not 'auto'")
        max_per_class = per_class  # the draw is the segmentation's own random sample
    found = dataset_contours(folder, split=split, label_column=label_column, masks=masks,
                             jobs=jobs, limit_per_class=max_per_class, seed=seed, quiet=quiet)
    labels, contours, sources, per_type = [], [], [], {}
    rest = []
    for label in sorted(set(found["labels"])):
        idx = [i for i, lab in enumerate(found["labels"])
               if lab == label and found["contours"][i] is not None]
        if not idx:
            continue
        if random:
            chosen = {"medoids": list(range(len(idx))), "k": len(idx), "silhouette": {}}
        else:
            costs = cost_matrix([found["contours"][i] for i in idx], method=method,
                                n_points=n_points)
            chosen = select_prototypes(costs, k=per_class, k_max=k_max, seed=seed)
        medoids = [idx[m] for m in chosen["medoids"]]
        labels += [label] * len(medoids)
        contours += [found["contours"][i] for i in medoids]
        sources += [found["files"][i] for i in medoids]
        rest += [i for i in idx if i not in medoids]
        per_type[label] = {"k": chosen["k"], "silhouette": chosen["silhouette"],
                           "n_clustered": len(idx)}
    if not labels:
        raise DatasetError(f"{folder}: no outline could be traced")
    protos = PrototypeSet(tuple(labels), tuple(contours), tuple(sources), method, n_points)
    best = [float(protos.matcher.costs(found["contours"][i]).min()) for i in rest]
    threshold = float(np.quantile(best, THRESHOLD_QUANTILE)) if best else float("inf")
    info = {"data": str(folder), "split": split, "label_column": label_column,
            "per_class": per_class, "max_per_class": max_per_class, "seed": seed,
            "selection": "random" if random else "k-medoids",
            "types": per_type, "threshold_quantile": THRESHOLD_QUANTILE,
            "failures": len(found["failures"])}
    return PrototypeSet(protos.labels, protos.contours, protos.sources, method, n_points,
                        threshold, info)


def _classify_one(task):
    points, protos = task
    t0 = time.perf_counter()
    r = classify(Contour(points), protos)
    return r.label, r.best_type, r.cost, time.perf_counter() - t0


def run_recognition(folder, prototypes: PrototypeSet, *, split: str | None = "validation",
                    label_column: str = "type", method: str | None = None, masks=None,
                    jobs: int = 1, quiet: bool = False) -> dict:
    """Classify every labelled image of a folder and score the types.

    Parameters
    ----------
    folder : str or path-like
        Labelled images (``manifest.csv``).
    prototypes : PrototypeSet
        The prototypes; matched with ``method`` (default: the set's own).
    split, label_column, masks, jobs, quiet
        As :func:`dataset_contours`.
    method : {"idsc", "sc", "opencv-sc"}, optional
        Matching method.

    Returns
    -------
    dict
        ``accuracy`` (an "unknown" answer counts as wrong), ``accuracy_forced`` (best
        type whatever the threshold), ``per_class_recall``, ``confusion`` (``labels``,
        ``matrix``: rows true, columns predicted, "unknown" last), ``n_images``,
        ``ms_per_image`` (segmentation + classification, one core), ``ms_segment``,
        ``ms_classify``, ``method``, ``n_unknown``, ``failures`` and per-image
        ``predictions``.
    """
    t_start = time.perf_counter()
    if method is not None and method != prototypes.method:
        prototypes = prototypes.with_method(method)
    found = dataset_contours(folder, split=split, label_column=label_column, masks=masks,
                             jobs=jobs, quiet=quiet)
    ok = [i for i, c in enumerate(found["contours"]) if c is not None]
    prototypes.matcher  # describe once here, not in every worker task  # noqa: B018
    out = parallel_map(_classify_one, [(found["contours"][i].points, prototypes) for i in ok],
                       jobs=jobs, label="classify", quiet=quiet)
    truth = [found["labels"][i] for i in ok]
    predicted = [o[0] for o in out]
    forced = [o[1] for o in out]
    types = sorted(set(truth) | set(prototypes.labels))
    axis = types + ["unknown"]
    confusion = np.zeros((len(types), len(axis)), dtype=int)
    for t, p in zip(truth, predicted, strict=True):
        confusion[types.index(t), axis.index(p)] += 1
    n = len(ok)
    recall = {t: float(confusion[k, k] / confusion[k].sum()) if confusion[k].sum() else None
              for k, t in enumerate(types)}
    seg = [found["seconds"][i] for i in ok]
    cls = [o[3] for o in out]
    return {
        "data": str(folder), "split": split, "method": prototypes.method,
        "masks_given": masks is not None, "n_images": n,
        "accuracy": float(np.mean([t == p for t, p in zip(truth, predicted, strict=True)]))
        if n else 0.0,
        "accuracy_forced": float(np.mean([t == p for t, p in zip(truth, forced, strict=True)]))
        if n else 0.0,
        "per_class_recall": recall,
        "confusion": {"labels": axis, "matrix": confusion.tolist()},
        "n_unknown": int(sum(p == "unknown" for p in predicted)),
        "ms_per_image": 1e3 * float(np.mean(np.add(seg, cls))) if n else 0.0,
        "ms_segment": 1e3 * float(np.mean(seg)) if n else 0.0,
        "ms_classify": 1e3 * float(np.mean(cls)) if n else 0.0,
        "n_prototypes": len(prototypes), "seconds": time.perf_counter() - t_start,
        "failures": found["failures"],
        "predictions": [{"file": found["files"][i], "label": t, "predicted": p, "cost": o[2]}
                        for i, t, p, o in zip(ok, truth, predicted, out, strict=True)],
    }

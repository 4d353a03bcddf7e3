"""Hanging garments after lowest-point regrasps (simulated): recognition and the strategy.

Reads datasets written by ``garment simulate dataset --kind lowest-point``. Recognition is
measured leave-one-out: each final (spread) silhouette is classified against the final
silhouettes of all the other sequences. The strategy is fed what a camera sees after
each single-gripper step (the step's depth image and intrinsics) and its decisions are
compared with the simulator's own (which measured the hanging length on the mesh).
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from garment_perception.errors import DatasetError, GarmentPerceptionError
from garment_perception.imaging import read_image, trace_contour
from garment_perception.recognition.classify import classify
from garment_perception.recognition.lowest_point import LowestPointStrategy, find_lowest_point
from garment_perception.recognition.prototypes import PrototypeSet

__all__ = ["hanging_samples", "run_hanging_benchmark"]


def hanging_samples(folders) -> list[dict]:
    """List the lowest-point samples of one or more simulated datasets.

    Returns
    -------
    list of dict
        ``folder`` (Path), ``garment`` and ``meta`` per sample, in folder order.
    """
    out = []
    for folder in folders:
        root = Path(folder)
        metas = sorted(root.glob("*/meta.json"))
        if not metas:
            raise DatasetError(f"{root}: no simulated samples (*/meta.json)")
        for m in metas:
            meta = json.loads(m.read_text(encoding="utf-8"))
            if meta.get("scenario") == "lowest-point":
                out.append({"folder": m.parent, "garment": meta["garment"], "meta": meta})
    if not out:
        raise DatasetError("no lowest-point samples in the folders given")
    return out


def _strategy_run(sample: dict, min_gain: float) -> dict:
    meta = sample["meta"]
    steps = [s for s in meta["steps"] if s["action"] != "spread"]
    strategy = LowestPointStrategy(min_gain=min_gain, max_regrasps=len(steps))
    decisions, measured, truth, errors = [], [], [], []
    for k, step in enumerate(steps):
        depth_file = sample["folder"] / "steps" / f"{k}_depth_mm.png"
        camera = step.get("camera", meta["camera"])
        depth = cv2.imread(str(depth_file), cv2.IMREAD_UNCHANGED)
        if depth is None:
            raise DatasetError(f"{depth_file}: missing")
        world_up = np.asarray(camera["camera_from_world"])[:3, :3] @ [0.0, 0.0, 1.0]
        lp = find_lowest_point(depth=depth, K=camera["K"], up=world_up,
                               gripper=_gripper_in_camera(step, camera))
        decisions.append(strategy.update(lp).kind)
        measured.append(round(lp.length, 4))
        truth.append(round(step["length"], 4))
        vertices = sample["folder"] / "steps" / f"{k}_vertices.npz"
        if vertices.is_file():  # where the true lowest point is, in the camera frame
            T = np.asarray(camera["camera_from_world"])
            v = np.load(vertices)["vertices"] @ T[:3, :3].T + T[:3, 3]
            lowest = v[np.argmax(v @ -world_up)]
            errors.append(round(float(np.linalg.norm(lowest - lp.point)), 4))
        if decisions[-1] == "spread":  # the robot stops regrasping here
            break
    simulator = ["regrasp-lowest"] * (len(steps) - 1) + ["spread"]
    return {"sample": sample["folder"].name, "garment": sample["garment"],
            "decisions": decisions, "simulator": simulator,
            "agrees": decisions == simulator, "length_measured": measured,
            "length_true": truth, "lowest_point_error_m": errors}


def _gripper_in_camera(step: dict, camera: dict):
    if "gripper_point" not in step:
        return None  # older datasets: the garment's top stands for the gripper
    T = np.asarray(camera["camera_from_world"])
    return T[:3, :3] @ np.asarray(step["gripper_point"]) + T[:3, 3]


def run_hanging_benchmark(folders, *, method: str = "idsc", n_points: int = 100,
                          min_gain: float = 0.01) -> dict:
    """Measure recognition of hanging garments and the lowest-point strategy.

    Parameters
    ----------
    folders : sequence of path-like
        Datasets of ``garment simulate dataset --kind lowest-point``.
    method : {"idsc", "sc", "opencv-sc"}
        Matching method.
    n_points : int
        Sample points per outline.
    min_gain : float
        The strategy's convergence gain, metres (the simulator's is 0.01).

    Returns
    -------
    dict
        ``accuracy``, ``per_class_recall``, ``confusion`` (leave-one-out over the final
        silhouettes), ``strategy`` (per sample: decisions, the simulator's, measured and
        true lengths, lowest-point errors; or why it was skipped), ``strategy_agreement``
        (None when every sample was skipped) and ``n_samples``.
    """
    samples = hanging_samples(folders)
    contours = [trace_contour(read_image(s["folder"] / "mask.png") > 0) for s in samples]
    labels = [s["garment"] for s in samples]
    predictions = []
    for i in range(len(samples)):
        others = [j for j in range(len(samples)) if j != i]
        protos = PrototypeSet(tuple(labels[j] for j in others),
                              tuple(contours[j] for j in others),
                              tuple(samples[j]["folder"].name for j in others),
                              method=method, n_points=n_points)
        predictions.append(classify(contours[i], protos).best_type)
    types = sorted(set(labels))
    confusion = np.zeros((len(types), len(types)), dtype=int)
    for t, p in zip(labels, predictions, strict=True):
        confusion[types.index(t), types.index(p)] += 1
    runs = []
    for s in samples:
        if any("camera" not in st for st in s["meta"]["steps"] if st["action"] != "spread"):
            # written before each step had its own camera: the final camera cuts off a
            # garment that hangs longer than when spread, so the steps are not usable
            runs.append({"sample": s["folder"].name, "garment": s["garment"],
                         "skipped": "steps framed by the final camera (an older dataset)"})
            continue
        try:
            runs.append(_strategy_run(s, min_gain))
        except GarmentPerceptionError as exc:
            runs.append({"sample": s["folder"].name, "garment": s["garment"],
                         "error": str(exc), "agrees": False})
    return {
        "n_samples": len(samples), "method": method,
        "accuracy": float(np.mean([t == p for t, p in zip(labels, predictions, strict=True)])),
        "per_class_recall": {t: float(confusion[k, k] / confusion[k].sum())
                             for k, t in enumerate(types)},
        "confusion": {"labels": types, "matrix": confusion.tolist()},
        "predictions": [{"sample": s["folder"].name, "label": t, "predicted": p}
                        for s, t, p in zip(samples, labels, predictions, strict=True)],
        "strategy_agreement": float(np.mean([r["agrees"] for r in runs if "skipped" not in r]))
        if any("skipped" not in r for r in runs) else None,
        "strategy": runs,
    }

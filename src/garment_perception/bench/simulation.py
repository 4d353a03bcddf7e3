"""Summarise a simulated dataset: cost per sample, rejects, strain, layers; montages.

Reads what :func:`garment_perception.sim.dataset.generate_dataset` wrote (the manifest,
``summary.json`` and each sample's ``meta.json`` and ``gt.npz``); needs no engine.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import cv2
import numpy as np

from garment_perception.errors import DatasetError

__all__ = ["summarise_dataset", "montage", "lowest_point_table"]


def _rows(folder: Path) -> list[dict]:
    manifest = folder / "manifest.csv"
    if not manifest.is_file():
        raise DatasetError(f"no manifest.csv in {folder} (write one with garment simulate "
                           "dataset)")
    with manifest.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _stats(values) -> dict:
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        return {}
    return {"mean": round(float(v.mean()), 4), "median": round(float(np.median(v)), 4),
            "max": round(float(v.max()), 4), "min": round(float(v.min()), 4)}


def summarise_dataset(folder) -> dict:
    """Cost, rejects, strain and layer statistics of a simulated dataset folder.

    Parameters
    ----------
    folder : str or path-like
        Holds ``manifest.csv`` and ``summary.json``.

    Returns
    -------
    dict
        JSON-ready: ``n``, ``wall_s`` (whole run), ``rejects``, per-sample seconds
        (``build_s``: engine model build and kernel load, ``simulate_s``, ``render_s``),
        strain (all edges, and away from the grippers), layer counts seen, landmarks
        visible, and counts per scenario and label.
    """
    root = Path(folder)
    rows = _rows(root)
    summary = json.loads((root / "summary.json").read_text()) if (
        root / "summary.json").is_file() else {}
    metas = [json.loads((root / Path(r["file"]).parent / "meta.json").read_text())
             for r in rows]
    layers, visible, total = [], 0, 0
    for r in rows:
        gt = np.load(root / Path(r["file"]).parent / "gt.npz")
        seen = gt["layers"][gt["triangle"] >= 0]
        layers.append(int(np.percentile(seen, 99)) if seen.size else 0)
    for m in metas:
        for item in m["landmarks"].values():
            visible += bool(item["visible"])
            total += 1
    timing = {key: _stats([m["timings"].get(key, 0.0) for m in metas])
              for key in ("build", "simulate")}
    return {
        "folder": str(root), "n": len(rows), "wall_s": summary.get("seconds"),
        "jobs": summary.get("jobs"), "rejects": summary.get("rejects"),
        "kernel_load_s_per_process": summary.get("warmup_s"),
        "failures": len(summary.get("failures", [])),
        "scenarios": _count(r["scenario"] for r in rows),
        "labels": _count(r["label"] for r in rows),
        "build_s": timing["build"], "simulate_s": timing["simulate"],
        "render_s": _stats([float(r["render_s"]) for r in rows]),
        "max_edge_strain": _stats([float(r["max_edge_strain"]) for r in rows]),
        "grip_free_strain": _stats([float(r["grip_free_strain"]) for r in rows]),
        "layers_p99": _count(layers),
        "landmarks_visible": f"{visible}/{total}",
    }


def _count(values) -> dict:
    out: dict = {}
    for v in values:
        out[str(v)] = out.get(str(v), 0) + 1
    return dict(sorted(out.items()))


def lowest_point_table(folder) -> list[dict]:
    """Hanging length after each step of every lowest-point sample (for convergence).

    Returns
    -------
    list of dict
        ``{"sample", "garment", "lengths": [m, ...], "actions": [...]}`` per sample.
    """
    root = Path(folder)
    out = []
    for r in _rows(root):
        meta = json.loads((root / Path(r["file"]).parent / "meta.json").read_text())
        out.append({"sample": Path(r["file"]).parent.name, "garment": meta["garment"],
                    "lengths": [round(s["length"], 3) for s in meta["steps"]],
                    "actions": [s["action"] for s in meta["steps"]]})
    return out


def montage(folder, out, *, image: str = "viz.png", columns: int = 5, limit: int = 20,
            tile: int = 256) -> Path:
    """Tile one image of each sample (for example ``viz.png`` or ``mask.png``) into a PNG.

    Parameters
    ----------
    folder : str or path-like
        A simulated dataset folder.
    out : str or path-like
        The montage PNG to write.
    image : str
        File name inside each sample folder; ``depth_mm.png`` is colour-mapped.
    columns, limit, tile : int
        Grid width, number of samples, tile side in pixels.

    Returns
    -------
    Path
        ``out``.
    """
    root = Path(folder)
    rows = _rows(root)[:limit]
    if not rows:
        raise DatasetError(f"{root} has no samples")
    tiles = []
    for r in rows:
        sample = root / Path(r["file"]).parent
        img = cv2.imread(str(sample / image), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise DatasetError(f"cannot read {sample / image}")
        if img.dtype == np.uint16:
            img = _depth_colour(img)
        elif img.ndim == 2:
            img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
        mask = cv2.imread(str(sample / "mask.png"), cv2.IMREAD_GRAYSCALE)
        img = _crop_to(img, mask) if image != "viz.png" else img
        h, w = img.shape[:2]
        scale = tile / max(h, w)
        img = cv2.resize(img, (max(1, round(w * scale)), max(1, round(h * scale))),
                         interpolation=cv2.INTER_AREA)
        canvas = np.zeros((tile, tile, 3), np.uint8)
        y0, x0 = (tile - img.shape[0]) // 2, (tile - img.shape[1]) // 2
        canvas[y0:y0 + img.shape[0], x0:x0 + img.shape[1]] = img
        cv2.putText(canvas, f"{sample.name} {r['label']}", (4, 14), cv2.FONT_HERSHEY_SIMPLEX,
                    0.4, (255, 255, 255), 1)
        tiles.append(canvas)
    while len(tiles) % columns:
        tiles.append(np.zeros_like(tiles[0]))
    grid = np.vstack([np.hstack(tiles[i:i + columns]) for i in range(0, len(tiles), columns)])
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), grid)
    return out


def _depth_colour(depth_mm):
    valid = depth_mm > 0
    out = np.zeros(depth_mm.shape + (3,), np.uint8)
    if valid.any():
        d = depth_mm[valid].astype(np.float64)
        grey = (255 * (1 - (d - d.min()) / (np.ptp(d) + 1e-9))).astype(np.uint8)
        out[valid] = cv2.applyColorMap(grey[:, None], cv2.COLORMAP_TURBO)[:, 0]
    return out


def _crop_to(img, mask, margin=10):
    if mask is None or not mask.any():
        return img
    ys, xs = np.nonzero(mask)
    y0, y1 = max(0, ys.min() - margin), min(mask.shape[0], ys.max() + margin + 1)
    x0, x1 = max(0, xs.min() - margin), min(mask.shape[1], xs.max() + margin + 1)
    return img[y0:y1, x0:x1]

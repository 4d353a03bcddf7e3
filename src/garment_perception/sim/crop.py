"""Crop a written sample to its cloth, keeping every coordinate consistent (small fixtures)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from garment_perception.errors import DatasetError

__all__ = ["crop_sample"]

IMAGES = ("depth_mm.png", "depth_noisy_mm.png", "rgb.png", "mask.png")
PER_PIXEL = ("depth", "triangle", "uv", "front", "panel", "layers")


def _shift_pixels(node, dx, dy):
    """Shift every ``"pixel"``, ``"xy"``, ``"polyline"`` and ``"grasp_pixel"`` in place."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key in ("pixel", "xy", "grasp_pixel") and isinstance(value, list) and len(
                    value) == 2:
                node[key] = [value[0] - dx, value[1] - dy]
            elif key == "polyline":
                node[key] = [[x - dx, y - dy] for x, y in value]
            else:
                _shift_pixels(value, dx, dy)
    elif isinstance(node, list):
        for item in node:
            _shift_pixels(item, dx, dy)


def crop_sample(src, dst, *, margin: int = 8) -> tuple[int, int, int, int]:
    """Copy a sample folder, cropped to the cloth's bounding box plus a margin.

    Images and per-pixel ground truth are cropped; ``K``'s principal point, the image
    size and every pixel coordinate in ``meta.json`` and ``edge_graph.json`` are moved
    with the crop, so the cropped sample is a valid sample of a smaller camera.

    Parameters
    ----------
    src, dst : path-like
        A sample folder written by :func:`~garment_perception.sim.sample.write_sample`,
        and where the cropped copy goes.
    margin : int
        Pixels kept around the cloth.

    Returns
    -------
    tuple of int
        The crop ``(x0, y0, width, height)`` in the source image.
    """
    src, dst = Path(src), Path(dst)
    mask = cv2.imread(str(src / "mask.png"), cv2.IMREAD_GRAYSCALE)
    if mask is None or not mask.any():
        raise DatasetError(f"{src} has no mask.png with cloth in it")
    ys, xs = np.nonzero(mask)
    x0, y0 = max(0, int(xs.min()) - margin), max(0, int(ys.min()) - margin)
    x1 = min(mask.shape[1], int(xs.max()) + margin + 1)
    y1 = min(mask.shape[0], int(ys.max()) + margin + 1)
    dst.mkdir(parents=True, exist_ok=True)
    for name in IMAGES:
        img = cv2.imread(str(src / name), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(dst / name), img[y0:y1, x0:x1])
    gt = dict(np.load(src / "gt.npz"))
    for key in PER_PIXEL:
        gt[key] = gt[key][y0:y1, x0:x1]
    gt["K"] = gt["K"].copy()
    gt["K"][0, 2] -= x0
    gt["K"][1, 2] -= y0
    np.savez_compressed(dst / "gt.npz", **gt)
    meta = json.loads((src / "meta.json").read_text())
    _shift_pixels(meta, x0, y0)
    meta["camera"]["K"] = gt["K"].tolist()
    meta["camera"]["width"], meta["camera"]["height"] = x1 - x0, y1 - y0
    meta["crop"] = {"x0": x0, "y0": y0, "from": [mask.shape[1], mask.shape[0]]}
    (dst / "meta.json").write_text(json.dumps(meta, indent=1))
    if (src / "edge_graph.json").is_file():
        graph = json.loads((src / "edge_graph.json").read_text())
        _shift_pixels(graph, x0, y0)
        graph["image_size"] = [x1 - x0, y1 - y0]
        (dst / "edge_graph.json").write_text(json.dumps(graph, indent=1))
    return x0, y0, x1 - x0, y1 - y0

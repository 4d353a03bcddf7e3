"""Segmentation quality: masks for review (overlay sheets) and IoU against polygon masks."""

from __future__ import annotations

import csv
from pathlib import Path

import cv2
import numpy as np

from garment_perception.bench._parallel import parallel_map
from garment_perception.datasets import load_dataset
from garment_perception.draw import save_image
from garment_perception.errors import GarmentPerceptionError
from garment_perception.imaging import read_image
from garment_perception.imaging.segmentation import segment_image

__all__ = ["iou", "write_masks", "overlay_sheet", "polygon_mask_iou"]


def iou(a, b) -> float:
    """Intersection over union of two masks of the same shape (1.0 when both are empty).

    Examples
    --------
    >>> a = np.zeros((4, 4), bool); a[:2] = True
    >>> iou(a, np.ones((4, 4), bool))
    0.5
    """
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    if a.shape != b.shape:
        raise ValueError(f"masks differ in shape: {a.shape} and {b.shape}")
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 1.0


def _segment_file(task):
    src, dst = task
    try:
        mask = segment_image(read_image(src))
    except GarmentPerceptionError as exc:
        return str(exc)
    save_image(dst, mask.astype(np.uint8) * 255)
    return None


def write_masks(folder, out, *, split: str | None = None, label_column: str = "type",
                jobs: int = 1, per_sheet: int = 40, quiet: bool = False) -> dict:
    """Segment every labelled photo; write its mask, overlay sheets and a review list.

    Masks go to ``out`` under the photo's relative name with a ``.png`` suffix;
    ``review.csv`` (``file,label,ok``) lists every mask with ``ok = 1``: a person checks
    the numbered overlay sheets and sets ``ok = 0`` for the wrong ones, after which
    ``--masks-given out`` measures matching on correct masks only.

    Returns
    -------
    dict
        ``n_masks``, ``sheets`` (paths), ``review`` (path) and ``failures``.
    """
    data = load_dataset(folder, label_column=label_column, split=split, skip_unlabelled=True)
    out = Path(out)
    targets = [out / Path(f).with_suffix(".png") for f in data.files]
    errors = parallel_map(_segment_file, [(str(p), str(t)) for p, t in
                                          zip(data.paths, targets, strict=True)],
                          jobs=jobs, label="segment", quiet=quiet)
    done = [i for i, e in enumerate(errors) if e is None]
    review = out / "review.csv"
    with review.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["file", "label", "ok", "sheet_index"])
        for k, i in enumerate(done):
            w.writerow([data.files[i], data.labels[i], 1, k])
    sheets = []
    for start in range(0, len(done), per_sheet):
        chunk = done[start:start + per_sheet]
        pictures = [(read_image(data.paths[i]), read_image(targets[i]) > 0, str(start + k))
                    for k, i in enumerate(chunk)]
        sheets.append(save_image(out / f"sheet-{start // per_sheet:02d}.jpg",
                                 overlay_sheet(pictures)))
    return {"n_masks": len(done), "sheets": [str(s) for s in sheets], "review": str(review),
            "failures": [{"file": data.files[i], "error": e}
                         for i, e in enumerate(errors) if e is not None]}


def overlay_sheet(items, *, tile=(150, 200), columns: int = 8) -> np.ndarray:
    """Tile photos with their masks: outside darkened, outline green, a caption each.

    Parameters
    ----------
    items : sequence of (image, mask, caption)
        RGB uint8 photo, bool mask of the same size, and a short text.
    tile : (int, int)
        Width and height of each tile in pixels.
    columns : int
        Tiles per row.

    Returns
    -------
    ndarray, uint8
        RGB picture.
    """
    w, h = tile
    rows = max(1, -(-len(items) // columns))
    sheet = np.zeros((rows * h, columns * w, 3), np.uint8)
    for k, (image, mask, caption) in enumerate(items):
        img = image if image.ndim == 3 else np.repeat(image[:, :, None], 3, 2)
        img = img[:, :, :3].astype(np.uint8).copy()
        img[~mask] = (img[~mask] * 0.35).astype(np.uint8)
        found, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                    cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(img, found, -1, (0, 255, 0), max(2, img.shape[1] // 130))
        img = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
        cv2.putText(img, caption, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 0), 1,
                    cv2.LINE_AA)
        r, c = divmod(k, columns)
        sheet[r * h:(r + 1) * h, c * w:(c + 1) * w] = img
    return sheet


def polygon_mask_iou(folder, *, image_column: str = "rgb",
                     mask_column: str = "polygon_mask") -> dict:
    """Segment each photo of a folder and compare with its annotated polygon mask.

    Parameters
    ----------
    folder : str or path-like
        A folder whose ``manifest.csv`` names a photo and a mask per row (the CTU
        CloPeMa examples: ``rgb`` and ``polygon_mask``, files in ``example/`` or beside
        the manifest).
    image_column, mask_column : str
        The manifest's columns.

    Returns
    -------
    dict
        ``images`` (per file: ``iou``, ``seconds``), ``mean_iou``.
    """
    import time

    root = Path(folder)
    manifest = root / "manifest.csv"
    if not manifest.is_file():
        raise GarmentPerceptionError(f"{root}: no manifest.csv")
    with manifest.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    base = root / "example" if (root / "example").is_dir() else root
    out = []
    for row in rows:
        image, truth = read_image(base / row[image_column]), read_image(base / row[mask_column])
        t0 = time.perf_counter()
        found = segment_image(image)
        out.append({"file": row[image_column], "iou": round(iou(found, truth > 0), 4),
                    "seconds": round(time.perf_counter() - t0, 3)})
    return {"images": out, "mean_iou": float(np.mean([r["iou"] for r in out]))}

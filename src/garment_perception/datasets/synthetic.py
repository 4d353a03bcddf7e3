"""Garment-like silhouettes the project generates itself, with known classes.

Each class is a parametric outline whose parts swing about their joints (sleeve and leg
angles vary), then the whole is rotated, scaled and its vertices jittered. They serve the
demo and the tests; they are not a substitute for real data.
"""

from __future__ import annotations

import csv
from pathlib import Path

import cv2
import numpy as np

from garment_perception.datasets.manifest import Dataset

__all__ = ["SHAPE_CLASSES", "garment_outline", "hanging_towel_depth", "render_mask",
           "synthetic_shape", "write_synthetic_dataset"]

SHAPE_CLASSES = ("tshirt", "longsleeve", "trousers", "shorts", "skirt", "towel")


def garment_outline(kind: str, *, rng: np.random.Generator) -> np.ndarray:
    """Draw a random outline of one class, in a unit frame.

    Parameters
    ----------
    kind : str
        One of :data:`SHAPE_CLASSES`.
    rng : numpy.random.Generator
        Source of the articulation and proportions.

    Returns
    -------
    ndarray of shape (N, 2), float64
        Vertices ``(x, y)``, y down, about 2 units across.

    Examples
    --------
    >>> garment_outline("towel", rng=np.random.default_rng(0)).shape
    (4, 2)
    """
    u = rng.uniform
    if kind in ("tshirt", "longsleeve"):
        length = u(0.35, 0.5) if kind == "tshirt" else u(0.95, 1.2)
        return _top(angle=np.radians(u(10, 55)), sleeve=length, width=u(0.25, 0.32),
                    body=u(1.1, 1.4))
    if kind in ("trousers", "shorts"):
        length = u(1.3, 1.6) if kind == "trousers" else u(0.45, 0.65)
        return _bottoms(spread=np.radians(u(0, 22)), leg=length, width=u(0.42, 0.5))
    if kind == "skirt":
        hem = u(0.75, 1.0)
        return np.array([[-0.45, 0.0], [0.45, 0.0], [hem, 1.0], [-hem, 1.0]])
    if kind == "towel":
        h = u(1.3, 2.0)
        return np.array([[-0.5, 0.0], [0.5, 0.0], [0.5, h], [-0.5, h]])
    raise ValueError(f"kind must be one of {SHAPE_CLASSES}, got {kind!r}")


def _top(*, angle, sleeve, width, body):
    d = np.array([np.cos(angle), np.sin(angle)])  # right sleeve axis, pointing down-out
    across = np.array([-np.sin(angle), np.cos(angle)])  # across the sleeve, downwards
    shoulder = np.array([0.5, 0.05])
    top_tip = shoulder + sleeve * d
    low_tip = top_tip + width * across
    armpit = low_tip - (low_tip[0] - 0.5) / d[0] * d  # where the sleeve's lower edge meets
    right = np.array([shoulder, top_tip, low_tip, armpit, [0.5, body]])
    left = right[::-1] * [-1, 1]
    neck = np.array([[-0.18, 0.0], [0.0, 0.1], [0.18, 0.0]])
    return np.vstack([neck, right, left])


def _bottoms(*, spread, leg, width):
    d = np.array([np.sin(spread), np.cos(spread)])
    perp = np.array([-np.cos(spread), np.sin(spread)])
    hip = np.array([0.5, 0.25])
    right = np.array([[0.5, 0.0], hip, hip + leg * d, hip + leg * d + width * perp,
                      [0.0, 0.45]])
    left = right[:-1][::-1] * [-1, 1]
    return np.vstack([right, left])


def render_mask(outline, *, size: int = 160, margin: int = 8) -> np.ndarray:
    """Fill an outline into a square mask, scaled to fit.

    Parameters
    ----------
    outline : ndarray of shape (N, 2)
        Vertices ``(x, y)``, any units.
    size : int
        Side of the mask in pixels.
    margin : int
        Free border in pixels.

    Returns
    -------
    ndarray of shape (size, size), bool
        True inside the outline.
    """
    pts = np.asarray(outline, dtype=np.float64)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    scale = (size - 2 * margin) / (hi - lo).max()
    centre = (size - (hi - lo) * scale) / 2
    fixed = np.round(((pts - lo) * scale + centre) * 16).astype(np.int32)  # 4 bits subpixel
    mask = np.zeros((size, size), np.uint8)
    cv2.fillPoly(mask, [fixed.reshape(-1, 1, 2)], 1, lineType=cv2.LINE_8, shift=4)
    return mask.astype(bool)


def synthetic_shape(kind: str, *, seed: int, size: int = 160) -> np.ndarray:
    """One random silhouette of a class, rotated, scaled and jittered.

    Parameters
    ----------
    kind : str
        One of :data:`SHAPE_CLASSES`.
    seed : int
        The same seed gives the same mask.
    size : int
        Side of the mask in pixels.

    Returns
    -------
    ndarray of shape (size, size), bool
        The silhouette.

    Examples
    --------
    >>> m = synthetic_shape("trousers", seed=1)
    >>> m.shape, m.dtype, bool(m.any())
    ((160, 160), dtype('bool'), True)
    """
    rng = np.random.default_rng(seed)
    pts = garment_outline(kind, rng=rng)
    angle = rng.uniform(-np.pi, np.pi)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    pts = pts @ rot.T * [1.0, rng.uniform(0.85, 1.15)]
    pts += rng.normal(scale=0.01, size=pts.shape)
    return render_mask(pts, size=size, margin=int(rng.integers(4, 20)))


def write_synthetic_dataset(folder, *, per_class: int = 8, seed: int = 0,
                            size: int = 160, kinds=SHAPE_CLASSES) -> Dataset:
    """Write PNG silhouettes of each class and a ``manifest.csv`` (``file,label``).

    Parameters
    ----------
    folder : str or path-like
        Created if missing.
    per_class : int
        Shapes per class.
    seed : int
        Base seed; the dataset is the same for the same arguments.
    size : int
        Side of each image in pixels.
    kinds : sequence of str
        Classes to write.

    Returns
    -------
    Dataset
        The written files and labels.
    """
    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    files, labels = [], []
    for k, kind in enumerate(kinds):
        for i in range(per_class):
            mask = synthetic_shape(kind, seed=seed * 100_003 + k * 1009 + i, size=size)
            name = f"{kind}-{i:02d}.png"
            cv2.imwrite(str(root / name), mask.astype(np.uint8) * 255)
            files.append(name)
            labels.append(kind)
    with (root / "manifest.csv").open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["file", "label"])
        writer.writerows(zip(files, labels, strict=True))
    return Dataset(root, tuple(files), tuple(labels))


def hanging_towel_depth() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw a depth image of a flat towel hanging by a corner, one corner folded over.

    The towel is a quadrangle at 1 m; its right corner is folded over along a line from
    one side to the other, so the flap (the corner reflected across the fold) lies 4 cm
    in front. No physics: for the demo, the viewer's samples and quick checks (the
    simulator, ``garment simulate``, makes realistic towels).

    Returns
    -------
    depth : ndarray of shape (480, 640), uint16
        Millimetres, 0 where there is no towel.
    K : ndarray of shape (3, 3)
        The intrinsics of a 640 x 480 depth camera.
    grasp : ndarray of shape (2,)
        The held corner ``(x, y)`` in pixels.

    Examples
    --------
    >>> depth, K, grasp = hanging_towel_depth()
    >>> depth.shape, int(depth.max()), grasp.tolist()
    ((480, 640), 1000, [320.0, 40.0])
    """
    K = np.array([[570.3, 0, 319.5], [0, 570.3, 239.5], [0, 0, 1]])
    depth = np.zeros((480, 640), np.uint16)
    # corner (500, 300) folded over along (441, 215)-(420, 372)
    body = np.array([[320, 40], [170, 210], [345, 440], [420, 372], [441, 215]], np.int32)
    flap = np.array([[441, 215], [420, 372], [362, 282]], np.int32)
    cv2.fillPoly(depth, [body], 1000)
    cv2.fillPoly(depth, [flap], 960)
    return depth, K, np.array([320.0, 40.0])

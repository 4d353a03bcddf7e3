"""The viewer's tasks: one function per capability, decoded arrays in, result and overlay out.

Each returns a :class:`TaskOutput` whose ``result`` is the same object the command line
prints with ``--json`` (``garment classify``, ``fold``, ``parse``, ``towel``), so a page,
a script and a robot read the same keys.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cache

import numpy as np

from garment_perception.errors import BadImageError

__all__ = ["TASKS", "TaskOutput", "run_task", "pick_task"]

TASKS = ("classify", "fold", "parse", "towel")


@dataclass(frozen=True, eq=False)
class TaskOutput:
    """What a task returns.

    Attributes
    ----------
    task : str
    result : dict
        JSON-ready, as the CLI's ``--json``.
    overlay : ndarray of shape (H, W, 3), uint8
        The task's picture (RGB).
    ms : dict
        Milliseconds per stage (``total`` included).
    """

    task: str
    result: dict
    overlay: np.ndarray
    ms: dict = field(default_factory=dict)


@cache
def _prototypes(kind: str):
    from garment_perception.recognition import default_prototypes

    return default_prototypes(kind)


def _garment_mask(image, mask, depth):
    """Return the garment's mask: the given one, else segmented (with depth if given)."""
    from garment_perception.imaging.segmentation import rgbd_mask, segment_image

    if mask is not None:
        return (mask if mask.ndim == 2 else mask[:, :, 0]) > 0
    if image is None:
        raise BadImageError("an image or a mask is needed for this task")
    if depth is not None and image.ndim == 3:
        if depth.shape[:2] != image.shape[:2]:
            raise BadImageError(f"the depth image ({depth.shape[1]} x {depth.shape[0]}) is "
                                f"not registered to the photo ({image.shape[1]} x "
                                f"{image.shape[0]})")
        return rgbd_mask(image, depth)
    return segment_image(image)


def _base(image, mask):
    return image if image is not None else mask


def _classify(image, mask, depth, intrinsics, grasp, up):
    from garment_perception.draw import draw_classification
    from garment_perception.recognition import classify

    garment = _garment_mask(image, mask, depth)
    result = classify(garment, _prototypes("flat"))
    return result.to_dict(), draw_classification(_base(image, garment), result, mask=garment)


def _fold(image, mask, depth, intrinsics, grasp, up):
    from garment_perception.draw import draw_fold
    from garment_perception.folding import FoldParameters, detect_fold

    garment = _garment_mask(image, mask, None)
    detection = detect_fold(garment, _prototypes("folding"),
                            parameters=FoldParameters(area_ratios=(0.55, 0.7, 0.85)))
    return detection.to_dict(), draw_fold(_base(image, garment), detection)


def _parse(image, mask, depth, intrinsics, grasp, up):
    from garment_perception.draw import draw_parse
    from garment_perception.grammar import parse

    garment = _garment_mask(image, mask, None)
    result = parse(garment)
    return result.to_dict(), draw_parse(_base(image, garment), result)


def _towel(image, mask, depth, intrinsics, grasp, up):
    from garment_perception.draw import draw_towel
    from garment_perception.towel import analyse_towel

    if depth is None:
        raise BadImageError("the towel task needs a depth image (16-bit PNG in mm)")
    if depth.ndim != 2:
        raise BadImageError("a depth image has one channel (16-bit millimetres)")
    result = analyse_towel(depth, intrinsics, grasp, up=up,
                           mask=None if mask is None else _garment_mask(None, mask, None))
    return result.to_dict(), draw_towel(depth, result)


_RUN = {"classify": _classify, "fold": _fold, "parse": _parse, "towel": _towel}


def pick_task(image, mask, depth) -> str:
    """Pick a task by the input: a depth image alone is a hanging towel, else classify."""
    return "towel" if depth is not None and image is None else "classify"


def run_task(task: str, *, image=None, mask=None, depth=None, intrinsics=None,
             grasp=None, up=None) -> TaskOutput:
    """Run one task on decoded arrays.

    Parameters
    ----------
    task : str
        One of :data:`TASKS`, or ``"auto"`` (:func:`pick_task`).
    image, mask, depth : ndarray, optional
        A photo (RGB or grey), a garment mask (non-zero = garment), a depth image
        (uint16 millimetres).
    intrinsics : ndarray of shape (3, 3), optional
    grasp : array_like of shape (2,), optional
        For the towel: where it is held.
    up : array_like of shape (3,), optional
        For the towel: the world's up direction in the camera frame (a rolled camera).

    Returns
    -------
    TaskOutput

    Raises
    ------
    GarmentPerceptionError
        Bad input for the task (no garment, no depth for the towel, ...).
    ValueError
        An unknown task.
    """
    if task == "auto":
        task = pick_task(image, mask, depth)
    if task not in _RUN:
        raise ValueError(f"unknown task {task!r}: one of {', '.join(TASKS)} or auto")
    t0 = time.perf_counter()
    result, overlay = _RUN[task](image, mask, depth, intrinsics, grasp, up)
    ms = {"total": round(1000 * (time.perf_counter() - t0), 2)}
    stages = result.get("ms") if isinstance(result.get("ms"), dict) else None
    if stages:
        ms = {**{k: v for k, v in stages.items() if k != "total"}, **ms}
    return TaskOutput(task, result, np.ascontiguousarray(overlay[:, :, :3]), ms)

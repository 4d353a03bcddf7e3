"""The live loop for a hanging towel: each depth frame read into sides and a grasp."""

from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import numpy as np

from garment_perception.errors import GarmentPerceptionError
from garment_perception.live.loop import FrameResult, colourise_depth

__all__ = ["TowelFrame", "TowelLoop"]


@dataclass
class TowelFrame(FrameResult):
    """What the towel loop saw in one frame.

    ``label`` is the first proposal's kind (``"corner"``, ``"candidate"``,
    ``"nearest_point"``) or None; ``analysis`` the whole
    :class:`~garment_perception.towel.TowelAnalysis` (None with a ``message``).
    """

    analysis: object = None


class TowelLoop:
    """Analyse a hanging towel in successive depth frames (a RealSense, a depth folder).

    Parameters
    ----------
    K : array_like of shape (3, 3), optional
        Intrinsics, for the 3D grasp points.
    grasp_pixel : array_like of shape (2,), optional
        Where the towel is held; default: its topmost point in each frame.
    warm_up : bool, default True
        Load the analysis's compiled kernels now (:func:`~garment_perception.towel.warm_up`,
        a few hundred milliseconds), not on a later frame.

    Examples
    --------
    >>> from garment_perception.datasets.synthetic import hanging_towel_depth
    >>> depth, K, grasp = hanging_towel_depth()
    >>> loop = TowelLoop(K, grasp)
    >>> loop.process(depth).label
    'corner'
    >>> loop.process(np.zeros((48, 64), np.uint16)).message
    'depth image has no valid pixel (all zero or NaN)'
    """

    def __init__(self, K=None, grasp_pixel=None, *, warm_up: bool = True):
        self.K = K
        self.grasp_pixel = grasp_pixel
        self.index = 0
        if warm_up:
            from garment_perception.towel import warm_up as load_kernels

            load_kernels()

    def process(self, frame) -> TowelFrame:
        """Read one depth frame; a frame that cannot be read gives a message, not an error."""
        from garment_perception.towel import analyse_towel

        t0 = time.perf_counter()
        index, self.index = self.index, self.index + 1
        if np.asarray(frame).ndim != 2:
            return TowelFrame(index, None, None, "not a depth frame (one channel expected)")
        try:
            a = analyse_towel(frame, self.K, self.grasp_pixel)
        except GarmentPerceptionError as exc:
            return TowelFrame(index, None, None, str(exc),
                              {"total": time.perf_counter() - t0})
        label = a.proposals[0].kind if a.proposals else None
        return TowelFrame(index, label, None, "" if label else "no grasp proposal",
                          dict(a.seconds), analysis=a)

    @staticmethod
    def draw(frame, result: TowelFrame, fps: float | None = None) -> np.ndarray:
        """Draw the sides, corners, first proposal and frame rate on the frame (RGB).

        The picture is the middle panel of :func:`~garment_perception.draw.draw_towel`.
        """
        from garment_perception.draw import draw_towel

        f = np.asarray(frame)
        if result.analysis is not None:
            h, w = f.shape[:2]  # the picture may run longer below, for its text
            canvas = np.ascontiguousarray(draw_towel(f, result.analysis)[:h, w:2 * w])
        else:
            canvas = colourise_depth(f) if f.ndim == 2 else f[:, :, :3].copy()
        text = (f"grasp: {result.label}" if result.label else result.message)
        if fps is not None:
            text = f"{text}  {fps:.0f} fps"
        cv2.putText(canvas, text[:60], (10, 28), cv2.FONT_HERSHEY_SIMPLEX, 0.8,
                    (255, 255, 255), 2, cv2.LINE_AA)
        return canvas

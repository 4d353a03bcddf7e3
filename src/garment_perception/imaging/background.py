"""A learned background model: the fast colour segmentation a camera loop can afford."""

from __future__ import annotations

import cv2
import numpy as np

from garment_perception.errors import BadImageError, EmptyMaskError
from garment_perception.imaging.segmentation import clean_mask

__all__ = ["BackgroundModel"]


class BackgroundModel:
    """Per-pixel colour statistics of the empty scene; what differs is the garment.

    Learn from a few frames of the empty table or backdrop (:meth:`learn`), then
    :meth:`mask` marks the pixels whose colour is more than ``threshold`` standard
    deviations (plus a floor of ``min_difference`` grey levels, for noise-free pixels)
    from the background's mean.

    Parameters
    ----------
    threshold : float
        Distance from the mean, in standard deviations per channel (Euclidean over the
        three channels).
    min_difference : float
        Smallest colour difference, in 8-bit levels, that counts as foreground.
    scale : float
        Work at this fraction of the frame size (the mask is scaled back).
    radius : int
        Clean-up radius in pixels at the working scale (see :func:`clean_mask`).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> empty = [rng.integers(90, 110, (48, 64, 3)).astype(np.uint8) for _ in range(5)]
    >>> bg = BackgroundModel(scale=1.0, radius=0).learn(empty)
    >>> frame = empty[0].copy(); frame[10:30, 20:40] = (200, 30, 30)
    >>> int(bg.mask(frame).sum())
    400
    """

    def __init__(self, *, threshold: float = 4.0, min_difference: float = 25.0,
                 scale: float = 0.5, radius: int = 2):
        if threshold <= 0 or min_difference < 0 or not 0 < scale <= 1:
            raise ValueError("need threshold > 0, min_difference >= 0 and 0 < scale <= 1")
        self.threshold = float(threshold)
        self.min_difference = float(min_difference)
        self.scale = float(scale)
        self.radius = int(radius)
        self.mean = None
        self.std = None
        self.shape = None

    def _small(self, frame) -> np.ndarray:
        f = np.asarray(frame)
        if f.ndim != 3 or f.shape[2] != 3 or f.dtype != np.uint8:
            raise BadImageError(f"frames must be (H, W, 3) uint8, got shape {f.shape} and "
                                f"dtype {f.dtype}")
        if self.scale < 1:
            f = cv2.resize(f, None, fx=self.scale, fy=self.scale,
                           interpolation=cv2.INTER_AREA)
        return f.astype(np.float32)

    def learn(self, frames) -> BackgroundModel:
        """Fit the per-pixel mean and spread of frames of the empty scene; return self.

        Raises
        ------
        BadImageError
            If no frame is given or the frames differ in size.
        """
        stack = [self._small(f) for f in frames]
        if not stack or len({s.shape for s in stack}) != 1:
            raise BadImageError("learn needs one or more empty frames of the same size")
        data = np.stack(stack)
        self.mean = data.mean(axis=0)
        self.std = data.std(axis=0)
        self.shape = np.asarray(frames[0]).shape[:2]
        return self

    def mask(self, frame) -> np.ndarray:
        """Return the garment in a frame: one component, holes filled, at full size.

        Notes
        -----
        O(HW) at the working scale: about a millisecond for a VGA frame at scale 0.5.

        Raises
        ------
        BadImageError
            If the model has not learnt or the frame has another size.
        EmptyMaskError
            If nothing differs from the background.
        """
        if self.mean is None:
            raise BadImageError("the background model has not learnt yet (call learn)")
        f = np.asarray(frame)
        if f.shape[:2] != tuple(self.shape):
            raise BadImageError(f"frame is {f.shape[:2]}, the background {self.shape}")
        diff = self._small(f) - self.mean
        limit = np.maximum(self.threshold * self.std, self.min_difference / np.sqrt(3))
        fg = (np.square(diff / limit).sum(axis=2) > 3.0).astype(np.uint8)
        if not fg.any():
            raise EmptyMaskError("nothing in the frame differs from the background")
        if self.scale < 1:
            fg = cv2.resize(fg, (f.shape[1], f.shape[0]), interpolation=cv2.INTER_NEAREST)
        return clean_mask(fg.astype(bool), radius=self.radius)

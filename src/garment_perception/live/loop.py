"""The real-time loop: segment, trace and classify frame by frame, and draw the answer."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from garment_perception.errors import GarmentPerceptionError
from garment_perception.imaging.background import BackgroundModel
from garment_perception.imaging.depth import depth_band_mask
from garment_perception.imaging.tracing import trace_contour
from garment_perception.recognition.classify import classify
from garment_perception.recognition.prototypes import PrototypeSet

__all__ = ["FrameResult", "LiveLoop", "colourise_depth"]


@dataclass
class FrameResult:
    """What the loop saw in one frame.

    Attributes
    ----------
    index : int
        Frame number.
    label : str or None
        The garment type, ``"unknown"``, or None (no garment, or still learning the
        background).
    cost : float or None
        Matching cost of the answer.
    message : str
        Why there is no label, or "".
    seconds : dict of str to float
        Time per stage: ``segment``, ``classify``, ``draw``.
    contour : ndarray of shape (N, 2) or None
        The traced outline, ``(x, y)`` pixels.
    """

    index: int
    label: str | None
    cost: float | None
    message: str = ""
    seconds: dict = field(default_factory=dict)
    contour: np.ndarray | None = None

    def to_dict(self) -> dict:
        """Return a JSON-ready dict."""
        return {"index": self.index, "label": self.label, "cost": self.cost,
                "message": self.message, "seconds": self.seconds}


class LiveLoop:
    """Classify the garment in successive frames with a segmentation a camera can afford.

    Depth frames (uint16 millimetres or float metres) are segmented by the nearest
    depth band; colour frames by a background model learnt from the first
    ``background_frames`` frames, which must show the empty scene.

    Parameters
    ----------
    prototypes : PrototypeSet
        What to recognise.
    background_frames : int
        Colour frames used to learn the background before classifying.
    min_area : int
        Masks smaller than this many pixels (of the full frame) count as "no garment".
    scale : float
        Segment and trace at this fraction of the frame size (the outline is scaled
        back): a VGA frame holds far more outline pixels than 100 sample points need,
        and segmentation and tracing cost per pixel.

    Examples
    --------
    >>> from garment_perception.geometry import Contour
    >>> sq = Contour([[0, 0], [0, 30], [30, 30], [30, 0]])
    >>> tri = Contour([[0, 0], [15, 30], [30, 0]])
    >>> loop = LiveLoop(PrototypeSet(("towel", "skirt"), (sq, tri), ("a", "b"), n_points=30))
    >>> depth = np.full((60, 80), 2000, np.uint16); depth[10:50, 20:60] = 900
    >>> loop.process(depth).label
    'towel'
    """

    def __init__(self, prototypes: PrototypeSet, *, background_frames: int = 10,
                 min_area: int = 400, scale: float = 0.5):
        if not 0 < scale <= 1:
            raise ValueError(f"scale must be in (0, 1], got {scale!r}")
        self.scale = float(scale)
        self.prototypes = prototypes
        self.background_frames = int(background_frames)
        self.min_area = int(min_area)
        self._empty: list = []
        self._background: BackgroundModel | None = None
        self._count = 0
        prototypes.matcher  # describe the prototypes now, not in the first frame  # noqa: B018

    def segment(self, frame) -> np.ndarray | None:
        """Return the garment mask at the working scale, or None while learning."""
        f = np.asarray(frame)
        if self.scale < 1:  # nearest: depth must not blend across a silhouette's edge
            f = cv2.resize(f, None, fx=self.scale, fy=self.scale,
                           interpolation=cv2.INTER_NEAREST if f.ndim == 2 else cv2.INTER_AREA)
        if f.ndim == 2:
            return depth_band_mask(f, radius=1)
        if self._background is None:
            self._empty.append(f)
            if len(self._empty) >= max(1, self.background_frames):
                self._background = BackgroundModel(scale=1.0, radius=1).learn(self._empty)
                self._empty = []
            return None
        return self._background.mask(f)

    def process(self, frame) -> FrameResult:
        """Segment, trace and classify one frame; errors become a message, never a crash."""
        index = self._count
        self._count += 1
        t0 = time.perf_counter()
        seconds = {}
        try:
            mask = self.segment(frame)
            seconds["segment"] = time.perf_counter() - t0
            if mask is None:
                return FrameResult(index, None, None, "learning the background", seconds)
            if mask.sum() < self.min_area * self.scale**2:
                return FrameResult(index, None, None, "no garment in view", seconds)
            t1 = time.perf_counter()
            # classified at the working scale (the descriptors are scale-invariant, and
            # a small outline has fewer vertices for the visibility test)
            contour = trace_contour(mask)
            result = classify(contour, self.prototypes)
            seconds["classify"] = time.perf_counter() - t1
            # back to full-frame pixel centres: pixel i of the small mask covers full
            # pixels i/scale ... (i + 1)/scale - 1
            return FrameResult(index, result.label, result.cost, "", seconds,
                               (contour.points + 0.5) / self.scale - 0.5)
        except GarmentPerceptionError as exc:
            seconds.setdefault("segment", time.perf_counter() - t0)
            return FrameResult(index, None, None, str(exc), seconds)

    @staticmethod
    def draw(frame, result: FrameResult, fps: float | None = None) -> np.ndarray:
        """Draw the outline, the answer and the frame rate onto a copy of the frame (RGB)."""
        f = np.asarray(frame)
        canvas = colourise_depth(f) if f.ndim == 2 else f[:, :, :3].copy()
        if result.contour is not None:
            pts = np.round(result.contour).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(canvas, [pts], True, (40, 230, 40), 2)
        text = result.label if result.label is not None else result.message
        if fps is not None:
            text = f"{text}  {fps:.0f} fps"
        cv2.putText(canvas, text[:60], (10, 28), cv2.FONT_HERSHEY_SIMPLEX, 0.8,
                    (255, 255, 255), 2, cv2.LINE_AA)
        return canvas


def colourise_depth(depth) -> np.ndarray:
    """Map a depth image to colours (near red, far blue, invalid black), RGB uint8."""
    d = np.asarray(depth, dtype=np.float32)
    valid = np.isfinite(d) & (d > 0)
    out = np.zeros(d.shape + (3,), np.uint8)
    if valid.any():
        lo, hi = np.percentile(d[valid], [1, 99])
        scaled = np.clip((d - lo) / max(hi - lo, 1e-6), 0, 1)
        grey = (255 * (1 - scaled)).astype(np.uint8)
        colour = cv2.cvtColor(cv2.applyColorMap(grey, cv2.COLORMAP_JET), cv2.COLOR_BGR2RGB)
        out[valid] = colour[valid]
    return out

"""A generated camera stream: garments moving over a textured table, for the live loop."""

from __future__ import annotations

import cv2
import numpy as np

from garment_perception.datasets.synthetic import garment_outline

__all__ = ["synthetic_stream"]

COLOURS = ((200, 40, 40), (40, 90, 200), (230, 200, 60), (60, 160, 80), (240, 240, 235))


def synthetic_stream(n_frames: int, *, size=(640, 480), empty_frames: int = 10,
                     kinds=("tshirt", "longsleeve", "trousers", "shorts", "skirt"),
                     per_garment: int = 30, seed: int = 0):
    """Yield colour frames: the empty table, then garments sliding and turning over it.

    Parameters
    ----------
    n_frames : int
        Frames in all.
    size : (int, int)
        Width and height.
    empty_frames : int
        Frames of the empty table first (for a background model to learn).
    kinds : sequence of str
        Garment types shown in turn.
    per_garment : int
        Frames per garment.
    seed : int
        Seeds the table texture, the outlines and the noise.

    Yields
    ------
    frame : ndarray of shape (H, W, 3), uint8
        RGB.
    label : str or None
        The garment type shown (None for an empty frame).
    """
    rng = np.random.default_rng(seed)
    w, h = size
    xx = np.arange(w)[None, :].repeat(h, 0)
    grain = np.sin(xx / 5.0 + 0.3 * np.sin(np.arange(h)[:, None] / 23.0)) * 18
    table = np.clip(np.stack([150 + grain, 115 + grain, 80 + grain], -1), 0, 255)
    outline, colour, kind = None, None, None
    for k in range(n_frames):
        frame = table + rng.normal(0, 3, table.shape)
        label = None
        if k >= empty_frames:
            j = (k - empty_frames) // per_garment
            if (k - empty_frames) % per_garment == 0:
                kind = kinds[j % len(kinds)]
                outline = garment_outline(kind, rng=rng)
                colour = np.asarray(COLOURS[j % len(COLOURS)], float)
            t = (k - empty_frames) % per_garment / per_garment
            angle = 0.3 * np.sin(2 * np.pi * t)
            c, s = np.cos(angle), np.sin(angle)
            centred = (outline - outline.mean(0)) / np.ptp(outline, axis=0).max()
            pts = centred @ np.array([[c, s], [-s, c]]) * 0.7 * h
            pts += [w / 2 + 60 * np.sin(2 * np.pi * t), h / 2]
            mask = np.zeros((h, w), np.uint8)
            cv2.fillPoly(mask, [np.round(pts).astype(np.int32)], 1)
            shade = colour * (0.85 + 0.15 * np.sin(xx / 40.0))[..., None]
            frame = np.where(mask[..., None].astype(bool), shade, frame)
            label = kind
        yield np.clip(frame, 0, 255).astype(np.uint8), label

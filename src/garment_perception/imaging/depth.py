"""Depth images: one conversion to metres at the edge, garment masks by a depth band, 3D points.

Depth comes as 16-bit millimetres (0 = no return: OpenNI, RealSense raw) or float metres
(NaN = no return: ROS REP 118); everything past :func:`depth_to_metres` is float32 metres
with NaN where invalid.
"""

from __future__ import annotations

import cv2
import numpy as np

from garment_perception.errors import EmptyMaskError, InvalidDepthError
from garment_perception.imaging.masks import bounding_slices
from garment_perception.imaging.segmentation import clean_mask

__all__ = ["depth_to_metres", "depth_band_mask", "depth_noise", "object_depth_range",
           "back_project", "intrinsics_from_dict", "read_intrinsics"]


def depth_to_metres(depth) -> np.ndarray:
    """Convert a depth image to float32 metres, NaN where there is no measurement.

    Parameters
    ----------
    depth : ndarray of shape (H, W)
        uint16 millimetres (0 = invalid) or float metres (NaN, inf or <= 0 = invalid).

    Returns
    -------
    ndarray of shape (H, W), float32

    Raises
    ------
    InvalidDepthError
        If the array is not 2-D, of another dtype, or has no valid pixel.

    Examples
    --------
    >>> depth_to_metres(np.array([[0, 1500]], np.uint16))
    array([[nan, 1.5]], dtype=float32)
    """
    d = np.asarray(depth)
    if d.ndim == 3 and d.shape[2] == 1:
        d = d[:, :, 0]
    if d.ndim != 2:
        raise InvalidDepthError(f"depth must be a 2-D image, got shape {d.shape}")
    # in place and with copyto: a third of the time of boolean indexing on a VGA frame
    if d.dtype == np.uint16:
        out = d.astype(np.float32)
        out /= np.float32(1000.0)
        invalid = d == 0
    elif np.issubdtype(d.dtype, np.floating):
        out = d.astype(np.float32)
        invalid = ~(out > 0)  # NaN and <= 0
        invalid |= out == np.inf
    else:
        raise InvalidDepthError(f"depth must be uint16 millimetres or float metres, got "
                                f"dtype {d.dtype}")
    if invalid.all():
        raise InvalidDepthError("depth image has no valid pixel (all zero or NaN)")
    np.copyto(out, np.float32(np.nan), where=invalid)
    return out


def depth_band_mask(depth, *, near: float | None = None, far: float | None = None,
                    band: float = 0.6, radius: int = 2, holes: int = 0) -> np.ndarray:
    """Mask the object nearest the camera: valid depth within a band.

    Parameters
    ----------
    depth : ndarray of shape (H, W)
        Depth in any form :func:`depth_to_metres` accepts.
    near, far : float, optional
        The band in metres. By default it starts 5 cm before the nearest 1 % of valid
        pixels (robust to flying pixels) and is ``band`` deep.
    band : float
        Depth of the automatic band, metres.
    radius : int
        Morphological clean-up radius, pixels (see :func:`clean_mask`).
    holes : int
        Pixels: when the clean-up keeps less than half of the band's pixels, or
        nothing, it is done again with each patch of no return up to this large that
        the band's pixels enclose (it does not reach the band's bounding box) counted
        as the object's. A sensor loses scattered pixels on dark or glossy cloth, and
        the clean-up's opening wears away an object riddled with them (30 % of its
        pixels lost at random leave almost no 5 x 5 disc whole); an object with a few
        holes keeps its mask as it was. 0: never.

    Returns
    -------
    ndarray of shape (H, W), bool
        One component, holes filled.

    Raises
    ------
    InvalidDepthError
        If no valid pixel lies in the band.
    EmptyMaskError
        If the clean-up leaves nothing.

    Notes
    -----
    O(HW). This is the segmentation a camera loop can afford (well under a millisecond
    per VGA frame for the band itself).

    Examples
    --------
    >>> d = np.full((40, 40), 2000, np.uint16); d[10:30, 10:30] = 1000
    >>> int(depth_band_mask(d, radius=0).sum())
    400
    """
    z = depth_to_metres(depth)
    valid = np.isfinite(z)
    if near is None:
        near = float(np.percentile(z[valid], 1)) - 0.05
    if far is None:
        far = near + band
    with np.errstate(invalid="ignore"):
        inside = valid & (z >= near) & (z <= far)
    if not inside.any():
        raise InvalidDepthError(f"no valid depth between {near:.3f} and {far:.3f} m")
    if holes <= 0:
        return clean_mask(inside, radius=radius)
    try:
        mask = clean_mask(inside, radius=radius)
        if 2 * np.count_nonzero(mask & inside) >= np.count_nonzero(inside):
            return mask
    except EmptyMaskError:
        pass
    return clean_mask(_with_enclosed_holes(inside, ~valid, holes), radius=radius)


def _with_enclosed_holes(inside: np.ndarray, missing: np.ndarray, area: int) -> np.ndarray:
    """Add to ``inside`` the patches of ``missing`` up to ``area`` pixels in its box.

    A patch that reaches the edge of the box of ``inside`` (grown by a pixel) lies at
    least partly outside the object. Patches are 4-connected. O(area of the box).
    """
    box = bounding_slices(inside, margin=1)
    gaps = missing[box].astype(np.uint8)
    _, labels, stats, _ = cv2.connectedComponentsWithStats(gaps, connectivity=4)
    x, y, w, h, size = stats.T
    hb, wb = gaps.shape
    kept = (size <= area) & (x > 0) & (y > 0) & (x + w < wb) & (y + h < hb)
    kept[0] = False  # the label of everything not missing
    out = inside.copy()
    out[box] |= kept[labels]
    return out


def depth_noise(depth_m, mask=None, *, cap: float = 0.06) -> float:
    """Estimate the depth noise: the standard deviation of a pixel's error, in metres.

    From the second differences ``z[i-1] - 2 z[i] + z[i+1]`` along every other row and
    column, where all three pixels are valid (and in ``mask``): a smooth surface
    leaves them near zero however it slants, while independent noise of deviation
    ``sigma`` gives them a mean absolute value of ``sigma * sqrt(12 / pi)``. Those of
    ``cap`` metres or more are left out (the surface's own steps). A sensor's noise
    grows with distance (for a Kinect or Xtion, about 3.5 mm at 1.4 m and 11 mm at
    2.6 m, with disparity steps of 6 and 20 mm), so this tells how large a step between
    neighbouring pixels the depth can still show.

    Parameters
    ----------
    depth_m : ndarray of shape (H, W), float
        Metres, NaN where invalid.
    mask : ndarray of shape (H, W), bool, optional
        The pixels to measure on (default: all valid ones).
    cap : float, default 0.06
        Metres.

    Returns
    -------
    float
        Metres; 0.0 when fewer than 100 second differences can be taken.

    Notes
    -----
    O(HW), vectorised.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> slope = np.linspace(1.0, 2.0, 200, dtype=np.float32)[None].repeat(100, axis=0)
    >>> depth_noise(slope) < 1e-4
    True
    >>> round(depth_noise(slope + rng.normal(0, 0.005, slope.shape)), 3)
    0.005
    """
    z = np.asarray(depth_m, dtype=np.float32)
    if mask is not None:
        z = np.where(np.asarray(mask, dtype=bool), z, np.float32(np.nan))
    # every other row and column: the same estimate in half the time
    rows, cols = z[::2], z[:, ::2]
    parts = [np.abs(rows[:, 2:] - 2 * rows[:, 1:-1] + rows[:, :-2]),
             np.abs(cols[2:] - 2 * cols[1:-1] + cols[:-2])]
    parts = [d2[d2 < cap] for d2 in parts]  # NaN compares False: three valid pixels only
    d2 = np.concatenate(parts)
    if len(d2) < 100:
        return 0.0
    return float(d2.mean(dtype=np.float64) / np.sqrt(12.0 / np.pi))


def object_depth_range(depth, seed, *, step: float = 0.02, gap: float = 0.08,
                       band: float = 0.6, reach: int = 10) -> tuple[float, float]:
    """Return the depths ``(near, far)`` of the object at a pixel, apart from what is behind.

    The nearest depth band (:func:`depth_band_mask`) also holds a wall or a screen less
    than ``band`` behind the object. Here the object's surface is grown from ``seed``
    over neighbouring pixels whose depths differ by less than ``step``, and its range
    ends ``gap`` behind the farthest point reached. Parts of the object cut off from the
    seed by a jump (a layer hanging in front of another, or seen through a gap) stay in
    the range as long as they are no farther than that, so the seed should be where the
    object's parts meet: for a towel held by a corner, the grasp point.

    Parameters
    ----------
    depth : ndarray of shape (H, W)
        Depth in any form :func:`depth_to_metres` accepts.
    seed : array_like of shape (2,)
        ``(x, y)`` pixel on or next to the object: the nearest point within ``reach``
        pixels of it starts the growth (else the band pixel closest to it).
    step : float
        Metres: the largest depth step between neighbours on the object's surface.
    gap : float
        Metres: the least gap between the object and the background behind it.
    band : float
        Metres: the depth of the nearest band the object is looked for in (it starts
        5 cm before the nearest 1 % of valid pixels, as in :func:`depth_band_mask`).
    reach : int
        Pixels.

    Returns
    -------
    (float, float)
        Metres, for :func:`depth_band_mask`'s ``near`` and ``far``.

    Raises
    ------
    InvalidDepthError
        If the image has no valid pixel, or none in the band.

    Notes
    -----
    O(HW). On the simulated hanging towels, which have no background, the mask in the
    range grown from the grasp point is the band's on all 212 images (development and
    held-out, exact and noisy; with ``gap`` 6 cm on 210: a layer behind a jump was cut
    off), for ``step`` 2, 3 or 4 cm. With a wall behind them:
    ``benchmarks/towel_scene.py``.

    Examples
    --------
    A towel 20 cm in front of a wall that fills three quarters of the view:

    >>> d = np.zeros((40, 40), np.uint16); d[:, :30] = 1200; d[10:30, 10:20] = 1000
    >>> int(depth_band_mask(d, radius=0).sum())
    1200
    >>> near, far = object_depth_range(d, (15, 10))
    >>> round(near, 2), round(far, 2)
    (0.95, 1.08)
    >>> int(depth_band_mask(d, near=near, far=far, radius=0).sum())
    200
    """
    z = depth_to_metres(depth)
    valid = np.isfinite(z)
    if not valid.any():
        raise InvalidDepthError("the depth image has no valid pixel")
    near = float(np.percentile(z[valid], 1)) - 0.05
    with np.errstate(invalid="ignore"):
        inside = valid & (z >= near) & (z <= near + band)
    if not inside.any():
        raise InvalidDepthError(f"no valid depth between {near:.3f} and {near + band:.3f} m")
    surface = np.where(inside, z, np.float32(1e3))  # outside: never reached
    # start at the nearest point within `reach` pixels of the seed (the seed itself may
    # see past a thin object), near itself and by its 5 x 5 median (not a lone flying
    # pixel, nor a background pixel beside the object), else at the band pixel closest
    x, y = (int(round(float(v))) for v in seed[:2])
    y0, x0 = max(y - reach, 0), max(x - reach, 0)
    window = surface[y0:y + reach + 1, x0:x + reach + 1]
    if window.size and window.min() < 1e3:
        smooth = np.maximum(window, cv2.medianBlur(np.ascontiguousarray(window), 5))
        if smooth.min() >= 1e3:  # an object too thin for the median: the nearest pixel
            smooth = window
        dy, dx = np.unravel_index(np.argmin(smooth), window.shape)
        start = (x0 + int(dx), y0 + int(dy))
    else:
        ys, xs = np.nonzero(inside)
        i = np.argmin((xs - float(seed[0])) ** 2 + (ys - float(seed[1])) ** 2)
        start = (int(xs[i]), int(ys[i]))
    grown = np.zeros((z.shape[0] + 2, z.shape[1] + 2), np.uint8)
    # 8-connected, each step compared with the neighbour (a floating range), writing 1
    # (bits 8-15 of the flags) into the mask only
    cv2.floodFill(surface, grown, start, 0, step, step, 8 | (1 << 8) | cv2.FLOODFILL_MASK_ONLY)
    return near, float(z[grown[1:-1, 1:-1] > 0].max()) + gap


def back_project(pixels, depth_m, K) -> np.ndarray:
    """3D points in the camera frame (x right, y down, z forward, metres) of pixels.

    Parameters
    ----------
    pixels : array_like of shape (N, 2)
        ``(x, y)`` pixel coordinates (rounded to look the depth up).
    depth_m : ndarray of shape (H, W), float
        Depth in metres (:func:`depth_to_metres`).
    K : array_like of shape (3, 3)
        Camera intrinsics.

    Returns
    -------
    ndarray of shape (N, 3), float64
        NaN rows where the depth is invalid.

    Examples
    --------
    >>> K = [[500, 0, 2], [0, 500, 2], [0, 0, 1]]
    >>> back_project([[2, 2]], np.full((5, 5), 1.0), K).tolist()
    [[0.0, 0.0, 1.0]]
    """
    K = np.asarray(K, dtype=np.float64)
    if K.shape != (3, 3):
        raise ValueError(f"K must be 3 x 3, got shape {K.shape}")
    px = np.atleast_2d(np.asarray(pixels, dtype=np.float64))
    h, w = depth_m.shape
    ix = np.clip(np.round(px[:, 0]).astype(int), 0, w - 1)
    iy = np.clip(np.round(px[:, 1]).astype(int), 0, h - 1)
    z = depth_m[iy, ix].astype(np.float64)
    x = (px[:, 0] - K[0, 2]) / K[0, 0] * z
    y = (px[:, 1] - K[1, 2]) / K[1, 1] * z
    return np.column_stack([x, y, z])


def intrinsics_from_dict(data, *, where: str = "intrinsics") -> np.ndarray:
    """Camera intrinsics from a parsed JSON object: ``{"K": [[...], ...]}`` or fx, fy, cx, cy.

    Parameters
    ----------
    data : dict
    where : str
        Named in the error message (a file name, a form field).

    Returns
    -------
    ndarray of shape (3, 3), float64

    Raises
    ------
    InvalidDepthError
        If neither form is there, or K is not 3 x 3 with positive finite focal lengths.

    Examples
    --------
    >>> intrinsics_from_dict({"fx": 500, "fy": 500, "cx": 320, "cy": 240})[0].tolist()
    [500.0, 0.0, 320.0]
    """
    try:
        if isinstance(data, dict) and "K" in data:
            K = np.asarray(data["K"], dtype=np.float64)
        elif isinstance(data, dict) and {"fx", "fy", "cx", "cy"} <= set(data):
            K = np.array([[data["fx"], 0, data["cx"]], [0, data["fy"], data["cy"]],
                          [0, 0, 1.0]], dtype=np.float64)
        else:
            raise InvalidDepthError(f"{where}: intrinsics need 'K' or fx, fy, cx, cy")
    except (TypeError, ValueError) as exc:
        if isinstance(exc, InvalidDepthError):
            raise
        raise InvalidDepthError(f"{where}: intrinsics are not numbers ({exc})") from None
    if K.shape != (3, 3) or not np.isfinite(K).all() or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise InvalidDepthError(f"{where}: K must be a 3 x 3 matrix with positive fx, fy")
    return K


def read_intrinsics(path) -> np.ndarray:
    """Read camera intrinsics from JSON: ``{"K": [[...], [...], [...]]}`` or fx, fy, cx, cy.

    Returns
    -------
    ndarray of shape (3, 3), float64
    """
    import json
    from pathlib import Path

    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InvalidDepthError(f"{path}: cannot read intrinsics ({exc})") from None
    return intrinsics_from_dict(data, where=str(path))

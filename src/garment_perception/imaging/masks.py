"""Binary masks from images: thresholding, polarity and connected components."""

from __future__ import annotations

import cv2
import numpy as np
from skimage.filters import threshold_otsu

from garment_perception.errors import (
    BadImageError,
    EmptyMaskError,
    FullMaskError,
    MultipleBlobsError,
)

__all__ = ["binary_mask", "bounding_slices", "fill_holes", "select_component"]

POLARITIES = ("auto", "bright", "dark")
BLOB_POLICIES = ("dominant", "largest", "single")


def binary_mask(image, *, polarity: str = "auto", threshold: float | None = None) -> np.ndarray:
    """Separate a silhouette from its background.

    Parameters
    ----------
    image : ndarray of shape (H, W) or (H, W, 3)
        Grey or RGB image of any integer or float dtype, or a boolean mask (taken as it
        is, True on the shape, unless ``polarity="dark"``).
    polarity : {"auto", "bright", "dark"}
        Whether the shape is brighter or darker than the background. ``"auto"`` takes the
        background to be the class that covers most of the image border.
    threshold : float, optional
        Grey level between the classes; Otsu's threshold when omitted.

    Returns
    -------
    ndarray of shape (H, W), bool
        True on the shape.

    Raises
    ------
    BadImageError
        If ``image`` is not a 2-D or 3-channel array, or ``polarity`` is unknown.
    EmptyMaskError
        If the image is uniform (a single grey level), so nothing can be separated.

    Examples
    --------
    >>> img = np.zeros((5, 5), np.uint8); img[1:4, 1:4] = 255
    >>> int(binary_mask(img).sum())
    9
    >>> int(binary_mask(255 - img).sum())   # dark shape on bright ground, found automatically
    9
    """
    if polarity not in POLARITIES:
        raise BadImageError(f"polarity must be one of {POLARITIES}, got {polarity!r}")
    grey = _as_grey(image)
    if grey.dtype == bool:  # already a mask: True is the shape unless told otherwise
        return ~grey if polarity == "dark" else grey
    lo, hi = grey.min(), grey.max()
    if lo == hi:
        raise EmptyMaskError(f"image is uniform (every pixel is {lo}): no shape to separate")
    if threshold is None:
        # Otsu's threshold lies in [lo, hi); strictly above it keeps binary images exact.
        threshold = threshold_otsu(grey)
    mask = grey > threshold
    if polarity == "dark" or (polarity == "auto" and _border_fraction(mask) > 0.5):
        mask = ~mask
    return mask


def fill_holes(mask) -> np.ndarray:
    """Fill the holes of a mask: the background not 4-connected to the image border.

    The same answer as ``scipy.ndimage.binary_fill_holes`` with its default structure,
    by one OpenCV flood fill of the background from outside the image: about 20 times
    faster on a camera frame. O(HW).

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool

    Returns
    -------
    ndarray of shape (H, W), bool

    Examples
    --------
    >>> ring = np.ones((5, 5), bool); ring[2, 2] = False
    >>> bool(fill_holes(ring)[2, 2])
    True
    >>> notch = ring.copy(); notch[2, 3:] = False   # open to the border: no hole
    >>> bool(fill_holes(notch)[2, 2])
    False
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise BadImageError(f"mask must be 2-D, got shape {m.shape}")
    canvas = np.zeros((m.shape[0] + 2, m.shape[1] + 2), np.uint8)  # a background frame
    canvas[1:-1, 1:-1] = m
    cv2.floodFill(canvas, None, (0, 0), 2, flags=4)  # the background reached from outside
    return canvas[1:-1, 1:-1] != 2


def bounding_slices(mask, *, margin: int = 0) -> tuple[slice, slice] | None:
    """Return the slices of a mask's bounding box, grown by ``margin`` and clipped.

    The box starts on an even row and column: OpenCV labels connected components in
    2 x 2 blocks, so components labelled in the box come in the same order as over the
    whole image. A step that runs on the box alone costs what the object's extent does,
    not the frame's.

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool
    margin : int
        Pixels added on every side.

    Returns
    -------
    (slice, slice) or None
        Rows and columns; None for an empty mask. O(HW).

    Examples
    --------
    >>> m = np.zeros((10, 10), bool); m[3:5, 4:7] = True
    >>> bounding_slices(m, margin=1)
    (slice(2, 6, None), slice(2, 8, None))
    """
    m = np.asarray(mask, dtype=bool)
    rows, cols = np.flatnonzero(m.any(axis=1)), np.flatnonzero(m.any(axis=0))
    if not len(rows):
        return None
    return (slice(max(int(rows[0]) - margin, 0) // 2 * 2, int(rows[-1]) + margin + 1),
            slice(max(int(cols[0]) - margin, 0) // 2 * 2, int(cols[-1]) + margin + 1))


def select_component(mask, *, blobs: str = "dominant", min_area: int = 0) -> np.ndarray:
    """Keep one 8-connected component of a mask.

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool
        The foreground.
    blobs : {"dominant", "largest", "single"}
        ``"largest"`` keeps the largest component whatever the others (the MPEG-7 protocol);
        ``"dominant"`` keeps it only when it is at least twice the area of the next one;
        ``"single"`` refuses any second component of more than ``min_area`` pixels.
    min_area : int
        Components of at most this many pixels are noise and never count as a second blob.

    Returns
    -------
    ndarray of shape (H, W), bool
        The kept component.

    Raises
    ------
    EmptyMaskError
        If the mask has no foreground pixel (or none above ``min_area``).
    FullMaskError
        If the mask has no background pixel.
    MultipleBlobsError
        If ``blobs`` forbids the components found.

    Examples
    --------
    >>> m = np.zeros((6, 9), bool); m[1:5, 1:4] = True; m[2:4, 6:8] = True
    >>> int(select_component(m).sum())
    12
    >>> select_component(m, blobs="single")
    Traceback (most recent call last):
    ...
    garment_perception.errors.MultipleBlobsError: mask has 2 components ...
    """
    if blobs not in BLOB_POLICIES:
        raise ValueError(f"blobs must be one of {BLOB_POLICIES}, got {blobs!r}")
    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise BadImageError(f"mask must be 2-D, got shape {mask.shape}")
    mask = mask.astype(bool, copy=False)
    if not mask.any():
        raise EmptyMaskError("mask is empty: no foreground pixel")
    if mask.all():
        raise FullMaskError("mask is full: no background pixel, so the outline is unknown")
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.view(np.uint8), connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    order = np.argsort(-areas, kind="stable")
    areas = areas[order]
    if areas[0] <= min_area:
        raise EmptyMaskError(f"mask has no component larger than {min_area} pixels")
    others = areas[1:][areas[1:] > min_area]
    if len(others) and blobs != "largest":
        if blobs == "single" or others[0] * 2 > areas[0]:
            raise MultipleBlobsError(
                f"mask has {len(others) + 1} components (largest {areas[0]} and "
                f"{others[0]} pixels); pass blobs='largest' to keep the largest"
            )
    return labels == order[0] + 1


def _as_grey(image) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] in (3, 4):
        img = img[:, :, :3]
        if img.dtype == bool:
            img = img.any(axis=2)
        else:
            w = np.array([0.299, 0.587, 0.114])
            img = img.astype(np.float64) @ w
    if img.ndim != 2:
        raise BadImageError(f"image must be (H, W) or (H, W, 3), got shape {img.shape}")
    if img.size == 0:
        raise BadImageError("image is empty (zero pixels)")
    if img.dtype != bool and not np.issubdtype(img.dtype, np.number):
        raise BadImageError(f"image has non-numeric dtype {img.dtype}")
    if img.dtype != bool and not np.isfinite(img).all():
        raise BadImageError("image has NaN or infinite values")
    return img


def _border_fraction(mask: np.ndarray) -> float:
    border = np.concatenate([mask[0], mask[-1], mask[1:-1, 0], mask[1:-1, -1]])
    return float(border.mean())

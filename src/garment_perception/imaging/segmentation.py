"""Garment masks from photos: GrabCut seeded from the image border, then cleaned up.

A garment photographed lying on a bed, a floor or a table fills the middle of the frame;
the border shows the background. :func:`grabcut_mask` seeds OpenCV's GrabCut (Rother,
Kolmogorov & Blake 2004: colour mixture models + graph cut) with the border as background
and the rest as "probably garment", on a downscaled copy (GrabCut's cost grows with the
pixel count, and an outline needs no more than a few hundred pixels across), then keeps
the dominant component with its holes filled.
"""

from __future__ import annotations

import cv2
import numpy as np

from garment_perception.errors import BadImageError, EmptyMaskError
from garment_perception.geometry import Contour
from garment_perception.imaging.masks import (
    binary_mask,
    bounding_slices,
    fill_holes,
    select_component,
)
from garment_perception.imaging.tracing import trace_contour

__all__ = ["segment_image", "grabcut_mask", "rgbd_mask", "clean_mask", "garment_outline"]


def segment_image(image) -> np.ndarray:
    """Find the garment in an image: GrabCut for a photo, a threshold for a silhouette.

    Parameters
    ----------
    image : ndarray of shape (H, W, 3) uint8, (H, W) of any dtype, or (H, W) bool
        An RGB photo (:func:`grabcut_mask`), a 16-bit depth image in millimetres (the
        nearest depth band), a grey silhouette (Otsu threshold,
        :func:`~garment_perception.imaging.binary_mask`) or a mask (kept as it is).

    Returns
    -------
    ndarray of shape (H, W), bool

    Examples
    --------
    >>> img = np.zeros((20, 20), np.uint8); img[5:15, 5:15] = 200
    >>> int(segment_image(img).sum())
    100
    """
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] == 4:
        img = img[:, :, :3]
    if img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8:
        return grabcut_mask(img)
    if img.ndim == 2 and img.dtype == np.uint16:
        from garment_perception.imaging.depth import depth_band_mask

        return depth_band_mask(img)
    if img.ndim == 2:
        return binary_mask(img)
    raise BadImageError(f"expected an RGB uint8 photo or a 2-D silhouette, got shape "
                        f"{img.shape} and dtype {img.dtype}")


def grabcut_mask(image, *, border: float = 0.04, max_side: int = 240,
                 iterations: int = 5, seed: int = 0, prior=None,
                 blobs: str = "dominant") -> np.ndarray:
    """Segment the garment in a colour photo.

    Parameters
    ----------
    image : ndarray of shape (H, W, 3), uint8
        RGB photo (as :func:`~garment_perception.imaging.read_image` returns it).
    border : float
        Width of the strip along the image border taken as background, as a fraction of
        the image's shorter side. A garment cut by the border loses that strip.
    max_side : int
        GrabCut runs on a copy whose longer side is at most this many pixels; the mask
        is scaled back to the full image.
    iterations : int
        GrabCut iterations (each re-fits the colour models and re-cuts).
    seed : int
        Seeds OpenCV's random generator (GrabCut initialises its mixtures by k-means),
        so the same photo always gives the same mask.
    prior : ndarray of shape (H, W), bool, optional
        A rough garment mask (for example from depth, :func:`rgbd_mask`): inside it is
        "probably garment", its eroded core "garment", the rest "probably background";
        the border strip is then not used.
    blobs : {"dominant", "largest"}
        With ``"dominant"``, two comparable garments are an error (a robot should not
        guess which one it sees); ``"largest"`` keeps the largest.

    Returns
    -------
    ndarray of shape (H, W), bool
        True on the garment: one 8-connected component, holes filled.

    Raises
    ------
    BadImageError
        If ``image`` is not an (H, W, 3) uint8 array or is too small.
    EmptyMaskError
        If GrabCut finds no garment (for example a uniform image).
    MultipleBlobsError
        If ``blobs="dominant"`` and two garment-sized components are found.

    Notes
    -----
    O(P I) for P pixels of the downscaled copy and I iterations (each one a max-flow on
    the pixel grid, near-linear in practice); about 20-60 ms at 240 x 180 here.

    References
    ----------
    .. [1] C. Rother, V. Kolmogorov and A. Blake, "GrabCut: interactive foreground
       extraction using iterated graph cuts", ACM SIGGRAPH 2004.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> photo = rng.integers(0, 60, (120, 160, 3)).astype(np.uint8)   # dark, noisy floor
    >>> photo[30:90, 50:110] = (200, 40, 40)                          # a red garment
    >>> m = grabcut_mask(photo)
    >>> bool(m[30:90, 50:110].mean() > 0.98), int(m.sum() - m[30:90, 50:110].sum()) < 50
    (True, True)
    """
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise BadImageError(f"image must be an (H, W, 3) uint8 RGB array, got shape "
                            f"{img.shape} and dtype {img.dtype}")
    h, w = img.shape[:2]
    if min(h, w) < 16:
        raise BadImageError(f"image is {w} x {h} pixels; at least 16 x 16 are needed")
    if not 0 < border < 0.5:
        raise ValueError(f"border must be in (0, 0.5), got {border!r}")
    scale = min(1.0, max_side / max(h, w))
    small = cv2.resize(img, (max(16, round(w * scale)), max(16, round(h * scale))),
                       interpolation=cv2.INTER_AREA) if scale < 1 else img
    sh, sw = small.shape[:2]
    strip = max(1, round(border * min(sh, sw)))
    if prior is None:
        labels = _border_seeds(small, strip, keep_unlike=False)
    else:
        rough = np.asarray(prior, dtype=bool)
        if rough.shape != (h, w):
            raise BadImageError(f"prior mask is {rough.shape}, the image {(h, w)}")
        rough = cv2.resize(rough.view(np.uint8), (sw, sh), interpolation=cv2.INTER_NEAREST)
        core = cv2.erode(rough, np.ones((5, 5), np.uint8))
        labels = np.where(rough > 0, cv2.GC_PR_FGD, cv2.GC_PR_BGD).astype(np.uint8)
        labels[core > 0] = cv2.GC_FGD
        if not (labels == cv2.GC_FGD).any():
            raise EmptyMaskError("the prior mask is empty or too thin to seed GrabCut")
    fg = _grabcut(small, labels, iterations, seed)
    if prior is None and not fg.any():
        # the garment runs off the picture and its colour, on the border strip, taught
        # GrabCut it is background: try again with such border pixels left undecided
        fg = _grabcut(small, _border_seeds(small, strip, keep_unlike=True), iterations, seed)
    fg = fg.astype(np.float32)
    if scale < 1:
        fg = cv2.resize(fg, (w, h), interpolation=cv2.INTER_LINEAR)
    mask = fg >= 0.5
    if not mask.any():
        raise EmptyMaskError("no garment found: GrabCut labelled the whole image background")
    return clean_mask(mask, radius=max(1, round(0.01 * min(h, w))), blobs=blobs,
                      min_area=round(0.01 * h * w))


def _grabcut(small: np.ndarray, labels: np.ndarray, iterations: int, seed: int) -> np.ndarray:
    labels = labels.copy()
    bgd, fgd = np.zeros((1, 65)), np.zeros((1, 65))
    cv2.setRNGSeed(seed)
    # OpenCV's GrabCut expects BGR, though only colour distances matter to it
    cv2.grabCut(np.ascontiguousarray(small[:, :, ::-1]), labels, None, bgd, fgd,
                iterations, cv2.GC_INIT_WITH_MASK)
    return (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)


def _border_seeds(small: np.ndarray, strip: int, *, keep_unlike: bool) -> np.ndarray:
    """Label the border strip background and the rest "probably garment".

    With ``keep_unlike``, border colours unlike the rest of the border (a garment
    running off the picture) stay "probably garment" too. Measured on the clothing
    photos, doing so always lost 2-3 points of accuracy (other objects at the border
    joined the garment), so it is only the fallback when the garment vanished.
    """
    labels = np.full(small.shape[:2], cv2.GC_PR_FGD, np.uint8)
    ring = np.zeros(small.shape[:2], bool)
    ring[:strip], ring[-strip:], ring[:, :strip], ring[:, -strip:] = True, True, True, True
    if not keep_unlike:
        labels[ring] = cv2.GC_BGD
        return labels
    lab = cv2.cvtColor(small, cv2.COLOR_RGB2LAB).astype(np.float32)
    median = np.median(lab[ring], axis=0)
    distance = np.linalg.norm(lab - median, axis=2)
    spread = np.median(distance[ring])
    # a colour more than 4 median spreads (and 25 Lab units) from the border's median
    # is not the floor: leave it to the graph cut
    unlike = distance > max(4.0 * spread, 25.0)
    labels[ring & ~unlike] = cv2.GC_BGD
    return labels


def rgbd_mask(image, depth, **options) -> np.ndarray:
    """Segment a garment with colour and depth together.

    The nearest depth band (:func:`~garment_perception.imaging.depth.depth_band_mask`)
    seeds GrabCut on the colour image, which then finds the outline to the pixel where
    depth is noisy or missing at the edges. Colour and depth must be registered (the
    same pixel grid).

    Parameters
    ----------
    image : ndarray of shape (H, W, 3), uint8
    depth : ndarray of shape (H, W)
        Depth (uint16 mm or float m); resized to the image if its size differs.
    **options
        Passed to :func:`grabcut_mask`.

    Returns
    -------
    ndarray of shape (H, W), bool
    """
    from garment_perception.imaging.depth import depth_band_mask

    img = np.asarray(image)
    d = np.asarray(depth)
    if d.shape[:2] != img.shape[:2]:
        d = cv2.resize(d, img.shape[1::-1], interpolation=cv2.INTER_NEAREST)
    return grabcut_mask(img, prior=depth_band_mask(d), **options)


def clean_mask(mask, *, radius: int = 2, blobs: str = "largest",
               min_area: int = 0) -> np.ndarray:
    """Open and close a mask, keep its largest component and fill its holes.

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool
        A raw foreground mask.
    radius : int
        Radius in pixels of the disc used to open (drop specks and threads) and close
        (bridge cracks); 0 skips both.
    blobs : {"largest", "dominant", "single"}
        Which component to keep (see :func:`select_component`).
    min_area : int
        Components of at most this many pixels are noise.

    Returns
    -------
    ndarray of shape (H, W), bool
        One 8-connected component without holes.

    Raises
    ------
    EmptyMaskError
        If nothing is left.

    Examples
    --------
    >>> m = np.zeros((20, 20), bool); m[4:16, 4:16] = True; m[8:10, 8:10] = False
    >>> m[0, 19] = True                     # a speck
    >>> c = clean_mask(m, radius=0)
    >>> int(c.sum()), bool(c[0, 19])
    (144, False)
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise BadImageError(f"mask must be 2-D, got shape {m.shape}")
    # work inside the foreground's bounding box, with room for the opening and closing:
    # the same result, and a few times faster on a camera frame where the garment
    # covers a part of the view
    box = bounding_slices(m, margin=2 * radius + 2)
    if box is None:
        raise EmptyMaskError("mask is empty after cleaning")
    crop = m[box]
    if radius > 0:
        disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
        u8 = cv2.morphologyEx(crop.view(np.uint8), cv2.MORPH_OPEN, disc)
        crop = cv2.morphologyEx(u8, cv2.MORPH_CLOSE, disc).astype(bool)
    if not crop.any():
        raise EmptyMaskError("mask is empty after cleaning")
    kept = np.zeros(m.shape, bool)
    # (the margin keeps background in the box unless the box is the whole image, so a
    # full box is a full mask, as select_component says)
    kept[box] = select_component(crop, blobs=blobs, min_area=min_area)
    inner = bounding_slices(kept)
    kept[inner] = fill_holes(kept[inner])
    return kept


def garment_outline(shape) -> tuple[Contour, bool | None]:
    """Return a garment's outline from a contour, mask or photo, and whether it is cut off.

    Parameters
    ----------
    shape : Contour, ndarray of shape (N, 2), ndarray of shape (H, W) bool, or ndarray of
        shape (H, W, 3 or 4) uint8
        An outline (returned as it is) or its vertices ``(x, y)``; a mask (True on the
        garment; its dominant component is traced); or an RGB photo, segmented by
        :func:`segment_image`.

    Returns
    -------
    contour : Contour
        Points ``(x, y)`` in pixels, origin top-left, y down.
    cut_by_border : bool or None
        Whether the garment touches the image border (None for a contour input).

    Raises
    ------
    BadImageError
        If ``shape`` is none of the above.
    EmptyMaskError, MultipleBlobsError, ShapeTooSmallError
        If the mask or photo holds no usable garment.
    DegenerateContourError
        If the vertices given make no polygon.

    Examples
    --------
    >>> mask = np.zeros((20, 20), bool); mask[5:15, 4:12] = True
    >>> contour, cut = garment_outline(mask)
    >>> contour.area, cut
    (63.0, False)
    >>> garment_outline(np.zeros((4, 4), np.float32))
    Traceback (most recent call last):
    ...
    garment_perception.errors.BadImageError: expected a Contour, a bool mask (H, W) or ...
    """
    if isinstance(shape, Contour):
        return shape, None
    arr = np.asarray(shape)
    if arr.ndim == 2 and arr.shape[1] == 2 and arr.dtype != bool:
        return Contour(arr), None
    mask = None
    if arr.ndim == 2 and arr.dtype == bool:
        mask = arr
    elif arr.ndim == 3 and arr.shape[2] in (3, 4) and arr.dtype == np.uint8:
        mask = segment_image(arr)
    if mask is None:
        raise BadImageError(f"expected a Contour, a bool mask (H, W) or an RGB uint8 image "
                            f"(H, W, 3); got shape {arr.shape} and dtype {arr.dtype}")
    contour = trace_contour(mask)
    h, w = mask.shape
    p = contour.points
    cut = bool((p.min() <= 0) or (p[:, 0].max() >= w - 1) or (p[:, 1].max() >= h - 1))
    return contour, cut

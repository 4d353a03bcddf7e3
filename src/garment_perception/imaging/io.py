"""Reading images from files into arrays."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from garment_perception.errors import BadImageError

__all__ = ["decode_image", "image_size", "read_image"]

# the first bytes of the formats read_image accepts
_SIGNATURES = {b"\x89PNG\r\n\x1a\n": "png", b"\xff\xd8\xff": "jpeg", b"GIF87a": "gif",
               b"GIF89a": "gif", b"BM": "bmp", b"II*\x00": "tiff", b"MM\x00*": "tiff"}


def read_image(path) -> np.ndarray:
    """Read a PNG, JPEG, GIF, BMP or TIFF file, keeping its bit depth.

    Parameters
    ----------
    path : str or path-like
        The image file.

    Returns
    -------
    ndarray of shape (H, W) or (H, W, 3), uint8 or uint16
        Grey images as ``(H, W)``; colour images as RGB ``(H, W, 3)`` (alpha dropped).
        Row ``y``, column ``x``, origin top-left.

    Raises
    ------
    BadImageError
        If the file does not exist, is not an image, or is an image of an unsupported kind.

    Notes
    -----
    OpenCV decodes first; Pillow is the fallback (older OpenCV builds cannot read GIF).

    Examples
    --------
    >>> read_image("no-such-file.png")
    Traceback (most recent call last):
    ...
    garment_perception.errors.BadImageError: no-such-file.png: no such file
    """
    p = Path(path)
    if not p.is_file():
        raise BadImageError(f"{p}: no such file")
    data = np.fromfile(p, dtype=np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if image is None:
        image = _read_with_pillow(p)
    elif image.ndim == 3:
        code = cv2.COLOR_BGRA2RGB if image.shape[2] == 4 else cv2.COLOR_BGR2RGB
        image = cv2.cvtColor(image, code)
    if image.dtype not in (np.uint8, np.uint16):
        raise BadImageError(f"{p}: unsupported pixel type {image.dtype} (8 or 16 bit expected)")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    return image


def image_size(data: bytes) -> tuple[str, int, int]:
    """Return ``(format, width, height)`` of an encoded image from its header alone.

    Cheap: nothing is decoded, so a caller can refuse a huge image before spending memory
    on it.

    Raises
    ------
    BadImageError
        If the bytes are not a PNG, JPEG, GIF, BMP or TIFF image, or their header is
        broken.

    Examples
    --------
    >>> import cv2
    >>> image_size(cv2.imencode(".png", np.zeros((3, 5), np.uint8))[1].tobytes())
    ('png', 5, 3)
    >>> image_size(b"%PDF-1.7")
    Traceback (most recent call last):
    ...
    garment_perception.errors.BadImageError: not an image (PNG, JPEG, GIF, BMP or TIFF expected)
    """
    import io

    from PIL import Image, UnidentifiedImageError

    kind = next((k for sig, k in _SIGNATURES.items() if data.startswith(sig)), None)
    if kind is None:
        raise BadImageError("not an image (PNG, JPEG, GIF, BMP or TIFF expected)")
    try:
        with Image.open(io.BytesIO(data)) as im:
            width, height = im.size
    except (UnidentifiedImageError, OSError, ValueError, Image.DecompressionBombError) as exc:
        raise BadImageError(f"a broken {kind.upper()} header ({exc.__class__.__name__})") \
            from None
    return kind, int(width), int(height)


def decode_image(data: bytes) -> np.ndarray:
    """Decode an encoded image (the bytes of a file) like :func:`read_image`.

    Raises
    ------
    BadImageError
        If the bytes are not a whole image of a supported kind (a truncated file too).
    """
    kind, _, _ = image_size(data)
    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
    if image is None:
        import io

        from PIL import Image

        try:
            with Image.open(io.BytesIO(data)) as im:
                im.load()
        except (OSError, ValueError) as exc:
            raise BadImageError(f"a truncated or broken {kind.upper()} image "
                                f"({exc.__class__.__name__})") from None
        return _read_with_pillow(io.BytesIO(data))
    if image.ndim == 3:
        code = cv2.COLOR_BGRA2RGB if image.shape[2] == 4 else cv2.COLOR_BGR2RGB
        image = cv2.cvtColor(image, code)
    if image.dtype not in (np.uint8, np.uint16):
        raise BadImageError(f"unsupported pixel type {image.dtype} (8 or 16 bit expected)")
    return image[:, :, 0] if image.ndim == 3 and image.shape[2] == 1 else image


def _read_with_pillow(p) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(p) as im:
            im.seek(0)
            if im.mode in ("I;16", "I;16B", "I;16L"):
                return np.asarray(im, dtype=np.uint16)
            if im.mode not in ("L", "RGB"):
                im = im.convert("RGB" if im.mode in ("P", "RGBA", "CMYK", "LA") else "L")
            return np.asarray(im)
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise BadImageError(f"{p}: not a readable image ({exc.__class__.__name__})") from None

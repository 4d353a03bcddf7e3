"""Frame sources: a video file, a folder of images, an OpenCV camera, a RealSense camera."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from garment_perception.errors import BadImageError, GarmentPerceptionError, MissingDependencyError
from garment_perception.imaging import read_image

__all__ = ["open_source", "IMAGE_SUFFIXES"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def open_source(spec, *, limit: int | None = None) -> Iterator[np.ndarray]:
    """Iterate over the frames of a source.

    Parameters
    ----------
    spec : str or path-like
        A folder of images (sorted by name; colour frames or 16-bit depth), a video file,
        a camera index (``"0"``) for OpenCV, or ``"realsense"`` (needs the optional
        ``pyrealsense2``; yields depth frames in millimetres).
    limit : int, optional
        Stop after this many frames.

    Yields
    ------
    ndarray
        ``(H, W, 3)`` uint8 RGB frames, or ``(H, W)`` uint16 depth in millimetres.

    Raises
    ------
    BadImageError
        If the source cannot be opened or holds no frame.
    """
    frames = _frames(str(spec))
    for k, frame in enumerate(frames):
        if limit is not None and k >= limit:
            return
        yield frame


def _frames(spec: str):
    path = Path(spec)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise BadImageError(f"{path}: no image files ({', '.join(IMAGE_SUFFIXES)})")
        for f in files:
            try:
                yield read_image(f)
            except GarmentPerceptionError:
                continue  # a bad frame in a folder is skipped, as a camera drops one
        return
    if spec == "realsense":
        yield from _realsense()
        return
    if spec.isdigit():
        capture = cv2.VideoCapture(int(spec))
    elif path.is_file():
        capture = cv2.VideoCapture(str(path))
    else:
        raise BadImageError(f"{spec}: no such folder, video file or camera index")
    if not capture.isOpened():
        raise BadImageError(f"{spec}: cannot open this video source")
    try:
        while True:
            ok, frame = capture.read()
            if not ok:
                return
            yield cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)
    finally:
        capture.release()


def _realsense():  # pragma: no cover - needs the camera
    try:
        import pyrealsense2 as rs
    except ImportError as exc:
        raise MissingDependencyError("a RealSense camera needs pip install "
                                     "'garment-perception[realsense]'") from exc
    pipe = rs.pipeline()
    config = rs.config()
    config.enable_stream(rs.stream.depth, 640, 480, rs.format.z16, 30)
    profile = pipe.start(config)
    scale_mm = profile.get_device().first_depth_sensor().get_depth_scale() * 1000.0
    try:
        while True:
            depth = np.asanyarray(pipe.wait_for_frames().get_depth_frame().get_data())
            yield np.round(depth * scale_mm).astype(np.uint16)
    finally:
        pipe.stop()

"""Pinhole cameras for the synthetic scenes: intrinsics, poses, and a sensor-noise model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Camera", "XTION_K", "look_at", "structured_light_noise"]

#: Intrinsics of an Asus Xtion / PrimeSense Carmine depth camera at 640 x 480 (the
#: CloPeMa robot's sensor; a RealSense D415 at that size is close).
XTION_K = np.array([[570.3, 0.0, 319.5], [0.0, 570.3, 239.5], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class Camera:
    """A pinhole camera: intrinsics, image size and pose.

    Attributes
    ----------
    K : ndarray of shape (3, 3)
        Intrinsics ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``.
    camera_from_world : ndarray of shape (4, 4)
        Rigid transform from world to camera coordinates (OpenCV axes: x right, y down,
        z forward).
    width, height : int
        Image size in pixels.
    """

    K: np.ndarray
    camera_from_world: np.ndarray
    width: int = 640
    height: int = 480

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Project world points to pixels.

        Parameters
        ----------
        points : array_like of shape (N, 3)
            World coordinates, metres.

        Returns
        -------
        pixels : ndarray of shape (N, 2)
            ``(x, y)`` image coordinates.
        depth : ndarray of shape (N,)
            Camera-frame z, metres.
        """
        p = np.asarray(points, dtype=np.float64) @ self.camera_from_world[:3, :3].T
        p = p + self.camera_from_world[:3, 3]
        uvw = p @ self.K.T
        return uvw[:, :2] / uvw[:, 2:3], p[:, 2]

    def to_dict(self) -> dict:
        """JSON-ready intrinsics and pose."""
        return {"K": self.K.tolist(), "camera_from_world": self.camera_from_world.tolist(),
                "width": self.width, "height": self.height}


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Compute ``camera_from_world`` for a camera at ``eye`` looking at ``target``.

    Parameters
    ----------
    eye, target : array_like of shape (3,)
        Camera centre and the point on its optical axis, world metres.
    up : array_like of shape (3,)
        World direction that appears upwards in the image.

    Returns
    -------
    ndarray of shape (4, 4)

    Examples
    --------
    >>> T = look_at([0, -1, 1], [0, 0, 1])
    >>> (T[:3, :3] @ [0, 0, 1]).round(6).tolist()  # world up is image up (-y)
    [0.0, -1.0, 0.0]
    """
    eye, target, up = (np.asarray(a, dtype=np.float64) for a in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("the viewing direction is parallel to 'up'")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.vstack([x, y, z])
    T[:3, 3] = -T[:3, :3] @ eye
    return T


def structured_light_noise(depth, K, *, rng: np.random.Generator, baseline: float = 0.075,
                           subpixel: float = 1 / 8, lateral_px: float = 0.5,
                           grazing_deg: float = 78.0, edge_dropout: float = 0.3) -> np.ndarray:
    """Degrade an exact depth image the way a structured-light sensor (Kinect, Xtion) does.

    The model, from Khoshelham & Elberink (2012) and Nguyen et al. (2012):

    1. *Axial noise*: Gaussian, sigma(z) = 1.2 mm + 1.9 mm/m^2 * (z - 0.4 m)^2.
    2. *Lateral noise*: the image is resampled at pixel positions jittered by a Gaussian of
       ``lateral_px`` pixels (nearest sample), which frays depth edges.
    3. *Disparity quantisation*: the sensor measures disparity d = f b / z in steps of
       ``subpixel`` pixels, so depth comes in steps of about z^2 * subpixel / (f b).
    4. *Dropouts*: no return where the surface is seen at more than ``grazing_deg``
       from its normal, and with probability ``edge_dropout`` on pixels next to a depth
       jump of more than 2 cm (the projector's pattern is lost there).

    Parameters
    ----------
    depth : ndarray of shape (H, W), float
        Exact depth in metres, NaN for no return.
    K : array_like of shape (3, 3)
        Intrinsics (fx is used for quantisation, all of it for normals).
    rng : numpy.random.Generator
        Source of the noise (the same seed gives the same image).
    baseline, subpixel, lateral_px, grazing_deg, edge_dropout : float
        Parameters of the model above.

    Returns
    -------
    ndarray of shape (H, W), float32
        Noisy depth in metres, NaN for no return.

    Examples
    --------
    >>> d = np.full((48, 64), 1.0)
    >>> noisy = structured_light_noise(d, XTION_K, rng=np.random.default_rng(0))
    >>> bool(np.nanstd(noisy) < 0.01), bool(np.isfinite(noisy).mean() > 0.9)
    (True, True)
    """
    z = np.asarray(depth, dtype=np.float64)
    k = np.asarray(K, dtype=np.float64)
    h, w = z.shape
    valid = np.isfinite(z)
    # grazing angle from the surface normal of the back-projected points
    ys, xs = np.mgrid[0:h, 0:w]
    pts = np.stack([(xs - k[0, 2]) / k[0, 0] * z, (ys - k[1, 2]) / k[1, 1] * z, z], axis=-1)
    du = np.gradient(pts, axis=1)
    dv = np.gradient(pts, axis=0)
    n = np.cross(du, dv)
    ray = pts / np.linalg.norm(pts, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.abs((n * ray).sum(-1)) / np.linalg.norm(n, axis=-1)
    grazing = np.isfinite(cos) & (cos < np.cos(np.radians(grazing_deg)))
    jump = np.zeros_like(valid)
    zf = np.where(valid, z, 1e6)  # a far backdrop: an edge of the cloth is a jump too
    for axis in (0, 1):
        step = np.abs(np.diff(zf, axis=axis)) > 0.02
        lo = [slice(None)] * 2
        hi = [slice(None)] * 2
        lo[axis], hi[axis] = slice(None, -1), slice(1, None)
        jump[tuple(lo)] |= step
        jump[tuple(hi)] |= step
    # lateral jitter: take each pixel's value from a slightly displaced pixel
    jx = np.clip(np.rint(xs + rng.normal(0, lateral_px, z.shape)), 0, w - 1).astype(int)
    jy = np.clip(np.rint(ys + rng.normal(0, lateral_px, z.shape)), 0, h - 1).astype(int)
    out = z[jy, jx]
    out = out + rng.normal(0.0, 1.0, z.shape) * (0.0012 + 0.0019 * (out - 0.4) ** 2)
    fb = k[0, 0] * baseline
    with np.errstate(invalid="ignore", divide="ignore"):
        disparity = np.round(fb / out / subpixel) * subpixel
        out = fb / disparity
    drop = grazing | (jump & (rng.random(z.shape) < edge_dropout))
    out[drop | ~np.isfinite(out) | (out <= 0)] = np.nan
    return out.astype(np.float32)

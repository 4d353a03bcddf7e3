"""Least-squares similarity transforms between corresponding point sets.

Points are ``(x, y)`` in pixels, origin top-left, y down; a transform is a 2x3 matrix ``M``
mapping ``p`` to ``M[:, :2] @ p + M[:, 2]``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["apply_transform", "fit_similarity"]


def fit_similarity(source, target, *, reflection: bool = False) -> tuple[np.ndarray, float]:
    """Best rotation, uniform scale and translation (optionally a mirror) from source to target.

    Parameters
    ----------
    source, target : array_like of shape (N, 2)
        Corresponding points ``(x, y)``, ``N >= 2``.
    reflection : bool, default False
        Fit a mirrored similarity (determinant < 0) instead of a proper one.

    Returns
    -------
    matrix : ndarray of shape (2, 3), float64
        The transform.
    rms : float
        Root-mean-square residual in the target's units.

    Raises
    ------
    ValueError
        If the arrays differ in shape, have fewer than two points, or the source points all
        coincide.

    Notes
    -----
    Umeyama's closed form on the cross-covariance of the centred sets; O(N).

    References
    ----------
    .. [1] S. Umeyama, "Least-squares estimation of transformation parameters between two
       point patterns", IEEE TPAMI 13(4), 1991.

    Examples
    --------
    >>> src = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    >>> m, rms = fit_similarity(src, 2 * src[:, ::-1], reflection=True)
    >>> m.round(6) + 0.0, round(rms, 6)
    (array([[0., 2., 0.],
           [2., 0., 0.]]), 0.0)
    """
    a = np.asarray(source, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(target, dtype=np.float64).reshape(-1, 2)
    if a.shape != b.shape or len(a) < 2:
        raise ValueError(f"need two (N, 2) arrays with N >= 2, got {a.shape} and {b.shape}")
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    a0, b0 = a - ca, b - cb
    var = float((a0**2).sum())
    if var <= 1e-18:
        raise ValueError("the source points all coincide; no transform is defined")
    if reflection:  # mirror the source in x, fit a proper similarity, compose
        a0 = a0 * [-1.0, 1.0]
    u, s, vt = np.linalg.svd(b0.T @ a0)
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    rot = u @ np.diag([1.0, d]) @ vt
    scale = float((s * [1.0, d]).sum() / var)
    linear = scale * rot
    if reflection:
        linear = linear * [-1.0, 1.0]
    matrix = np.column_stack([linear, cb - linear @ ca])
    rms = float(np.sqrt(((apply_transform(matrix, a) - b) ** 2).sum(axis=1).mean()))
    return matrix, rms


def apply_transform(matrix, points) -> np.ndarray:
    """Map points ``(x, y)`` through a 2x3 matrix; returns an ndarray of shape (N, 2)."""
    m = np.asarray(matrix, dtype=np.float64).reshape(2, 3)
    return np.asarray(points, dtype=np.float64).reshape(-1, 2) @ m[:, :2].T + m[:, 2]

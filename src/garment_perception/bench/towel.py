"""The towel's depth front end against the simulator's ground-truth edge graphs.

For every simulated hanging towel in a folder (``garment simulate dataset --kind towel``),
the edges found in its depth image (exact, or through the sensor-noise model) are
compared with the visible hems and folds the simulator traced: **recall** is the share
of ground-truth edge length within ``tolerance`` pixels of a found edge, **precision**
the share of found edge length within ``tolerance`` of a true one. Time per frame is
measured stage by stage.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from garment_perception.errors import GarmentPerceptionError
from garment_perception.imaging import read_image
from garment_perception.towel.edges import EdgeParameters, detect_towel_edges
from garment_perception.towel.graph import read_edge_graph

__all__ = ["sample_polylines", "edge_agreement", "run_edge_benchmark"]


def sample_polylines(polylines, step: float = 2.0) -> np.ndarray:
    """Points every ``step`` pixels along polylines, shape (N, 2)."""
    out = []
    for p in polylines:
        for a, b in zip(p[:-1], p[1:], strict=True):
            n = max(int(np.hypot(*(b - a)) / step), 1)
            out.append(a + (b - a) * np.linspace(0.0, 1.0, n + 1)[:, None])
    return np.vstack(out) if out else np.zeros((0, 2))


def edge_agreement(found, truth, *, tolerance: float = 5.0) -> tuple[float, float]:
    """Recall and precision of found edges against true ones, by length.

    Parameters
    ----------
    found, truth : sequence of ndarray of shape (K, 2)
        Polylines in pixels.
    tolerance : float
        Pixels.

    Returns
    -------
    recall, precision : float
        In [0, 1]; 0 where a side has no edges.

    Examples
    --------
    >>> line = [np.array([[0.0, 0.0], [0.0, 100.0]])]
    >>> edge_agreement(line, line)
    (1.0, 1.0)
    """
    f, t = sample_polylines(found), sample_polylines(truth)
    if not len(f) or not len(t):
        return 0.0, 0.0
    recall = float((cKDTree(f).query(t)[0] <= tolerance).mean())
    precision = float((cKDTree(t).query(f)[0] <= tolerance).mean())
    return recall, precision


def run_edge_benchmark(folder, *, noisy: bool = False, tolerance: float = 5.0,
                       params: EdgeParameters | None = None) -> dict:
    """Score the depth front end on a folder of simulated hanging towels.

    Parameters
    ----------
    folder : str or path-like
        Sample folders, each with ``depth_mm.png``, ``depth_noisy_mm.png`` and
        ``edge_graph.json``.
    noisy : bool
        Use the depth through the sensor-noise model.
    tolerance : float
        Pixels, for :func:`edge_agreement`.

    Returns
    -------
    dict
        ``n``, ``recall``, ``precision`` (means over towels), ``ms_per_frame`` (median),
        ``ms_per_stage`` (medians), ``per_towel`` and ``failures``.
    """
    rows, failures, timings = [], [], []
    for sample in sorted(p for p in Path(folder).iterdir() if p.is_dir()):
        try:
            truth = read_edge_graph(sample / "edge_graph.json")
            depth = read_image(sample / ("depth_noisy_mm.png" if noisy else "depth_mm.png"))
            found = detect_towel_edges(depth, grasp_pixel=truth.grasp_pixel, params=params)
        except (GarmentPerceptionError, OSError) as exc:
            failures.append({"sample": sample.name, "error": str(exc)})
            continue
        recall, precision = edge_agreement([e.polyline for e in found.graph.edges],
                                           [e.polyline for e in truth.edges],
                                           tolerance=tolerance)
        rows.append({"sample": sample.name, "recall": recall, "precision": precision,
                     "edges_found": len(found.graph.edges), "edges_true": len(truth.edges)})
        timings.append(found.seconds)
    stages = list(timings[0]) if timings else []
    return {
        "n": len(rows), "noisy": noisy, "tolerance_px": tolerance,
        "recall": float(np.mean([r["recall"] for r in rows])) if rows else 0.0,
        "precision": float(np.mean([r["precision"] for r in rows])) if rows else 0.0,
        "ms_per_frame": 1000 * float(np.median([t["total"] for t in timings]))
        if timings else 0.0,
        "ms_per_stage": {k: 1000 * float(np.median([t[k] for t in timings])) for k in stages},
        "per_towel": rows, "failures": failures,
    }

"""Picture: one layered towel from noisy depth, near and far, the far one with the fixed jump.

Reads one sample of two ``garment simulate dataset --kind towel-layered --layer-gap 0.02``
folders written with different ``--distance`` and draws, side by side, each analysis's
edges by direction category and by towel side (:func:`~garment_perception.draw.draw_towel`,
cropped to the towel): near, far with the fixed 1.5 cm depth jump
(``EdgeParameters(jump_sigmas=None)``), far with the default. Run
``python benchmarks/towel_distance_picture.py NEAR FAR SAMPLE OUT.png`` (BENCHMARKS.md:
``layered16d 1.43 m``, ``2.6 m``, sample ``0004``, ``benchmarks/towel-far-2.6m.png``).
"""

import json
import sys
from pathlib import Path

import cv2
import numpy as np

from garment_perception.draw import draw_towel, save_image
from garment_perception.imaging.io import read_image
from garment_perception.towel import analyse_towel, read_edge_graph
from garment_perception.towel.edges import EdgeParameters


def panel(sample: Path, params, text: str, size: int = 300) -> np.ndarray:
    """Return the edges by category and by side, cropped square to the towel."""
    meta = json.loads((sample / "meta.json").read_text())
    depth = read_image(sample / "depth_noisy_mm.png")
    a = analyse_towel(depth, np.asarray(meta["camera"]["K"]),
                      read_edge_graph(sample / "edge_graph.json").grasp_pixel,
                      edge_params=params)
    picture = draw_towel(depth, a)
    h, w = depth.shape
    ys, xs = np.nonzero(a.detection.mask)
    side = max(np.ptp(ys), np.ptp(xs)) + 50
    y0 = max((ys.min() + ys.max() - side) // 2, 0)
    x0 = max((xs.min() + xs.max() - side) // 2, 0)
    tiles = [cv2.resize(picture[y0:y0 + side, x0 + o:x0 + o + side], (size, size),
                        interpolation=cv2.INTER_AREA) for o in (0, w)]
    out = np.hstack(tiles)
    cv2.putText(out, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1,
                cv2.LINE_AA)
    return out


def main(near: str, far: str, sample: str, out: str) -> None:
    """Draw the three analyses side by side into ``out``."""
    fixed = EdgeParameters(jump_sigmas=None)
    save_image(out, np.hstack([panel(Path(near) / sample, None, "near"),
                               panel(Path(far) / sample, fixed, "far, fixed 1.5 cm jump"),
                               panel(Path(far) / sample, None, "far, jump raised (default)")]))


if __name__ == "__main__":
    main(*sys.argv[1:5])

"""Frames per second of the whole live loop (segment, trace, classify, draw), per method."""

from __future__ import annotations

import time

import cv2
import numpy as np

from garment_perception.live.loop import LiveLoop
from garment_perception.recognition.prototypes import PrototypeSet

__all__ = ["run_live_bench"]


def run_live_bench(frames, prototypes: PrototypeSet, *, methods=("idsc", "opencv-sc"),
                   repeats: int = 1) -> dict:
    """Run the live loop over the same frames once per method, in this process.

    Parameters
    ----------
    frames : sequence of (frame, label or None)
        Frames held in memory (so that reading them is not timed) with the true type.
    prototypes : PrototypeSet
        Prototypes; matched with each method in turn.
    methods : sequence of str
        Matching methods to compare.
    repeats : int
        Passes over the frames per method (the best pass counts).

    Returns
    -------
    dict
        Per method: ``fps``, ``ms_per_frame`` and per stage, ``accuracy`` on the
        labelled frames; ``ratio`` (fps of the first method over each other) and the
        frame size. OpenCV runs on one thread, like our kernels.
    """
    frames = list(frames)
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        out = {"n_frames": len(frames), "size": list(np.asarray(frames[0][0]).shape[:2][::-1]),
               "methods": {}}
        for method in methods:
            best = None
            for _ in range(max(1, repeats)):
                loop = LiveLoop(prototypes.with_method(method))
                stages = {"segment": 0.0, "classify": 0.0, "draw": 0.0}
                right = labelled = 0
                t0 = time.perf_counter()
                for frame, label in frames:
                    r = loop.process(frame)
                    t1 = time.perf_counter()
                    loop.draw(frame, r)
                    stages["draw"] += time.perf_counter() - t1
                    for k, v in r.seconds.items():
                        stages[k] += v
                    if label is not None:
                        labelled += 1
                        right += r.label == label
                total = time.perf_counter() - t0
                if best is None or total < best[0]:
                    best = (total, stages, right, labelled)
            total, stages, right, labelled = best
            n = len(frames)
            out["methods"][method] = {
                "fps": n / total, "ms_per_frame": 1e3 * total / n,
                "ms_per_stage": {k: 1e3 * v / n for k, v in stages.items()},
                "accuracy": right / labelled if labelled else None}
        first = out["methods"][methods[0]]["fps"]
        out["ratio"] = {m: first / v["fps"] for m, v in out["methods"].items()}
        return out
    finally:
        cv2.setNumThreads(threads)

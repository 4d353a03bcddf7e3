"""Generate a whole simulated dataset: N samples, a manifest, rejects resimulated.

Sample ``i`` of a dataset with seed ``S`` is simulated from the seed
``S * 1_000_000 + i * 100 + attempt``: the same arguments give the same dataset whatever
the number of jobs, and a rejected attempt (mesh exploded, stretched, or not settled) is
followed by the next attempt's seed. The engine is imported in the worker processes only,
each of which compiles (or loads) the kernels once and reuses them for all its samples.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass
from pathlib import Path

from garment_perception.bench._parallel import parallel_map
from garment_perception.errors import GarmentPerceptionError, SimulationError

__all__ = ["KINDS", "DatasetSummary", "sample_seed", "simulate_sample", "generate_dataset"]

KINDS = ("towel", "lowest-point", "folded")
MANIFEST_COLUMNS = ("file", "label", "split", "scenario", "seed", "rejects", "max_edge_strain",
                    "grip_free_strain", "warmup_s", "simulate_s", "render_s", "reasons")
_warmed = False  # per worker process: kernels loaded


def sample_seed(seed: int, index: int, attempt: int = 0) -> int:
    """Return the simulation seed of sample ``index``, attempt ``attempt``, of dataset ``seed``."""
    return int(seed) * 1_000_000 + int(index) * 100 + int(attempt)


@dataclass(frozen=True)
class DatasetSummary:
    """What :func:`generate_dataset` wrote.

    Attributes
    ----------
    root : Path
        The dataset folder (``manifest.csv`` inside).
    rows : list of dict
        One manifest row per sample written.
    failures : list of dict
        Samples given up after every attempt (index and reasons).
    seconds : float
        Wall-clock time.
    """

    root: Path
    rows: list
    failures: list
    seconds: float

    @property
    def rejects(self) -> int:
        """Attempts rejected by the sanity checks (resimulated)."""
        return sum(int(r["rejects"]) for r in self.rows) + sum(
            len(f["reasons"]) for f in self.failures)


def _simulate(kind, seed, options):
    if kind == "folded":  # exact geometry, no engine
        from garment_perception.sim.flat import simulate_folded

        return simulate_folded(seed, **options)
    from garment_perception.sim import scenarios

    if kind == "towel":
        return scenarios.simulate_towel(seed, **options)
    if kind == "lowest-point":
        return scenarios.simulate_lowest_point(seed, **options)
    raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")


def simulate_sample(kind: str, index: int, *, seed: int, out, attempts: int = 3,
                    options: dict | None = None, folder=None) -> dict:
    """Simulate and write one sample, resimulating with the next seed when rejected.

    Parameters
    ----------
    kind : {"towel", "lowest-point", "folded"}
        Scenario family.
    index : int
        Sample number (its folder is ``out / f"{index:04d}"``).
    seed : int
        Dataset seed.
    out : path-like
        Dataset folder.
    attempts : int
        Simulations tried before giving up on this sample.
    options : dict, optional
        Keyword arguments of the scenario function (for example ``{"variant": "corner"}``);
        ``{"garment": "each"}`` cycles through the garment types by sample index.
    folder : path-like, optional
        Write the sample here instead of ``out / f"{index:04d}"``.

    Returns
    -------
    dict
        The manifest row, or ``{"index", "error", "reasons"}`` when every attempt failed.
    """
    from garment_perception.sim.sample import write_sample

    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    options = dict(options or {})
    if options.get("garment") == "each":  # cycle through the types, sample by sample
        from garment_perception.sim.scene import GARMENTS

        options["garment"] = GARMENTS[index % len(GARMENTS)]
    reasons = []
    for attempt in range(attempts):
        s = sample_seed(seed, index, attempt)
        try:
            scene = _simulate(kind, s, options)
        except SimulationError as exc:
            reasons.append(f"seed {s}: {exc}")
            continue
        name = f"{index:04d}"
        target = Path(folder) if folder is not None else Path(out) / name
        t0 = time.perf_counter()
        meta = write_sample(scene, target, noise_seed=s,
                            extra={"rejects": attempt, "reject_reasons": reasons})
        render_s = time.perf_counter() - t0
        if kind == "lowest-point":
            _write_steps(scene, target)
        return {"file": f"{name}/mask.png", "label": scene.garment,
                "split": "test" if index % 5 == 4 else "train", "scenario": scene.scenario,
                "seed": s, "rejects": attempt, "max_edge_strain": round(scene.max_strain, 4),
                "grip_free_strain": round(scene.grip_free_strain, 4),
                "simulate_s": round(scene.timings.get("simulate", 0.0)
                                    + scene.timings.get("build", 0.0), 2),
                "render_s": round(render_s, 3), "reasons": " | ".join(reasons),
                "meta": meta}
    return {"index": index, "error": reasons[-1] if reasons else "no attempt",
            "reasons": reasons}


def _write_steps(scene, folder):
    """Masks and depth of every single-gripper step of a lowest-point sequence."""
    import cv2
    import numpy as np

    from garment_perception.sim.render import depth_to_millimetres, render

    steps = folder / "steps"
    steps.mkdir(exist_ok=True)
    for k, step in enumerate(scene.steps):
        if "vertices" not in step:
            continue
        cam = step.get("camera", scene.camera)
        r = render(step["vertices"], scene.triangles, cam.K, width=cam.width,
                   height=cam.height, camera_from_world=cam.camera_from_world)
        cv2.imwrite(str(steps / f"{k}_mask.png"), r.mask.astype(np.uint8) * 255)
        cv2.imwrite(str(steps / f"{k}_depth_mm.png"), depth_to_millimetres(r.depth))
        # the state itself, for checks of what a camera makes of it
        np.savez_compressed(steps / f"{k}_vertices.npz",
                            vertices=step["vertices"].astype(np.float32))


def _job(args):
    global _warmed
    kind, index, seed, out, attempts, options = args
    try:
        warmup = 0.0
        if not _warmed and kind != "folded":
            from garment_perception.sim.cloth import warm_up

            warmup = warm_up()
            _warmed = True
        row = simulate_sample(kind, index, seed=seed, out=out, attempts=attempts,
                              options=options)
        row["warmup_s"] = round(warmup, 2)
        return row
    except GarmentPerceptionError as exc:  # a bad sample never stops the batch
        return {"index": index, "error": str(exc), "reasons": [str(exc)]}


def generate_dataset(kind: str, n: int, *, seed: int = 0, out, jobs: int = 1,
                     attempts: int = 3, options: dict | None = None,
                     quiet: bool = False) -> DatasetSummary:
    """Simulate ``n`` samples of one kind into ``out`` and write ``manifest.csv``.

    Parameters
    ----------
    kind : {"towel", "lowest-point", "folded"}
        Scenario family.
    n : int
        Number of samples.
    seed : int
        Dataset seed (see the module docstring).
    out : path-like
        Folder, created if missing; each sample in its own subfolder.
    jobs : int
        Worker processes.
    attempts : int
        Simulations per sample before it is listed as failed.
    options : dict, optional
        Keyword arguments of the scenario function.
    quiet : bool
        No progress bar.

    Returns
    -------
    DatasetSummary
        Rows, failures and time; ``manifest.csv`` and ``summary.json`` are in ``out``.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    tasks = [(kind, i, seed, str(root), attempts, options or {}) for i in range(n)]
    results = parallel_map(_job, tasks, jobs=jobs, label=f"simulate {kind}", quiet=quiet)
    rows = [r for r in results if "error" not in r]
    failures = [r for r in results if "error" in r]
    with (root / "manifest.csv").open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=MANIFEST_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    summary = DatasetSummary(root, rows, failures, time.perf_counter() - t0)
    (root / "summary.json").write_text(json.dumps({
        "kind": kind, "n": n, "seed": seed, "jobs": jobs, "written": len(rows),
        "warmup_s": round(sum(r.get("warmup_s", 0.0) for r in rows), 2),
        "rejects": summary.rejects, "failures": failures,
        "seconds": round(summary.seconds, 1)}, indent=1))
    return summary

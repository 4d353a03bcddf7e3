"""The towel commands: ``garment towel``, ``bench towel``, ``bench towel-edges``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer

from garment_perception.cli.main import _one_line_errors, _write_json, app, bench_app, console
from garment_perception.errors import BadImageError


def _numbers(text: str | None, option: str, count: int, what: str):
    """Read an option's ``count`` comma-separated numbers (``what`` names them)."""
    if text is None:
        return None
    try:
        values = np.array([float(v) for v in text.split(",")], dtype=np.float64)
    except ValueError:
        values = np.array([])
    if len(values) != count:
        raise BadImageError(f"{option} takes {what}, got {text!r}")
    return values


def _mask(image: np.ndarray) -> np.ndarray:
    if image.ndim == 3:  # a mask saved in colour: any channel set
        image = image.max(axis=2)
    return image > 0


@app.command("towel")
@_one_line_errors
def towel_command(
    depth: Path = typer.Argument(..., help="Depth image of a towel hanging from one corner "
                                 "(16-bit PNG in mm, or .npy in metres), or an edge "
                                 "graph (a .json file, or any file with --from-graph)."),
    intrinsics: Path = typer.Option(None, "--intrinsics", help="Camera intrinsics JSON "
                                    "({\"K\": ...} or fx, fy, cx, cy): 3D grasp points."),
    grasp: str = typer.Option(None, help="Where the towel is held, X,Y pixels (default: "
                              "the towel's topmost point)."),
    mask: Path = typer.Option(None, "--mask", help="The towel's mask (an image, nonzero "
                              "= towel), used as given; by default the nearest depth "
                              "band (with --grasp, only as deep as the towel grown "
                              "from it: a wall behind is left out)."),
    up: str = typer.Option(None, "--up", help="The world's up direction in the camera "
                           "frame, X,Y,Z (default: the camera is upright, 0,-1,0); a "
                           "rolled camera's image is read turned upright."),
    from_graph: bool = typer.Option(False, "--from-graph", help="DEPTH is an edge graph "
                                    "(JSON, garment-perception/towel-edge-graph/1; "
                                    "implied by a .json name)."),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
    out: Path = typer.Option(None, help="Write the picture here (towel.png)."),
):
    """Read a hanging towel: edges, layers, which edge is which side, where to grasp."""
    from garment_perception.draw import draw_towel, save_image
    from garment_perception.imaging import read_image
    from garment_perception.imaging.depth import read_intrinsics
    from garment_perception.towel import analyse_edge_graph, analyse_towel, read_edge_graph

    K = read_intrinsics(intrinsics) if intrinsics is not None else None
    from_graph = from_graph or depth.suffix.lower() == ".json"
    if from_graph and (mask is not None or up is not None):
        raise BadImageError("--mask and --up are for a depth image, not for an edge graph")
    if from_graph:
        graph = read_edge_graph(depth)
        if grasp is not None:
            from dataclasses import replace

            graph = replace(graph, grasp_pixel=_numbers(grasp, "--grasp", 2, "X,Y in pixels"))
        image, result = None, analyse_edge_graph(graph, K=K)
    else:
        image = np.load(depth) if depth.suffix == ".npy" else read_image(depth)
        towel = None if mask is None else _mask(read_image(mask))
        result = analyse_towel(image, K, _numbers(grasp, "--grasp", 2, "X,Y in pixels"),
                               mask=towel,
                               up=_numbers(up, "--up", 3, "X,Y,Z in the camera frame"))
    if json_out:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        best = result.topology.best
        first = result.proposals[0] if result.proposals else None
        tie = f", tied with {result.topology.ties}" if result.topology.ties else ""
        where = "none" if first is None else (
            f"{first.kind} at ({first.pixel[0]:.0f}, {first.pixel[1]:.0f})"
            + ("" if first.point is None else
               " = ({:.3f}, {:.3f}, {:.3f}) m".format(*first.point))
            + ("" if first.action == "grasp" else f": {first.action}"))
        models = result.topology.fold_models
        folded = "" if not models else (
            f"; read by folding the unfolded towel {len(models[0].folds)} times "
            f"({len(models)} such foldings, agreement {models[0].agreement:.3f})")
        console.print(f"{len(result.topology.graph.edges)} edges, "
                      f"{len(result.topology.layers)} layers; lower side on the image "
                      f"{best.lower_on}{tie}{folded}; grasp: {where}; "
                      f"{result.seconds['total'] * 1000:.1f} ms (a process's first frame "
                      "also loads the compiled kernels; `garment live` times a running "
                      "loop)", highlight=False)
        for w in result.warnings:
            console.print(f"warning: {w}", highlight=False)
    if out is not None:
        save_image(out, draw_towel(image, result))
        if not json_out:
            console.print(f"wrote {out}")


@bench_app.command("towel")
@_one_line_errors
def bench_towel(
    data: Path = typer.Option(..., "--data", help="Simulated hanging towels "
                              "(`garment simulate dataset --kind towel`)."),
    from_graph: bool = typer.Option(False, "--from-graph", help="Start from the "
                                    "simulator's edge graphs (the report's protocol)."),
    noisy: bool = typer.Option(False, "--noisy", help="Use the depth through the "
                               "sensor-noise model."),
    with_kinds: bool = typer.Option(False, "--with-kinds", help="With --from-graph, "
                                    "keep the graphs' hem and fold labels."),
    repeat: int = typer.Option(3, "--repeat", min=1, help="Passes over the set: each "
                               "frame is timed by its fastest run."),
    fold_model: bool = typer.Option(True, "--fold-model/--no-fold-model", help="Search "
                                    "for a folding of the unfolded towel that shows the "
                                    "edges (off: the report's rules and indicators "
                                    "alone)."),
    fold_model_folds: int = typer.Option(None, "--fold-model-folds", min=0, help="The most "
                                         "folds through the grasp point the search tries "
                                         "(fewer: a faster search; default: "
                                         "TopologyParameters')."),
    fold_model_budget: int = typer.Option(None, "--fold-model-budget", min=0, help="The "
                                          "most sequences of fold lines each search folds "
                                          "(0: no cap; default: TopologyParameters')."),
    jump_sigmas: float = typer.Option(None, "--jump-sigmas", min=0.0, help="From depth: "
                                      "an edge's depth step must be this many times the "
                                      "measured depth noise where that beats the 1.5 cm "
                                      "jump (0: the fixed jump; default: EdgeParameters')."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Topology, corners and grasp proposals against the simulator's ground truth."""
    from garment_perception.bench.towel import run_towel_benchmark
    from garment_perception.towel.edges import EdgeParameters
    from garment_perception.towel.topology import TopologyParameters

    options = {}  # what is not given is the library's default
    if fold_model_folds is not None:
        options["fold_model_folds"] = fold_model_folds
    if fold_model_budget is not None:
        options["fold_model_budget"] = fold_model_budget or None  # 0: no cap
    edges = EdgeParameters() if jump_sigmas is None else \
        EdgeParameters(jump_sigmas=jump_sigmas or None)  # 0: the fixed jump
    r = run_towel_benchmark(data, from_graph=from_graph, noisy=noisy, with_kinds=with_kinds,
                            repeat=repeat, params=TopologyParameters(fold_model=fold_model,
                                                                     **options),
                            edge_params=edges)
    source = ("edge graphs" + (" with hem and fold labels" if r["with_kinds"] else "")
              if from_graph else f"{'noisy' if noisy else 'exact'} depth")
    stages = ", ".join(f"{k} {v:.1f}" for k, v in r["ms_per_stage"].items() if k != "total")
    err = "-" if r["corner_error_px"] is None else \
        f"{r['corner_error_px']:.1f} px / {r['corner_error_cm']:.1f} cm"
    kinds = ", ".join(f"as {k} {hit}/{n}" for k, (n, hit) in
                      r["grasp_success_by_kind"].items())
    layers = f"; layers placed on their true halves {r['arrangement_correct']}/" \
        f"{r['arrangement_scored']}; whole configuration right (the report's reading) " \
        f"{r['configuration_correct']}/{r['n']}" if "arrangement_scored" in r else ""
    if "by_folds" in r:
        layers += " (by folds: " + ", ".join(
            f"{k}: {c.get('configuration_correct', c['topology_correct'])}/{c['n']}"
            for k, c in r["by_folds"].items()) + ")"
    grasps = f"no depth images: corners and grasps not scored{layers}" \
        if r["grasp_success_rate"] is None else \
        (f"corner error {err} ({100 * r['corners_found']:.0f}% of visible neighbours "
         f"found); first grasp within 5 cm {100 * r['grasp_success_rate']:.1f}% ({kinds}; "
         f"some proposal within 5 cm {100 * r['grasp_any_rate']:.1f}%, a neighbour in "
         f"view {100 * r['neighbour_visible_rate']:.1f}%)")
    baseline = "" if r["ratio_to_baseline"] is None else \
        (f"; {r['ratio_to_baseline']:.1f} times OpenCV's blur, Canny and Hough on the frame, "
         f"{r['baseline_ms_per_frame']:.2f} ms, {r['ratio_to_baseline_p95']:.1f} times at the "
         f"95th percentile, {r['ratio_to_baseline_max']:.1f} at the slowest")
    raised = f"; the noise raised the depth step for an edge on {r['jump_raised']} of " \
        f"{r['n']} frames" if r["jump_raised"] else ""
    premise = "" if r["lowest_is_corner"] is None else \
        (f" (of the {r['lowest_is_corner']} whose lowest point is the opposite corner, "
         f"{r['topology_correct_lowest_is_corner']})")
    console.print(f"{r['n']} towels from {source}: sides at the lowest point right "
                  f"{r['topology_correct']}/{r['n']}{premise} ({r['ties']} ties), "
                  "all chains at G "
                  f"and L right {r['strict_correct']}/{r['n']} ({r['edges_correct']} "
                  "with a fold read as the upper side allowed), chains at G "
                  f"{100 * r['grasp_chain_rate']:.1f}%; {grasps}; "
                  f"{r['ms_per_frame']:.1f} ms per frame ({stages} ms{baseline}; 95th "
                  f"percentile {r['ms_per_frame_p95']:.1f}, slowest "
                  f"{r['ms_per_frame_max']:.1f}); {len(r['skipped'])} skipped, "
                  f"{len(r['failures'])} failed{raised}",
                  highlight=False)
    for f in r["failures"]:
        console.print(f"  failed {f['sample']}: {f['error']}", highlight=False)
    _write_json(json_out, r)


@bench_app.command("towel-edges")
@_one_line_errors
def bench_towel_edges(
    data: Path = typer.Option(..., "--data", help="Simulated hanging towels "
                              "(`garment simulate dataset --kind towel`)."),
    noisy: bool = typer.Option(False, "--noisy", help="Use the depth through the "
                               "sensor-noise model."),
    tolerance: float = typer.Option(5.0, help="Pixels within which an edge agrees."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Score the depth front end's edges against the simulator's edge graphs."""
    from garment_perception.bench.towel import run_edge_benchmark

    r = run_edge_benchmark(data, noisy=noisy, tolerance=tolerance)
    stages = ", ".join(f"{k} {v:.1f}" for k, v in r["ms_per_stage"].items() if k != "total")
    console.print(f"{r['n']} towels ({'noisy' if noisy else 'exact'} depth): edge recall "
                  f"{100 * r['recall']:.1f}%, precision {100 * r['precision']:.1f}% within "
                  f"{tolerance:g} px; {r['ms_per_frame']:.1f} ms per frame ({stages} ms); "
                  f"{len(r['failures'])} failed", highlight=False)
    _write_json(json_out, r)

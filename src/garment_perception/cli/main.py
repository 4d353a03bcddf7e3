"""The ``garment`` command: matching, benchmarks and the demo.

Every library error becomes one line on stderr and exit code 1; usage errors exit 2.
"""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from garment_perception import __version__
from garment_perception.errors import GarmentPerceptionError

app = typer.Typer(help="Perception for laundry robots.", no_args_is_help=True,
                  add_completion=False, pretty_exceptions_enable=False)
bench_app = typer.Typer(help="Accuracy and speed benchmarks (print a table, write JSON).",
                        no_args_is_help=True)
app.add_typer(bench_app, name="bench")
simulate_app = typer.Typer(
    help="Simulated cloth with exact ground truth (needs the \\[sim] extra).",
    no_args_is_help=True)
app.add_typer(simulate_app, name="simulate")

console = Console()
err_console = Console(stderr=True)

METHOD_HELP = "idsc | sc | opencv-sc"


def _one_line_errors(func):
    """Turn the library's errors (and bad option values) into one line and exit code 1."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except (GarmentPerceptionError, ValueError, OSError) as exc:
            # escaped: a message may hold brackets ("garment-perception[sim]")
            err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False,
                              soft_wrap=True)
            raise typer.Exit(1) from None

    return wrapper


def _write_json(path: Path | None, payload: dict) -> None:
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
    console.print(f"wrote {path}")


def _version(value: bool):
    if value:
        console.print(f"garment-perception {__version__}")
        raise typer.Exit()


@app.callback()
def main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                      help="Print the version and exit.")):
    """Perception for laundry robots."""


@bench_app.command("retrieval")
@_one_line_errors
def bench_retrieval(
    data: Path = typer.Option(..., "--data", help="Folder of images with a manifest.csv."),
    method: str = typer.Option("idsc", help=METHOD_HELP),
    classes: int = typer.Option(None, help="Keep the first N labels in sorted order."),
    points: int = typer.Option(100, help="Sample points per shape."),
    dist_bins: int = typer.Option(5, help="Log-distance bins of the histograms."),
    angle_bins: int = typer.Option(12, help="Angle bins of the histograms (even)."),
    penalty: float = typer.Option(0.3, help="DP cost of an unmatched point."),
    smooth: float = typer.Option(0.0, help="Gaussian smoothing of the outline, pixels."),
    visibility_tolerance: float = typer.Option(
        1.0, help="IDSC: pixels a sight line may spend outside the outline (0: exact)."),
    jobs: int = typer.Option(None, help="Worker processes (default: all cores)."),
    label_column: str = typer.Option(None, help="Manifest column of the labels."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
    quiet: bool = typer.Option(False, help="No progress bars."),
):
    """Match every shape against every other: bull's-eye and top-k counts."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.bench.retrieval import run_retrieval

    result = run_retrieval(data, method=method, n_points=points, classes=classes,
                           label_column=label_column, jobs=jobs or default_jobs(),
                           penalty=penalty, n_dist=dist_bins, n_theta=angle_bins,
                           smooth=smooth, visibility_tolerance=visibility_tolerance,
                           quiet=quiet)
    table = Table(title=f"retrieval: {result.dataset}, {result.method}")
    for col in ("shapes", "classes", "bull's-eye", "top-k (sum)", "ms/match", "seconds"):
        table.add_column(col, justify="right")
    table.add_row(str(result.n_queries), str(result.n_classes), f"{100 * result.bullseye:.2f}%",
                  f"{result.top_k} ({sum(result.top_k)})", f"{result.ms_per_match:.3f}",
                  f"{result.seconds:.1f}")
    console.print(table)
    for f in result.failures:
        err_console.print(f"skipped {f['file']}: {escape(f['error'])}", highlight=False)
    _write_json(json_out, result.to_dict())


@bench_app.command("speed")
@_one_line_errors
def bench_speed(
    points: int = typer.Option(100, help="Sample points per contour."),
    data: Path = typer.Option(None, help="Dataset folder (default: generated silhouettes)."),
    contours: int = typer.Option(12, help="Number of contours (all ordered pairs match)."),
    seconds: float = typer.Option(2.0, help="Time each method at least this long."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Milliseconds per match of idsc, sc and opencv-sc on the same contours."""
    from garment_perception.bench.speed import run_speed

    result = run_speed(points=points, data=data, n_contours=contours, min_seconds=seconds)
    table = Table(title=f"speed at {points} points ({result.n_contours} contours)")
    for col in ("method", "ms/match", "ms/describe", "ms end to end", "matches timed"):
        table.add_column(col, justify="right")
    for m, ms in result.ms_per_match.items():
        table.add_row(m, f"{ms:.3f}", f"{result.ms_per_describe[m]:.3f}",
                      f"{result.ms_end_to_end[m]:.3f}", str(result.n_matches[m]))
    console.print(table)
    console.print(f"opencv-sc / idsc per match: {result.ratio_opencv_sc_over_idsc:.1f}x")
    _write_json(json_out, result.to_dict())


@bench_app.command("simulated")
@_one_line_errors
def bench_simulated(
    data: Path = typer.Option(..., help="A folder written by garment simulate dataset."),
    json_out: Path = typer.Option(None, "--json", help="Write the summary here."),
    montage_out: Path = typer.Option(None, "--montage", help="Write a montage PNG here."),
    image: str = typer.Option("viz.png", help="Sample image to tile (viz.png, mask.png...)."),
):
    """Cost per sample, rejects, edge strain and layers of a simulated dataset."""
    from garment_perception.bench.simulation import (
        lowest_point_table,
        montage,
        summarise_dataset,
    )

    result = summarise_dataset(data)
    if "lowest-point" in result["scenarios"]:
        result["lowest_point"] = lowest_point_table(data)
    table = Table(title=f"simulated dataset {data} ({result['n']} samples)")
    table.add_column("measure")
    table.add_column("value", justify="right")
    for key in ("wall_s", "jobs", "rejects", "failures", "kernel_load_s_per_process",
                "build_s", "simulate_s", "render_s", "max_edge_strain", "grip_free_strain",
                "layers_p99", "landmarks_visible", "scenarios", "labels"):
        table.add_row(key, str(result[key]))
    console.print(table)
    for row in result.get("lowest_point", []):
        console.print(f"{row['sample']} {row['garment']:>10}: hanging length per step "
                      f"{row['lengths']} m", highlight=False)
    if montage_out is not None:
        console.print(f"wrote {montage(data, montage_out, image=image)}")
    _write_json(json_out, result)


@app.command("match")
@_one_line_errors
def match_command(
    a: Path = typer.Argument(..., help="First silhouette image."),
    b: Path = typer.Argument(..., help="Second silhouette image."),
    method: str = typer.Option("idsc", help=METHOD_HELP),
    points: int = typer.Option(100, help="Sample points per shape."),
    polarity: str = typer.Option("auto", help="auto | bright | dark (the shape's tone)."),
    blobs: str = typer.Option("dominant", help="dominant | largest | single."),
    out: Path = typer.Option(None, help="Write a picture of the correspondences here."),
):
    """Match two silhouettes: print the cost, optionally draw the correspondences."""
    from garment_perception.draw import draw_match, save_image
    from garment_perception.imaging import contour_from_image
    from garment_perception.shape import match

    ca = contour_from_image(a, polarity=polarity, blobs=blobs)
    cb = contour_from_image(b, polarity=polarity, blobs=blobs)
    result = match(ca, cb, method=method, n_points=points)
    flip = " (mirrored)" if result.mirrored else ""
    console.print(f"{method} cost {result.cost:.6f}{flip}", highlight=False)
    if out is not None:
        save_image(out, draw_match(result))
        console.print(f"wrote {out}")


@app.command("synthetic")
@_one_line_errors
def synthetic(
    out: Path = typer.Option(..., help="Folder to write the PNGs and manifest.csv into."),
    per_class: int = typer.Option(20, help="Silhouettes per garment type."),
    seed: int = typer.Option(0, help="Seed; the same seed writes the same images."),
    size: int = typer.Option(160, help="Image side in pixels."),
):
    """Write generated garment silhouettes (articulated sleeves and legs) with a manifest."""
    from garment_perception.datasets.synthetic import write_synthetic_dataset

    if per_class < 1 or size < 32:
        raise ValueError(f"need --per-class >= 1 and --size >= 32, got {per_class}, {size}")
    data = write_synthetic_dataset(out, per_class=per_class, seed=seed, size=size)
    console.print(f"wrote {len(data)} silhouettes of {len(set(data.labels))} types to {out}")


@app.command("demo")
@_one_line_errors
def demo(
    out: Path = typer.Option(Path("demo-output"), help="Folder for the demo's files."),
    jobs: int = typer.Option(None, help="Worker processes (default: all cores)."),
):
    """Generate silhouettes; match, retrieve, classify; live loop; folds; parse parts."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.bench.retrieval import run_retrieval
    from garment_perception.datasets.synthetic import write_synthetic_dataset
    from garment_perception.draw import draw_match, save_image
    from garment_perception.imaging import contour_from_image
    from garment_perception.shape import match

    shapes = out / "shapes"
    data = write_synthetic_dataset(shapes, per_class=8, seed=0)
    console.print(f"generated {len(data)} silhouettes of {len(set(data.labels))} garment "
                  f"types in {shapes}")
    first, second = shapes / "longsleeve-00.png", shapes / "longsleeve-03.png"
    other = shapes / "trousers-00.png"
    ca, cb, cc = (contour_from_image(p) for p in (first, second, other))
    for method in ("idsc", "sc"):
        same, diff = match(ca, cb, method=method), match(ca, cc, method=method)
        console.print(f"{method:>4}: long-sleeve vs long-sleeve {same.cost:.4f}, "
                      f"long-sleeve vs trousers {diff.cost:.4f}", highlight=False)
        if method == "idsc":
            picture = save_image(out / "match.png", draw_match(same))
    table = Table(title="retrieval on the generated silhouettes")
    for col in ("method", "bull's-eye", "top-1..10 (sum)", "ms/match"):
        table.add_column(col, justify="right")
    for method in ("idsc", "sc"):
        r = run_retrieval(shapes, method=method, jobs=jobs or default_jobs(), quiet=True)
        table.add_row(method, f"{100 * r.bullseye:.1f}%", f"{r.top_k} ({sum(r.top_k)})",
                      f"{r.ms_per_match:.3f}")
        _write_json(out / f"retrieval-{method}.json", r.to_dict())
    console.print(table)
    console.print(f"picture of the correspondences: {picture}")
    _demo_recognition(data, out)
    _demo_folding(out)
    _demo_grammar(out)
    _demo_towel(out)


def _demo_recognition(data, out: Path) -> None:
    """Classify the generated silhouettes with the shipped prototypes; run the live loop."""
    from garment_perception.draw import draw_classification, save_image
    from garment_perception.imaging import binary_mask, read_image
    from garment_perception.live import LiveLoop
    from garment_perception.live.synthetic import synthetic_stream
    from garment_perception.recognition import classify, default_prototypes

    protos = default_prototypes("flat")
    right = n = 0
    for path, label in zip(data.paths, data.labels, strict=True):
        if label not in protos.types:  # the generated towels have no prototype
            continue
        n += 1
        mask = binary_mask(read_image(path))
        result = classify(mask, protos)
        right += result.label == label
        if path.name == "trousers-01.png":
            save_image(out / "classified.png", draw_classification(mask, result, mask=mask))
    console.print(f"recognition with the shipped flat prototypes ({len(protos)} outlines from "
                  f"real photos): {right} of {n} generated silhouettes right; "
                  f"overlay {out / 'classified.png'}", highlight=False)
    loop = LiveLoop(protos)
    frames = [f for f, _ in synthetic_stream(70)]
    t0 = time.perf_counter()
    answers = [loop.process(f).label for f in frames]
    fps = len(frames) / (time.perf_counter() - t0)
    console.print(f"live loop on a generated 640x480 stream: {fps:.0f} frames per second, "
                  f"{sum(a is not None for a in answers)} of {len(frames)} frames answered",
                  highlight=False)



def _one_sample(kind: str, seed: int, out: Path, options: dict) -> None:
    from garment_perception.sim.dataset import simulate_sample

    row = simulate_sample(kind, 0, seed=seed, out=out, attempts=1, options=options,
                          folder=out)
    if "error" in row:
        raise GarmentPerceptionError(row["error"])
    meta = row["meta"]
    folder = out
    console.print(f"{meta['scenario']} {meta['garment']}: max edge strain "
                  f"{100 * meta['max_edge_strain']:.1f} %, simulated in {row['simulate_s']} s; "
                  f"wrote {folder}", highlight=False)


@simulate_app.command("towel")
@_one_line_errors
def simulate_towel_command(
    out: Path = typer.Option(Path("towel-sample"), help="Folder for the sample."),
    seed: int = typer.Option(0, help="Seed of size, material, grasp and camera."),
    variant: str = typer.Option(None, help="corner | regrasp (default: drawn)."),
):
    """One towel hanging from a gripper: depth, RGB, mask, ground truth, edge graph."""
    _one_sample("towel", seed, out, {"variant": variant} if variant else {})


@simulate_app.command("lowest-point")
@_one_line_errors
def simulate_lowest_point_command(
    out: Path = typer.Option(Path("lowest-point-sample"), help="Folder for the sample."),
    seed: int = typer.Option(0, help="Seed of the garment, material and first grasp."),
    garment: str = typer.Option(None, help="tshirt | longsleeve | trousers | shorts | skirt."),
):
    """One garment through the lowest-point regrasp sequence, every step recorded."""
    _one_sample("lowest-point", seed, out, {"garment": garment} if garment else {})


@simulate_app.command("folded")
@_one_line_errors
def simulate_folded_command(
    out: Path = typer.Option(Path("folded-sample"), help="Folder for the sample."),
    seed: int = typer.Option(0, help="Seed of the garment, fold axes and camera."),
    garment: str = typer.Option(None, help="towel or a garment type (default: drawn)."),
    folds: int = typer.Option(None, help="1 or 2 (default: drawn)."),
):
    """One garment lying on a table, folded once or twice, seen from above."""
    options = {k: v for k, v in (("garment", garment), ("folds", folds)) if v is not None}
    _one_sample("folded", seed, out, options)


@simulate_app.command("dataset")
@_one_line_errors
def simulate_dataset_command(
    kind: str = typer.Option(..., help="towel | lowest-point | folded | towel-layered "
                             "(towels hanging as flat folded layers: edge graphs, and "
                             "depth images with --layer-gap; no physics)."),
    n: int = typer.Option(..., help="Number of samples."),
    out: Path = typer.Option(..., help="Dataset folder (manifest.csv goes here)."),
    seed: int = typer.Option(0, help="Dataset seed; the same seed writes the same data."),
    jobs: int = typer.Option(None, help="Worker processes (default: all cores)."),
    attempts: int = typer.Option(3, help="Simulations per sample before giving up on it."),
    garment: str = typer.Option(None, help="lowest-point / folded: a garment type, or "
                                "'each' to cycle through the types (default: drawn)."),
    variant: str = typer.Option(None, help="towel: corner | regrasp (default: drawn)."),
    layer_gap: float = typer.Option(None, help="towel-layered: also render depth images, "
                                    "each layer this many metres behind the one in front "
                                    "(default: edge graphs only)."),
    distance: float = typer.Option(None, help="towel-layered: metres from the camera to "
                                   "the towel (default about 1.43, 400 px per metre)."),
):
    """Simulate N samples with a progress bar; write manifest.csv and summary.json."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.sim.dataset import generate_dataset

    for name, value in (("--layer-gap", layer_gap), ("--distance", distance)):
        if value is not None and kind != "towel-layered":
            raise ValueError(f"{name} is for --kind towel-layered, not {kind!r}")
    if kind == "towel-layered":
        from garment_perception.sim.layered import write_layered_towels

        rows = write_layered_towels(out, n, seed=seed, layer_gap=layer_gap,
                                    distance=distance)
        folds = [r["params"]["folds"] for r in rows]
        counts = ", ".join(f"{folds.count(k)} with {k} folds" for k in sorted(set(folds)))
        what = "edge graphs" if layer_gap is None else \
            f"edge graphs and depth, layers {100 * layer_gap:g} cm apart"
        if distance is not None:
            what += f", seen from {distance:g} m"
        console.print(f"wrote {len(rows)} layered towels to {out} ({what}; {counts})",
                      highlight=False)
        return
    options = {k: v for k, v in (("garment", garment), ("variant", variant)) if v}
    summary = generate_dataset(kind, n, seed=seed, out=out, jobs=jobs or default_jobs(),
                               attempts=attempts, options=options)
    strains = [float(r["max_edge_strain"]) for r in summary.rows]
    worst = f", max edge strain {100 * max(strains):.1f} %" if strains else ""
    console.print(f"wrote {len(summary.rows)} of {n} samples to {out} in "
                  f"{summary.seconds:.0f} s; {summary.rejects} rejected and resimulated"
                  f"{worst}", highlight=False)
    for f in summary.failures:
        err_console.print(f"failed sample {f['index']}: {escape(f['error'])}", highlight=False)
    if not summary.rows:
        raise typer.Exit(1)


def _each_sample(samples: list, action) -> int:
    """Run ``action`` on each sample folder; print a line for each that fails, count them."""
    failed = 0
    for sample in samples:
        try:
            action(sample)
        except (GarmentPerceptionError, ValueError, OSError) as exc:
            failed += 1
            err_console.print(f"failed {sample.name}: {escape(str(exc))}", highlight=False)
    return failed


@simulate_app.command("retrace")
@_one_line_errors
def simulate_retrace_command(
    data: Path = typer.Argument(..., help="A towel dataset folder (or one sample)."),
):
    """Trace the towel samples' edge graphs and landmark visibility again (no physics)."""
    from garment_perception.sim.sample import retrace_sample

    samples = [data] if (data / "gt.npz").is_file() else \
        sorted(p for p in data.iterdir() if (p / "edge_graph.json").is_file())
    if not samples:
        raise GarmentPerceptionError(f"no towel samples (edge_graph.json) in {data}")
    failed = _each_sample(samples, retrace_sample)
    console.print(f"retraced {len(samples) - failed} of {len(samples)} towel samples in "
                  f"{data}", highlight=False)
    if failed:
        raise typer.Exit(1)


@simulate_app.command("reshoot")
@_one_line_errors
def simulate_reshoot_command(
    data: Path = typer.Argument(..., help="A towel dataset folder."),
    out: Path = typer.Option(..., help="Folder for the new samples (same names)."),
    back: float = typer.Option(0.0, help="Metres to move the camera away from the held "
                               "corner along its line of sight (negative: closer)."),
    rise: float = typer.Option(0.0, help="Then metres to raise it, turned to look down at "
                               "the held corner."),
):
    """Render the towel samples again from a camera moved elsewhere (no physics)."""
    from garment_perception.sim.sample import reshoot_sample

    samples = sorted(p for p in data.iterdir() if (p / "gt.npz").is_file()
                     and (p / "edge_graph.json").is_file()) if data.is_dir() else []
    if not samples:
        raise GarmentPerceptionError(f"no towel samples (edge_graph.json, gt.npz) in {data}")
    failed = _each_sample(samples, lambda sample: reshoot_sample(
        sample, out / sample.name, back=back, rise=rise))
    console.print(f"wrote {len(samples) - failed} of {len(samples)} towel samples to {out}, "
                  f"the camera {back:+g} m along its line of sight and {rise:+g} m up",
                  highlight=False)
    if failed:
        raise typer.Exit(1)


def _demo_folding(out: Path) -> None:
    """Fold each shipped unfolded outline along a seeded random line; detect the folds."""
    from garment_perception.bench.folding import fold_trials, outline_mask, score_axis
    from garment_perception.draw import draw_fold, save_image
    from garment_perception.folding import detect_fold
    from garment_perception.geometry import equivalent_major_axis
    from garment_perception.recognition import default_prototypes

    protos = default_prototypes("folding")
    found_right = 0
    for i, (label, garment) in enumerate(zip(protos.labels, protos.contours, strict=True)):
        trial = fold_trials(garment, 1, seed=i)[0]
        found = detect_fold(trial["outline"], protos)
        d_rho, d_theta = score_axis(found.axis, trial["lines"][0], origin=garment.centroid,
                                    scale=equivalent_major_axis(garment))
        found_right += found.label == label and d_rho <= 0.1 and d_theta <= 5.0
        if i == 0:
            mask, outline = outline_mask(trial["outline"])
            found = detect_fold(outline, protos)
            save_image(out / "fold.png", draw_fold(mask, found,
                                                   prototype=protos.contours[found.prototype]))
    console.print(f"folding: {len(protos)} shipped garment outlines folded virtually, all "
                  f"five types competing: type and axis found for {found_right} of "
                  f"{len(protos)}; picture {out / 'fold.png'}", highlight=False)


def _demo_grammar(out: Path) -> None:
    """Parse the shipped garment outlines into parts; fold their legs and sleeves away."""
    from garment_perception.bench.folding import outline_mask
    from garment_perception.bench.grammar import run_topdown
    from garment_perception.draw import draw_parse, save_image
    from garment_perception.grammar import default_grammar, parse
    from garment_perception.recognition import default_prototypes

    protos = default_prototypes("folding")
    parses = [parse(c) for c in protos.contours]
    right = sum(r.type == label for r, label in zip(parses, protos.labels, strict=True))
    mask, outline = outline_mask(protos.contours[0])
    save_image(out / "parse.png", draw_parse(mask, parse(outline)))
    top = run_topdown(protos.contours, protos.labels, default_grammar())
    med = "-" if top["error_median"] is None else f"{top['error_median']:.3f}"
    console.print(f"grammar: {right} of {len(parses)} shipped outlines parsed to their type "
                  f"({sum(r.complete for r in parses)} completely); {top['n_folds']} legs and "
                  f"sleeves folded away, predicted top-down in "
                  f"{100 * top['hidden_predicted']:.0f}% (median corner error {med} of "
                  f"sqrt(area)); picture {out / 'parse.png'}", highlight=False)


def _demo_towel(out: Path) -> None:
    """Read a generated depth image of a towel hanging by a corner, one corner folded over."""
    from garment_perception.datasets.synthetic import hanging_towel_depth
    from garment_perception.draw import draw_towel, save_image
    from garment_perception.towel import analyse_towel

    depth, K, grasp = hanging_towel_depth()
    result = analyse_towel(depth, K, grasp)
    save_image(out / "towel.png", draw_towel(depth, result))
    first = result.proposals[0]
    console.print(f"towel: {len(result.topology.graph.edges)} edges, "
                  f"{len(result.topology.layers)} layers, lower side on the image "
                  f"{result.topology.best.lower_on}; first grasp: {first.kind} at "
                  f"({first.pixel[0]:.0f}, {first.pixel[1]:.0f}); "
                  f"{1000 * result.seconds['total']:.1f} ms; picture {out / 'towel.png'}",
                  highlight=False)


# the capability commands register themselves on `app` and `bench_app`
from garment_perception.cli import folding as _folding  # noqa: E402, F401
from garment_perception.cli import grammar as _grammar  # noqa: E402, F401
from garment_perception.cli import live as _live  # noqa: E402, F401
from garment_perception.cli import recognition as _recognition  # noqa: E402, F401
from garment_perception.cli import serve as _serve  # noqa: E402, F401
from garment_perception.cli import towel as _towel  # noqa: E402, F401

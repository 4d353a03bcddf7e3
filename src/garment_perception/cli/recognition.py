"""The recognition commands: classify, segment, prototypes build|show, bench recognition."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from garment_perception.cli.main import (
    METHOD_HELP,
    _one_line_errors,
    _write_json,
    app,
    bench_app,
    console,
    err_console,
)

prototypes_app = typer.Typer(help="Prototype sets for garment recognition.",
                             no_args_is_help=True)
app.add_typer(prototypes_app, name="prototypes")

PROTOTYPES_HELP = "A prototype set (.npz), or 'flat' / 'hanging' / 'folding' for the shipped ones."


def _prototypes(spec: str):
    from garment_perception.recognition import default_prototypes, load_prototypes

    shipped = ("flat", "hanging", "folding")
    return default_prototypes(spec) if spec in shipped else load_prototypes(spec)


def _read_mask(path: Path):
    from garment_perception.imaging import read_image

    m = read_image(path)
    return (m if m.ndim == 2 else m[:, :, 0]) > 0


@app.command("classify")
@_one_line_errors
def classify_command(
    image: Path = typer.Argument(..., help="Photo (RGB) or silhouette of the garment."),
    mask: Path = typer.Option(None, help="Garment mask (non-zero = garment); wins over "
                              "segmentation."),
    depth: Path = typer.Option(None, help="Registered depth image (16-bit mm): segments "
                               "with colour and depth together."),
    prototypes: str = typer.Option("flat", help=PROTOTYPES_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
    out: Path = typer.Option(None, help="Write the overlay picture here."),
):
    """Recognise a garment's type from a photo or a mask."""
    import json

    from garment_perception.draw import draw_classification, save_image
    from garment_perception.imaging import read_image
    from garment_perception.imaging.segmentation import rgbd_mask, segment_image
    from garment_perception.recognition import classify

    photo = read_image(image)
    if mask is not None:
        garment = _read_mask(mask)
    elif depth is not None:
        z = read_image(depth)
        garment = rgbd_mask(photo, z) if photo.ndim == 3 else segment_image(z)
    else:
        garment = segment_image(photo)
    result = classify(garment, _prototypes(prototypes))
    if json_out:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        ranking = ", ".join(f"{t} {c:.3f}" for t, c in result.ranking.items())
        cut = "; the garment is cut by the image border" if result.cut_by_border else ""
        console.print(f"{result.label} (cost {result.cost:.3f}; {ranking}){cut}",
                      highlight=False)
    if out is not None:
        save_image(out, draw_classification(photo, result, mask=garment))
        if not json_out:
            console.print(f"wrote {out}")


@app.command("segment")
@_one_line_errors
def segment_command(
    data: Path = typer.Option(..., "--data", help="Folder of photos with a manifest.csv."),
    out: Path = typer.Option(..., help="Folder for the masks, review.csv and sheets."),
    split: str = typer.Option(None, help="Only rows of this split."),
    label_column: str = typer.Option("type", help="Label column; empty labels skipped."),
    jobs: int = typer.Option(None, help="Worker processes (default: all cores)."),
):
    """Segment every photo (GrabCut); write masks, overlay sheets and review.csv to check."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.bench.segmentation import write_masks

    written = write_masks(data, out, split=split, label_column=label_column,
                          jobs=jobs or default_jobs())
    console.print(f"wrote {written['n_masks']} masks and {len(written['sheets'])} overlay "
                  f"sheets to {out}; mark bad masks ok=0 in {written['review']}")
    for f in written["failures"]:
        err_console.print(f"failed {f['file']}: {f['error']}", highlight=False)


@prototypes_app.command("build")
@_one_line_errors
def prototypes_build(
    data: Path = typer.Option(..., "--data", help="Labelled photos or masks (manifest.csv)."),
    out: Path = typer.Option(..., help="Prototype set to write (.npz)."),
    per_class: str = typer.Option("auto", help="Prototypes per type: a number or 'auto' "
                                  "(k-medoids, K by the silhouette width)."),
    split: str = typer.Option("train", help="Rows of this split ('' for all)."),
    label_column: str = typer.Option("type", help="Label column; empty labels skipped."),
    max_per_class: int = typer.Option(100, help="Outlines per type clustered."),
    k_max: int = typer.Option(6, help="Largest K tried by 'auto'."),
    method: str = typer.Option("idsc", help="idsc | sc"),
    masks: Path = typer.Option(None, help="Reviewed masks (from `garment segment`)."),
    seed: int = typer.Option(0, help="Seed of the draw and of k-medoids."),
    jobs: int = typer.Option(None, help="Worker processes (default: all cores)."),
    sheet: Path = typer.Option(None, help="Also draw the prototypes as thumbnails here."),
    random: bool = typer.Option(False, "--random", help="Draw the prototypes at random "
                                "(the baseline), --per-class of them."),
):
    """Choose prototypes per type from labelled data and save them."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.bench.recognition import build_prototype_set

    k = per_class if per_class == "auto" else int(per_class)
    protos = build_prototype_set(data, split=split or None, label_column=label_column,
                                 per_class=k, k_max=k_max, max_per_class=max_per_class,
                                 method=method, seed=seed, jobs=jobs or default_jobs(),
                                 masks=masks, random=random)
    protos.save(out)
    table = Table(title=f"{len(protos)} prototypes ({method})")
    for col in ("type", "K", "outlines clustered", "silhouette width by K"):
        table.add_column(col)
    for label, row in protos.info["types"].items():
        widths = ", ".join(f"{kk}: {w:.3f}" for kk, w in row["silhouette"].items())
        table.add_row(label, str(row["k"]), str(row["n_clustered"]), widths or "-")
    console.print(table)
    console.print(f"unknown above cost {protos.threshold:.4f}; wrote {out}")
    if sheet is not None:
        _draw_prototypes(protos, sheet)


@prototypes_app.command("show")
@_one_line_errors
def prototypes_show(
    prototypes: str = typer.Argument("flat", help=PROTOTYPES_HELP),
    out: Path = typer.Option(None, help="Draw the prototypes as thumbnails here."),
):
    """List a prototype set (and draw it)."""
    protos = _prototypes(prototypes)
    for label in protos.types:
        n = sum(lab == label for lab in protos.labels)
        console.print(f"{label}: {n} prototypes", highlight=False)
    console.print(f"method {protos.method}, {protos.n_points} points, unknown above "
                  f"{protos.threshold:.4f}", highlight=False)
    if out is not None:
        _draw_prototypes(protos, out)


def _draw_prototypes(protos, path: Path) -> None:
    from garment_perception.draw import draw_contour_sheet, save_image

    save_image(path, draw_contour_sheet(protos.contours, protos.labels))
    console.print(f"wrote {path}")


@bench_app.command("recognition")
@_one_line_errors
def bench_recognition(
    data: Path = typer.Option(..., "--data", help="Labelled photos (manifest.csv)."),
    prototypes: str = typer.Option("flat", help=PROTOTYPES_HELP),
    split: str = typer.Option("validation", help="Rows of this split ('' for all)."),
    label_column: str = typer.Option("type", help="Label column; empty labels skipped."),
    method: str = typer.Option(None, help=METHOD_HELP + " (default: the set's)."),
    masks_given: Path = typer.Option(None, help="Reviewed masks (from `garment segment`) "
                                     "instead of segmenting the photos."),
    jobs: int = typer.Option(None, help="Worker processes (default: all cores)."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
    confusion: Path = typer.Option(None, help="Draw the confusion matrix here (PNG)."),
):
    """Classify every labelled photo: accuracy, recall per type, confusion, time per image."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.bench.recognition import run_recognition
    from garment_perception.draw import draw_confusion, save_image

    r = run_recognition(data, _prototypes(prototypes), split=split or None,
                        label_column=label_column, method=method, masks=masks_given,
                        jobs=jobs or default_jobs())
    table = Table(title=f"recognition, {r['method']}, {r['n_images']} images")
    table.add_column("type")
    table.add_column("recall", justify="right")
    for label, rec in r["per_class_recall"].items():
        table.add_row(label, "-" if rec is None else f"{100 * rec:.1f}%")
    console.print(table)
    console.print(f"accuracy {100 * r['accuracy']:.1f}% ({100 * r['accuracy_forced']:.1f}% "
                  f"ignoring 'unknown', {r['n_unknown']} unknown); {r['ms_per_image']:.0f} ms "
                  f"per image ({r['ms_segment']:.0f} segmentation + {r['ms_classify']:.0f} "
                  f"classification)", highlight=False)
    for f in r["failures"]:
        err_console.print(f"failed {f['file']}: {f['error']}", highlight=False)
    if confusion is not None:
        save_image(confusion, draw_confusion(
            r["confusion"]["matrix"], r["confusion"]["labels"],
            title=f"{r['method']}: accuracy {100 * r['accuracy']:.1f}% on {r['n_images']}"))
        console.print(f"wrote {confusion}")
    _write_json(json_out, r)


@bench_app.command("hanging")
@_one_line_errors
def bench_hanging(
    data: list[Path] = typer.Option(..., "--data", help="Simulated lowest-point datasets "
                                    "(repeat the option for several)."),
    method: str = typer.Option("idsc", help=METHOD_HELP),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Hanging garments (simulated): leave-one-out recognition and the regrasp strategy."""
    from garment_perception.bench.hanging import run_hanging_benchmark

    r = run_hanging_benchmark(data, method=method)
    table = Table(title=f"hanging garments, {r['n_samples']} sequences, {method}")
    for col in ("sample", "garment", "strategy", "simulator", "L measured / true (m)"):
        table.add_column(col)
    for run in r["strategy"]:
        if "error" in run or "skipped" in run:
            table.add_row(run["sample"], run["garment"], run.get("error", run.get("skipped")),
                          "", "")
            continue
        lengths = " ".join(f"{a:.2f}/{b:.2f}" for a, b in zip(run["length_measured"],
                                                           run["length_true"], strict=False))
        table.add_row(run["sample"], run["garment"], " ".join(d.split("-")[0] for d in
                                                              run["decisions"]),
                      " ".join(d.split("-")[0] for d in run["simulator"]), lengths)
    console.print(table)
    recall = ", ".join(f"{t} {100 * v:.0f}%" for t, v in r["per_class_recall"].items())
    agreement = ("no sequence with per-step cameras" if r["strategy_agreement"] is None
                 else f"{100 * r['strategy_agreement']:.0f}% of the sequences read")
    console.print(f"recognition (leave one out) {100 * r['accuracy']:.1f}% ({recall}); "
                  f"strategy agrees with the simulator in {agreement}", highlight=False)
    _write_json(json_out, r)


@bench_app.command("segmentation")
@_one_line_errors
def bench_segmentation(
    data: Path = typer.Option(..., "--data", help="Photos with annotated polygon masks "
                              "(manifest.csv with rgb and polygon_mask columns)."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Mask quality: IoU of our segmentation against annotated garment polygons."""
    from garment_perception.bench.segmentation import polygon_mask_iou

    r = polygon_mask_iou(data)
    for row in r["images"]:
        console.print(f"{row['file']}: IoU {row['iou']:.3f} ({row['seconds']:.2f} s)",
                      highlight=False)
    console.print(f"mean IoU {r['mean_iou']:.3f}", highlight=False)
    _write_json(json_out, r)

"""The grammar commands: parse (one picture), grammar train, bench grammar[-ctu|-topdown]."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.table import Table

from garment_perception.cli.main import _one_line_errors, _write_json, app, bench_app, console

grammar_app = typer.Typer(help="Train and inspect the And-Or garment grammar.",
                          no_args_is_help=True)
app.add_typer(grammar_app, name="grammar")

GRAMMAR_HELP = "A grammar JSON (from `garment grammar train`), or 'default' for the shipped one."


def _grammar(spec: str):
    from garment_perception.grammar import default_grammar, load_grammar

    return default_grammar() if spec == "default" else load_grammar(spec)


def _params(orientation: str, ranges: str = "learned"):
    from garment_perception.grammar import ParseParameters

    return ParseParameters(orientation=orientation, ranges=ranges)


@grammar_app.command("train")
@_one_line_errors
def grammar_train(
    data: Path = typer.Option(..., "--data", help="Labelled photo or mask folder "
                              "(manifest.csv)."),
    out: Path = typer.Option(..., "--out", help="Write the trained grammar (JSON) here."),
    split: str = typer.Option("train", help="Manifest split to learn from."),
    label_column: str = typer.Option("type", help="Manifest column holding the type."),
    per_class: int = typer.Option(100, help="At most this many images per type (seeded)."),
    seed: int = typer.Option(0, help="Seeds the draw of images."),
    orientation: str = typer.Option("upright", help="upright | any"),
    jobs: int = typer.Option(None, help="Worker processes for segmentation."),
):
    """Learn the attribute ranges, nearest-neighbour samples and mean shapes."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.bench.recognition import dataset_contours
    from garment_perception.grammar import save_grammar, train_grammar

    d = dataset_contours(data, split=split or None, label_column=label_column,
                         limit_per_class=per_class, seed=seed, jobs=jobs or default_jobs())
    pairs = [(c, lab) for c, lab in zip(d["contours"], d["labels"], strict=True) if c is not None]
    grammar, report = train_grammar([c for c, _ in pairs], [lab for _, lab in pairs],
                                    params=_params(orientation))
    table = Table(title=f"grammar trained on {data} ({split})")
    for col in ("type", "outlines", "complete parses", "partial parses"):
        table.add_column(col, justify="left" if col == "type" else "right")
    for name, r in sorted(report.items()):
        if r["n"]:
            table.add_row(name, str(r["n"]), str(r["parsed"]), str(r.get("partial", 0)))
    console.print(table)
    console.print(f"unknown above cost {grammar.learned['max_cost']:.3f}; "
                  f"{len(d['failures'])} images not segmented", highlight=False)
    save_grammar(grammar, out)
    console.print(f"wrote {out}")


@app.command("parse")
@_one_line_errors
def parse_command(
    image: Path = typer.Argument(..., help="Photo (RGB) or silhouette/mask of a flat garment."),
    mask: Path = typer.Option(None, help="Garment mask (non-zero = garment); wins over "
                              "segmentation."),
    grammar: str = typer.Option("default", help=GRAMMAR_HELP),
    orientation: str = typer.Option("upright", help="upright: the garment's top is up; "
                                    "any: try every turn."),
    ranges: str = typer.Option("learned", help="learned | hand"),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
    out: Path = typer.Option(None, help="Write the picture here."),
):
    """Parse a flat garment into parts: type, primitives, landmarks, hidden parts."""
    from garment_perception.cli.recognition import _read_mask
    from garment_perception.draw import draw_parse, save_image
    from garment_perception.grammar import parse
    from garment_perception.imaging import read_image
    from garment_perception.imaging.segmentation import segment_image

    photo = read_image(image)
    garment = _read_mask(mask) if mask is not None else segment_image(photo)
    result = parse(garment, _grammar(grammar), params=_params(orientation, ranges))
    if json_out:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        state = "complete" if result.complete else "partial"
        hidden = ", ".join(h.role for h in result.hidden) or "none"
        why = f" ({result.reason})" if result.reason else ""
        console.print(f"{result.type}{why}: {state} parse, {len(result.landmarks)} "
                      f"landmarks, hidden: {hidden}", highlight=False)
    if out is not None:
        save_image(out, draw_parse(photo if mask is None else garment, result))
        if not json_out:
            console.print(f"wrote {out}")


@bench_app.command("grammar")
@_one_line_errors
def bench_grammar(
    data: Path = typer.Option(..., "--data", help="Labelled photo folder (manifest.csv)."),
    split: str = typer.Option("validation", help="Manifest split to score."),
    label_column: str = typer.Option("type", help="Manifest column holding the type."),
    grammar: str = typer.Option("default", help=GRAMMAR_HELP),
    ranges: str = typer.Option("learned", help="learned | hand (the grammar's hand-set "
                               "ranges, no nearest neighbour)"),
    orientation: str = typer.Option("upright", help="upright | any"),
    masks: Path = typer.Option(None, "--masks-given", help="Use these masks (and their "
                               "review.csv) instead of segmenting."),
    jobs: int = typer.Option(None, help="Worker processes for segmentation."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
    confusion: Path = typer.Option(None, help="Draw the confusion matrix here (PNG)."),
):
    """Photo to type with the grammar, beside the IDSC classifier on the same outlines."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.bench.grammar import run_grammar_benchmark

    r = run_grammar_benchmark(data, _grammar(grammar), split=split or None,
                              label_column=label_column,
                              masks=masks, jobs=jobs or default_jobs(),
                              params=_params(orientation, ranges))
    table = Table(title=f"grammar ({ranges} ranges) on {r['n_images']} images")
    table.add_column("type")
    table.add_column("recall", justify="right")
    table.add_column("answers", justify="left")
    for c, recall in r["per_class_recall"].items():
        answers = ", ".join(f"{k} {v}" for k, v in sorted(r["confusion"][c].items(),
                                                           key=lambda kv: -kv[1]))
        table.add_row(c, f"{100 * recall:.1f}%", answers)
    console.print(table)
    console.print(f"five types {100 * r['accuracy']:.1f}% (IDSC {100 * r['idsc_accuracy']:.1f}%)"
                  f"; trousers vs tops {100 * r['trousers_vs_tops_accuracy']:.1f}% of "
                  f"{r['n_binary']} (IDSC {100 * r['idsc_trousers_vs_tops_accuracy']:.1f}%); "
                  f"complete parses {100 * r['complete_share']:.0f}%; "
                  f"{r['ms_per_image']:.1f} ms per image", highlight=False)
    _write_json(json_out, r)
    if confusion is not None:
        from garment_perception.draw import draw_confusion, save_image

        rows = list(r["confusion"])
        cols = rows + sorted({a for row in r["confusion"].values() for a in row} - set(rows))
        matrix = [[r["confusion"][t].get(a, 0) for a in cols] for t in rows]
        save_image(confusion, draw_confusion(matrix, cols, title=f"grammar, {ranges} ranges"))
        console.print(f"wrote {confusion}")


@bench_app.command("grammar-ctu")
@_one_line_errors
def bench_grammar_ctu(
    data: Path = typer.Option(..., "--data", help="The CTU CloPeMa examples folder."),
    grammar: str = typer.Option("default", help=GRAMMAR_HELP),
    out_dir: Path = typer.Option(None, "--pictures", help="Write a picture per garment here."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Landmark errors against the CTU annotations; hidden parts of the folded pants."""
    from garment_perception.bench.grammar import run_grammar_ctu

    r = run_grammar_ctu(data, _grammar(grammar), out_dir=out_dir)
    table = Table(title="CTU CloPeMa examples")
    for col in ("file", "annotated", "from", "parsed", "landmarks", "mean error px", "hidden"):
        table.add_column(col)
    for name, e in r.items():
        for source in ("photo", "polygon"):
            s = e[source]
            err = f"{s['mean_error_px']:.1f}" if s["mean_error_px"] is not None else "-"
            table.add_row(name, f"{e['annotated_type']} ({e['shape']})", source,
                          f"{s['type']}{'' if s['complete'] else ' (partial)'}",
                          f"{s['landmarks_named']}/{s['landmarks_annotated']}", err,
                          ", ".join(h["role"] for h in s["hidden"]) or "-")
    console.print(table)
    _write_json(json_out, r)


@bench_app.command("grammar-topdown")
@_one_line_errors
def bench_grammar_topdown(
    data: Path = typer.Option(..., "--data", help="Labelled photo folder (manifest.csv)."),
    split: str = typer.Option("validation", help="Manifest split."),
    label_column: str = typer.Option("type", help="Manifest column holding the type."),
    grammar: str = typer.Option("default", help=GRAMMAR_HELP),
    depth: float = typer.Option(0.5, help="Where the limb is folded, from its Lambda (0) "
                                "to its end (1)."),
    jobs: int = typer.Option(None, help="Worker processes for segmentation."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Fold a leg or sleeve of each completely parsed outline; error of the prediction."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.bench.grammar import run_topdown
    from garment_perception.bench.recognition import dataset_contours

    d = dataset_contours(data, split=split or None, label_column=label_column,
                         jobs=jobs or default_jobs())
    r = run_topdown(d["contours"], d["labels"], _grammar(grammar), depth=depth)
    med = "-" if r["error_median"] is None else f"{r['error_median']:.3f}"
    console.print(f"{r['n_folds']} limbs folded on {r['n_outlines']} completely parsed "
                  f"outlines: hidden limb predicted {100 * r['hidden_predicted']:.0f}%, "
                  f"type kept {100 * r['type_kept']:.0f}%; corner error / sqrt(area): median "
                  f"{med}", highlight=False)
    _write_json(json_out, r)

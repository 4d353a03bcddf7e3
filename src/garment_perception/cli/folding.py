"""The folding commands: fold (one picture) and bench folding (the report's protocol)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from garment_perception.cli.main import _one_line_errors, _write_json, bench_app, console

MODE_HELP = ("same: each garment is its own prototype (the report's protocol); cross: "
             "another garment of the type is folded; types: all prototypes compete; "
             "twice: two folds in a row.")


@bench_app.command("folding")
@_one_line_errors
def bench_folding(
    data: Path = typer.Option(..., "--data", help="The photo folder the listing refers to."),
    garments: Path = typer.Option(Path("benchmarks/folding-garments.csv"),
                                  help="CSV of garments: file, type, role."),
    mode: str = typer.Option("same", help=MODE_HELP),
    folds: int = typer.Option(60, help="Random folds per garment."),
    seed: int = typer.Option(1000, help="Seed of the folds (garment i uses seed + i)."),
    jobs: int = typer.Option(None, help="Worker processes (default: all cores)."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Fold real garment outlines virtually and detect the folds: the report's table."""
    from garment_perception.bench._parallel import default_jobs
    from garment_perception.bench.folding import load_fold_garments, run_fold_benchmark

    listed = load_fold_garments(garments, data)
    r = run_fold_benchmark(listed, mode=mode, folds=folds, seed=seed,
                           jobs=jobs or default_jobs())
    table = Table(title=f"fold detection ({mode}), {folds} folds per garment")
    for col in ("type", "d-rho", "d-theta (deg)", "detection", "in image", "type right",
                "mismatches", "s / outline"):
        table.add_column(col, justify="left" if col == "type" else "right")
    for label, s in list(r["per_type"].items()) + [("all", r["overall"])]:
        if mode == "twice":
            table.add_row(label, "", "", f"{100 * s['both_detected']:.1f}%", "", "", "",
                          f"{s['seconds_mean']:.2f}")
            continue
        rho = (f"{s['d_rho_mean']:.3f} +- {s['d_rho_std']:.3f}" if "d_rho_mean" in s else "-")
        theta = (f"{s['d_theta_mean']:.2f} +- {s['d_theta_std']:.2f}"
                 if "d_theta_mean" in s else "-")
        table.add_row(label, rho, theta, f"{100 * s['detected']:.1f}%",
                      f"{100 * s['image_detected']:.1f}%", f"{100 * s['type_right']:.1f}%",
                      str(s["mismatches"]), f"{s['seconds_mean']:.2f}")
    console.print(table)
    if mode != "twice":
        console.print(f"verification: {100 * r['overall']['verification_share']:.0f}% of the "
                      "time", highlight=False)
    _write_json(json_out, r)

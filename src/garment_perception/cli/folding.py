"""The folding commands: fold (one picture) and bench folding (the report's protocol)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer
from rich.table import Table

from garment_perception.cli.main import _one_line_errors, _write_json, app, bench_app, console

MODE_HELP = ("same: each garment is its own prototype (the report's protocol); cross: "
             "another garment of the type is folded; cross-many: the same against every "
             "other listed garment of the type; types: all prototypes compete; twice: two "
             "folds in a row.")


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
    sheet: Path = typer.Option(None, help="Draw two folds per type and what was found."),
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
    if sheet is not None:
        from garment_perception.bench.folding import draw_fold_sheet
        from garment_perception.draw import save_image

        save_image(sheet, draw_fold_sheet(listed, seed=seed))
        console.print(f"wrote {sheet}")


@app.command("fold")
@_one_line_errors
def fold_command(
    image: Path = typer.Argument(..., help="Photo (RGB) or silhouette of the folded garment."),
    mask: Path = typer.Option(None, help="Garment mask (non-zero = garment); wins over "
                              "segmentation."),
    depth: Path = typer.Option(None, help="Registered depth image (16-bit mm or float m): "
                               "tells which part lies on top and plans the unfolding move."),
    intrinsics: Path = typer.Option(None, help="Camera intrinsics JSON (fx, fy, cx, cy or "
                                    "K) for the move in 3D."),
    prototypes: str = typer.Option("folding", help="A prototype set (.npz), or 'folding' "
                                   "for the shipped unfolded outlines."),
    same_units: bool = typer.Option(False, "--same-units", help="The prototypes are in "
                                    "the image's pixels (skips the search over sizes)."),
    folds: int = typer.Option(1, help="1, or 2 for two folds in a row."),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
    out: Path = typer.Option(None, help="Write the picture here."),
):
    """Find where a flat garment was folded, its type, and how to unfold it."""
    import json

    from garment_perception.cli.recognition import _prototypes, _read_mask
    from garment_perception.draw import draw_fold, save_image
    from garment_perception.folding import (
        FoldParameters,
        detect_fold,
        detect_folds,
        unfolding_move,
    )
    from garment_perception.imaging import read_image
    from garment_perception.imaging.depth import read_intrinsics
    from garment_perception.imaging.segmentation import segment_image

    if folds not in (1, 2):
        raise typer.BadParameter(f"--folds must be 1 or 2, got {folds}")
    photo = read_image(image)
    garment = _read_mask(mask) if mask is not None else segment_image(photo)
    protos = _prototypes(prototypes)
    params = FoldParameters(area_ratios=() if same_units else (0.55, 0.7, 0.85))
    if folds == 2:
        found = detect_folds(garment, protos, parameters=params)
        result = found.to_dict()
        detection = None
    else:
        detection = detect_fold(garment, protos, parameters=params)
        result = detection.to_dict()
    move = None
    if detection is not None and detection.folded:
        z = read_image(depth) if depth is not None else None
        K = read_intrinsics(intrinsics) if intrinsics is not None else None
        move = unfolding_move(detection, depth=z, mask=garment, K=K)
        result["unfolding_move"] = move.to_dict()
    if json_out:
        print(json.dumps(result, indent=2))
    else:
        if not result["folded"]:
            console.print(f"{result['label']}: no fold found ({result['reason']})",
                          highlight=False)
        elif detection is None:
            axes = "; ".join(f"{a['theta_degrees']:.1f} deg, rho {a['rho']:.1f}"
                             for a in result["axes"])
            console.print(f"{result['label']}: {len(result['axes'])} fold(s) on the "
                          f"prototype: {axes} (cost {result['cost']:.3f})", highlight=False)
        else:
            g, p = move.grasp, move.place
            theta = np.degrees(detection.axis.theta)
            console.print(f"{detection.label}: folded along {theta:.1f} deg on the prototype"
                          f" (cost {detection.cost:.3f}); grasp "
                          f"({g[0]:.0f}, {g[1]:.0f}) -> place ({p[0]:.0f}, {p[1]:.0f}); "
                          f"flap on top: {move.flap_on_top}", highlight=False)
    if out is not None and detection is not None:
        save_image(out, draw_fold(photo if mask is None else garment, detection, move=move,
                                  prototype=protos.contours[detection.prototype]))
        if not json_out:
            console.print(f"wrote {out}")


@bench_app.command("folding-ctu")
@_one_line_errors
def bench_folding_ctu(
    data: Path = typer.Option(..., "--data", help="The CTU CloPeMa examples folder."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Detect the folds of the CTU folded pants against their flat view; score each fold."""
    from garment_perception.bench.folding import run_ctu_folds

    r = run_ctu_folds(data)
    found = r["result"]
    console.print(f"{found['label']}: {len(found['axes'])} fold(s) found, cost "
                  f"{found['cost']:.3f} ({found['reason'] or 'verified'})", highlight=False)
    for name, e in r["errors"].items():
        console.print(f"{name}: d-rho {e['d_rho']:.3f}, d-theta {e['d_theta_degrees']:.1f} deg"
                      f" -> {'found' if e['detected'] else 'missed'}", highlight=False)
    _write_json(json_out, r)

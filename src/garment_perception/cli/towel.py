"""The towel commands (issue 7, in progress): bench towel-edges."""

from __future__ import annotations

from pathlib import Path

import typer

from garment_perception.cli.main import _one_line_errors, _write_json, bench_app, console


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

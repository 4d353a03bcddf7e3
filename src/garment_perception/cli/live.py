"""``garment live`` and ``garment bench live``: the real-time loop."""

from __future__ import annotations

import time
from pathlib import Path

import typer
from rich.table import Table

from garment_perception.cli.main import _one_line_errors, _write_json, app, bench_app, console
from garment_perception.cli.recognition import PROTOTYPES_HELP, _prototypes

SOURCE_HELP = ("A video file, a folder of images (colour or 16-bit depth), a camera index "
               "(0, 1, ...), or 'realsense'; default: a generated stream.")


def _frames(source: str | None, n: int):
    from garment_perception.live import open_source
    from garment_perception.live.synthetic import synthetic_stream

    if source is None:
        return list(synthetic_stream(n))
    return [(f, None) for f in open_source(source, limit=n)]


@app.command("live")
@_one_line_errors
def live_command(
    source: str = typer.Option(None, help=SOURCE_HELP),
    task: str = typer.Option("classify", help="classify (garment type), or towel (a "
                             "hanging towel in depth frames: sides and where to grasp)."),
    intrinsics: Path = typer.Option(None, "--intrinsics", help="towel: camera intrinsics "
                                    "JSON, for the 3D grasp points."),
    prototypes: str = typer.Option("flat", help=PROTOTYPES_HELP),
    out: Path = typer.Option(None, help="Write the annotated frames as a video (.mp4)."),
    show: bool = typer.Option(False, "--show", help="Show an OpenCV window (q quits)."),
    frames: int = typer.Option(None, help="Stop after this many frames."),
    background_frames: int = typer.Option(10, help="Colour sources: empty frames first, "
                                          "to learn the background."),
):
    """Run a task frame by frame (classification, or a hanging towel); headless unless --show."""
    import cv2

    from garment_perception.live import LiveLoop, TowelLoop, open_source
    from garment_perception.live.synthetic import synthetic_stream

    if task == "classify":
        loop = LiveLoop(_prototypes(prototypes), background_frames=background_frames)
        stream = ((f for f, _ in synthetic_stream(frames or 160)) if source is None
                  else open_source(source, limit=frames))
    elif task == "towel":
        from garment_perception.datasets.synthetic import hanging_towel_depth
        from garment_perception.imaging.depth import read_intrinsics

        depth, K, grasp = hanging_towel_depth()
        if source is None:  # the generated towel, frame after frame
            loop, stream = TowelLoop(K, grasp), (depth for _ in range(frames or 60))
        else:
            K = read_intrinsics(intrinsics) if intrinsics is not None else None
            loop, stream = TowelLoop(K), open_source(source, limit=frames)
    else:
        raise ValueError(f"--task must be classify or towel, got {task!r}")
    writer, fps, counts, t_last = None, None, {}, time.perf_counter()
    n = 0
    try:
        for frame in stream:
            n += 1
            result = loop.process(frame)
            now = time.perf_counter()
            rate = 1.0 / max(now - t_last, 1e-9)
            fps = rate if fps is None else 0.9 * fps + 0.1 * rate
            t_last = now
            counts[result.label or "-"] = counts.get(result.label or "-", 0) + 1
            if out is None and not show:
                continue
            picture = cv2.cvtColor(loop.draw(frame, result, fps), cv2.COLOR_RGB2BGR)
            if out is not None:
                if writer is None:
                    out.parent.mkdir(parents=True, exist_ok=True)
                    writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), 30,
                                             picture.shape[1::-1])
                writer.write(picture)
            if show:
                cv2.imshow("garment live", picture)
                if cv2.waitKey(1) & 0xFF == ord("q"):
                    break
    finally:
        if writer is not None:
            writer.release()
        if show:
            cv2.destroyAllWindows()
    answers = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    console.print(f"{n} frames, {fps or 0:.1f} fps at the end; answers: {answers}",
                  highlight=False)
    if out is not None:
        console.print(f"wrote {out}")


@bench_app.command("live")
@_one_line_errors
def bench_live(
    source: str = typer.Option(None, help=SOURCE_HELP),
    prototypes: str = typer.Option("flat", help=PROTOTYPES_HELP),
    frames: int = typer.Option(310, help="Frames (held in memory, so reading is not timed)."),
    methods: str = typer.Option("idsc,opencv-sc", help="Comma-separated methods."),
    repeats: int = typer.Option(2, help="Passes per method; the fastest counts."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Frames per second of the whole loop (segment, trace, classify, draw), per method."""
    from garment_perception.bench.live import run_live_bench

    r = run_live_bench(_frames(source, frames), _prototypes(prototypes),
                       methods=tuple(methods.split(",")), repeats=repeats)
    table = Table(title=f"live loop, {r['n_frames']} frames of {r['size'][0]}x{r['size'][1]}, "
                  "one core")
    for col in ("method", "fps", "ms/frame", "segment", "classify", "draw", "accuracy"):
        table.add_column(col, justify="right")
    for m, row in r["methods"].items():
        st = row["ms_per_stage"]
        acc = "-" if row["accuracy"] is None else f"{100 * row['accuracy']:.1f}%"
        table.add_row(m, f"{row['fps']:.1f}", f"{row['ms_per_frame']:.1f}",
                      f"{st['segment']:.1f}", f"{st['classify']:.1f}", f"{st['draw']:.1f}", acc)
    console.print(table)
    first = next(iter(r["methods"]))
    console.print(", ".join(f"{first} is {v:.1f}x {m}" for m, v in r["ratio"].items()
                            if m != first), highlight=False)
    _write_json(json_out, r)

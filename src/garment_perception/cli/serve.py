"""``garment serve`` (the local viewer) and ``garment bench serve`` (its load test)."""

from __future__ import annotations

from pathlib import Path

import typer

from garment_perception.cli.main import _one_line_errors, _write_json, app, bench_app, console


@app.command("serve")
@_one_line_errors
def serve_command(
    host: str = typer.Option("127.0.0.1", help="Address to bind (loopback unless told "
                             "otherwise: anyone who reaches it can run the tasks)."),
    port: int = typer.Option(8000, help="Port."),
    source: str = typer.Option(None, help="Live source for the page's stream: a video "
                               "file, an image folder, a camera index or 'realsense'."),
    live_task: str = typer.Option("classify", help="What the live stream runs: classify, "
                                  "or towel (depth sources)."),
    max_upload_mb: int = typer.Option(20, help="Largest request body, MiB."),
    max_megapixels: float = typer.Option(25.0, help="Largest image accepted."),
    jobs: int = typer.Option(2, help="Tasks run at once."),
):
    """Serve the viewer: a page and a JSON API for every capability, on localhost."""
    from garment_perception.errors import MissingDependencyError

    try:
        import uvicorn
    except ImportError:
        raise MissingDependencyError("`garment serve` needs the viewer extra: pip install "
                                     "'garment-perception[viewer]'") from None
    from garment_perception.viewer.app import ViewerSettings, create_app

    if live_task not in ("classify", "towel"):
        raise ValueError(f"--live-task must be classify or towel, got {live_task!r}")
    settings = ViewerSettings(max_upload_bytes=max_upload_mb * 2 ** 20,
                              max_pixels=int(max_megapixels * 1e6), max_jobs=jobs,
                              source=source, live_task=live_task)
    if host not in ("127.0.0.1", "localhost", "::1"):
        console.print(f"warning: serving on {host}: every machine that reaches it can "
                      "upload images and run tasks", highlight=False)
    console.print(f"garment viewer on http://{host}:{port}/ (Ctrl-C stops it)")
    uvicorn.run(create_app(settings), host=host, port=port, log_level="warning")


@bench_app.command("serve")
@_one_line_errors
def bench_serve(
    requests: int = typer.Option(500, help="Requests in all (the run is bounded)."),
    concurrency: int = typer.Option(8, help="Clients sending at once."),
    tasks: str = typer.Option("classify,towel", help="Tasks, round robin."),
    json_out: Path = typer.Option(None, "--json", help="Write the result here."),
):
    """Load-test the viewer on loopback: errors, latency percentiles, memory."""
    from garment_perception.bench.viewer import run_load_test

    r = run_load_test(requests=requests, concurrency=concurrency,
                      tasks=tuple(t.strip() for t in tasks.split(",") if t.strip()))
    lat, rss = r["latency_ms"], r["rss_mib"]
    console.print(f"{r['requests']} requests at concurrency {r['concurrency']}: "
                  f"{r['errors']} errors; latency median {lat['median']:.0f} ms, p99 "
                  f"{lat['p99']:.0f} ms; {r['requests_per_s']:.1f} requests/s; memory "
                  f"{rss['warm']:.0f} MiB after warm-up, {rss['end']:.0f} MiB at the end "
                  f"(max {rss['max']:.0f})", highlight=False)
    _write_json(json_out, r)

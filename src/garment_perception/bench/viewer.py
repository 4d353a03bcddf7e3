"""A bounded load test of the viewer on loopback: latency, errors and memory.

The server runs in this process (uvicorn in a thread, bound to 127.0.0.1 on a free
port); ``concurrency`` client threads send ``requests`` uploads of the viewer's own
samples between them, round robin over the tasks asked for. Memory is the process's
resident set, read from ``/proc/self/status`` before, during and after.
"""

from __future__ import annotations

import socket
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

__all__ = ["resident_mib", "run_load_test", "serve_in_thread"]


def resident_mib() -> float | None:
    """Return the resident memory of this process in MiB (Linux), else None."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def serve_in_thread(app, *, host: str = "127.0.0.1"):
    """Start uvicorn on a free loopback port in a daemon thread.

    Returns
    -------
    (uvicorn.Server, str)
        The server (set ``should_exit`` to stop it) and its base URL.
    """
    import uvicorn

    with socket.socket() as s:
        s.bind((host, 0))
        port = s.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(app, host=host, port=port, log_level="warning",
                                           lifespan="off"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("the viewer did not start within 30 s")
        time.sleep(0.05)
    return server, f"http://{host}:{port}"


def run_load_test(*, requests: int = 500, concurrency: int = 8,
                  tasks=("classify", "towel"), settings=None) -> dict:
    """Send a bounded load to an in-process viewer and measure it.

    Parameters
    ----------
    requests : int
        Total requests (bounded: the test stops by itself).
    concurrency : int
        Client threads sending at once.
    tasks : sequence of str
        Round robin: ``classify`` (the silhouette samples) and ``towel`` (the depth
        sample).
    settings : ViewerSettings, optional

    Returns
    -------
    dict
        ``requests``, ``concurrency``, ``errors`` (non-200 answers and exceptions),
        ``statuses``, ``latency_ms`` (median, p90, p99, max), ``requests_per_s``,
        ``rss_mib`` (before the first request, after warm-up, at the end, max seen) and
        ``rss_samples``.
    """
    import httpx

    from garment_perception.viewer.app import ViewerSettings, create_app

    app = create_app(settings or ViewerSettings(max_waiting=4 * concurrency))
    server, url = serve_in_thread(app)
    rss = {"start": resident_mib()}
    try:
        with httpx.Client(base_url=url, timeout=120) as client:
            samples = client.get("/api/samples").json()
            bodies = {s["name"]: client.get(f"/api/samples/{s['name']}").content
                      for s in samples}
            jobs = []
            for task in tasks:
                for s in samples:
                    if s["task"] == task:
                        jobs.append((task, "depth" if s["kind"] == "depth" else "image",
                                     bodies[s["name"]]))
            if not jobs:
                raise ValueError(f"no sample for the tasks {tasks}")
            for task, field, body in jobs:  # warm-up: compiled kernels, loaded data
                client.post(f"/api/{task}", files={field: ("s.png", body, "image/png")})
            rss["warm"] = resident_mib()
            latencies, statuses, samples_rss = [], {}, []
            lock = threading.Lock()

            def one(k: int):
                task, field, body = jobs[k % len(jobs)]
                t0 = time.perf_counter()
                try:
                    r = client.post(f"/api/{task}",
                                    files={field: ("s.png", body, "image/png")})
                    code = str(r.status_code)
                except httpx.HTTPError as exc:
                    code = exc.__class__.__name__
                dt = 1000 * (time.perf_counter() - t0)
                with lock:
                    latencies.append(dt)
                    statuses[code] = statuses.get(code, 0) + 1
                    if k % 25 == 0:
                        samples_rss.append(resident_mib())

            t0 = time.perf_counter()
            with ThreadPoolExecutor(concurrency) as pool:
                list(pool.map(one, range(requests)))
            wall = time.perf_counter() - t0
    finally:
        server.should_exit = True
    rss["end"] = resident_mib()
    lat = np.array(latencies)
    seen = [v for v in (*samples_rss, rss["end"]) if v is not None]
    return {"requests": requests, "concurrency": concurrency, "tasks": list(tasks),
            "errors": sum(n for code, n in statuses.items() if code != "200"),
            "statuses": statuses,
            "latency_ms": {"median": float(np.median(lat)),
                           "p90": float(np.percentile(lat, 90)),
                           "p99": float(np.percentile(lat, 99)), "max": float(lat.max())},
            "requests_per_s": requests / wall,
            "rss_mib": {**rss, "max": max(seen) if seen else None},
            "rss_samples": samples_rss}

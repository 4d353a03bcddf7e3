"""Write a simulated scene to disk as a sample: images, per-pixel ground truth, metadata.

A sample folder holds ``depth_mm.png`` (uint16 millimetres, 0 = no return),
``depth_noisy_mm.png`` (the same through
:func:`~garment_perception.sim.camera.structured_light_noise`),
``rgb.png`` (Lambert shading of a textured cloth), ``mask.png``, ``gt.npz``, ``meta.json``,
``viz.png`` and, for towels, ``edge_graph.json``. Needs no physics engine: a
:class:`~garment_perception.sim.scenarios.Scene`-like object is enough.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np

from garment_perception.sim.camera import Camera, structured_light_noise
from garment_perception.sim.edge_graph import draw_edge_graph, seen_on, towel_edge_graph
from garment_perception.sim.render import Rendering, depth_to_millimetres, render

__all__ = ["render_scene", "landmark_table", "reshoot_sample", "retrace_sample", "shade_rgb",
           "write_sample"]


def render_scene(scene) -> Rendering:
    """Render a scene's cloth from its camera (exact ray casting)."""
    cam = scene.camera
    return render(scene.vertices, scene.triangles, cam.K, width=cam.width, height=cam.height,
                  camera_from_world=cam.camera_from_world)


def landmark_table(scene, rendering: Rendering) -> dict:
    """Every landmark and gripper: pattern uv, 3D position, pixel, and whether it is seen.

    Parameters
    ----------
    scene : Scene
        The simulated scene.
    rendering : Rendering
        Its rendering, for the visibility test.

    Returns
    -------
    dict of str to dict
        ``{"uv", "xyz", "pixel", "visible"}`` per landmark; a landmark is visible when a
        pixel within two of its projection shows one of the triangles at its vertex.
    """
    out = {}
    for name, vertex in scene.landmarks.items():
        point = scene.vertices[vertex]
        out[name] = {"vertex": int(vertex), "uv": scene.uv[vertex].tolist(),
                     "xyz": point.tolist(),
                     **_seen(scene.camera, rendering, point, vertex, scene.triangles)}
    return out


def _gripper_table(scene, rendering) -> dict:
    """Each gripper's held vertices, their mean uv and 3D point, pixel and visibility."""
    out = {}
    for name, held in scene.grippers.items():
        point = scene.vertices[held].mean(axis=0)
        out[name] = {"vertices": list(held), "uv": scene.uv[held].mean(0).tolist(),
                     "xyz": point.tolist(),
                     **_seen(scene.camera, rendering, point, held, scene.triangles)}
    return out


def _seen(camera, rendering, point, vertices, triangles) -> dict:
    """Project a point; seen if one of its vertices' triangles shows there.

    See :func:`~garment_perception.sim.edge_graph.seen_on`.
    """
    pixel, z = camera.project(point[None])
    x, y = pixel[0]
    xi, yi = int(round(x)), int(round(y))
    inside = 0 <= xi < camera.width and 0 <= yi < camera.height and z[0] > 0
    tri = np.asarray(triangles)
    own = np.flatnonzero(np.isin(tri, np.atleast_1d(vertices)).any(axis=1))
    visible = bool(inside and seen_on(camera, rendering, point[None], own[None], radius=2)[0])
    return {"pixel": [float(x), float(y)], "in_image": bool(inside), "visible": visible}


def shade_rgb(scene, rendering: Rendering, *, rng: np.random.Generator) -> np.ndarray:
    """Shade a simple colour image: a striped Lambertian cloth in front of a plain wall.

    Returns
    -------
    ndarray of shape (H, W, 3), uint8
        RGB.
    """
    h, w = rendering.depth.shape
    base = rng.uniform(60, 200, 3)
    wall = rng.uniform(150, 230, 3)
    img = np.empty((h, w, 3))
    img[:] = wall * (0.9 + 0.1 * np.linspace(0, 1, w))[None, :, None]
    hit = rendering.mask
    if hit.any():
        cam = scene.camera.camera_from_world
        v = scene.vertices @ cam[:3, :3].T + cam[:3, 3]
        t = scene.triangles[rendering.triangle[hit]]
        n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
        n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-12
        p = v[t].mean(axis=1)
        lambert = np.abs((n * p).sum(1)) / (np.linalg.norm(p, axis=1) + 1e-12)
        uv = rendering.interpolate(scene.triangles, scene.uv)[hit]
        stripes = 0.8 + 0.2 * (np.sin(uv[:, 0] * 40.0) > 0)
        colour = base * np.where(rendering.front[hit], 1.0, 0.8)[:, None]
        img[hit] = colour * (0.25 + 0.75 * lambert)[:, None] * stripes[:, None]
    img += rng.normal(0, 2.0, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def _colour_depth(depth):
    d = np.asarray(depth, dtype=np.float64)
    out = np.zeros(d.shape + (3,), np.uint8)
    ok = np.isfinite(d)
    if ok.any():
        lo, hi = np.nanmin(d), np.nanmax(d)
        grey = (255 * (1 - (d[ok] - lo) / (hi - lo + 1e-9))).astype(np.uint8)
        out[ok] = cv2.applyColorMap(grey[:, None], cv2.COLORMAP_TURBO)[:, 0, ::-1]
    return out


def _viz(scene, rendering, noisy, landmarks, graph):
    h, w = rendering.depth.shape
    uv = rendering.interpolate(scene.triangles, scene.uv)
    uvimg = np.zeros((h, w, 3), np.uint8)
    hit = rendering.mask
    uvimg[hit, 0] = (255 * uv[hit, 0]).astype(np.uint8)
    uvimg[hit, 1] = (255 * uv[hit, 1]).astype(np.uint8)
    uvimg[hit, 2] = np.where(rendering.front[hit], 60, 200)
    layers = cv2.applyColorMap((np.minimum(rendering.layers, 5) * 51).astype(np.uint8),
                               cv2.COLORMAP_VIRIDIS)[..., ::-1].copy()
    depth = _colour_depth(rendering.depth)
    if graph is not None:
        draw_edge_graph(depth, graph)
    for item in landmarks.values():
        if item["in_image"]:
            x, y = (int(round(c)) for c in item["pixel"])
            colour = (255, 255, 255) if item["visible"] else (255, 0, 255)
            cv2.circle(depth, (x, y), 5, colour, 2)
    panels = [depth, uvimg, layers, _colour_depth(noisy)]
    labels = ["depth + landmarks", "pattern uv / side", "layers on ray", "noisy depth"]
    for img, text in zip(panels, labels, strict=True):
        cv2.putText(img, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1)
    grid = np.vstack([np.hstack(panels[:2]), np.hstack(panels[2:])])
    return cv2.resize(grid, (w, h), interpolation=cv2.INTER_AREA)


def write_sample(scene, folder, *, noise_seed: int = 0, extra: dict | None = None) -> dict:
    """Render a scene and write every file of a sample into ``folder``.

    Parameters
    ----------
    scene : Scene
        A settled scene (see :mod:`garment_perception.sim.scenarios`).
    folder : str or path-like
        Created if missing; existing files are replaced.
    noise_seed : int
        Seed of the sensor noise and the colours.
    extra : dict, optional
        More entries for ``meta.json`` (for example rejects and timings).

    Returns
    -------
    dict
        The metadata written to ``meta.json``.
    """
    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(noise_seed)
    rendering = render_scene(scene)
    cam = scene.camera
    noisy = structured_light_noise(rendering.depth, cam.K, rng=rng)
    landmarks = landmark_table(scene, rendering)
    grippers = _gripper_table(scene, rendering)
    graph = None
    if scene.garment == "towel" and scene.scenario.startswith("towel"):
        graph = towel_edge_graph(scene, rendering, grippers)
        (root / "edge_graph.json").write_text(json.dumps(graph, indent=1))
    cv2.imwrite(str(root / "depth_mm.png"), depth_to_millimetres(rendering.depth))
    cv2.imwrite(str(root / "depth_noisy_mm.png"), depth_to_millimetres(noisy))
    cv2.imwrite(str(root / "mask.png"), rendering.mask.astype(np.uint8) * 255)
    cv2.imwrite(str(root / "rgb.png"), shade_rgb(scene, rendering, rng=rng)[..., ::-1])
    _save_truth(root / "gt.npz", scene, rendering)
    steps = [{k: (v.to_dict() if k == "camera" else v) for k, v in s.items()
              if k != "vertices"} for s in scene.steps]
    meta = {"scenario": scene.scenario, "garment": scene.garment, "params": scene.params,
            "camera": cam.to_dict(), "grippers": grippers, "landmarks": landmarks,
            "steps": steps, "fold_axis": scene.fold_axis, "max_edge_strain": scene.max_strain,
            "max_edge_strain_away_from_grippers": scene.grip_free_strain,
            "timings": scene.timings, **(extra or {})}
    (root / "meta.json").write_text(json.dumps(meta, indent=1))
    cv2.imwrite(str(root / "viz.png"), _viz(scene, rendering, noisy, landmarks, graph)[..., ::-1])
    return meta


def _stored_towel(folder) -> tuple:
    """Read a written towel sample's ``gt.npz`` and ``meta.json``."""
    from garment_perception.errors import GarmentPerceptionError

    root = Path(folder)
    if not (root / "edge_graph.json").is_file() or not (root / "gt.npz").is_file():
        raise GarmentPerceptionError(f"{root} is not a towel sample (no edge_graph.json "
                                     "and gt.npz)")
    return dict(np.load(root / "gt.npz")), json.loads((root / "meta.json").read_text())


def _stored_scene(gt: dict, meta: dict, camera_from_world) -> SimpleNamespace:
    """Return a stored sample's scene, seen by a camera at ``camera_from_world``."""
    cam = Camera(gt["K"], np.asarray(camera_from_world, dtype=np.float64),
                 width=int(meta["camera"]["width"]), height=int(meta["camera"]["height"]))
    return SimpleNamespace(camera=cam, vertices=gt["vertices"], triangles=gt["triangles"],
                           uv=gt["vertex_uv"], rest=gt["rest_vertices"],
                           panel=gt["triangle_panel"],
                           landmarks={k: v["vertex"] for k, v in meta["landmarks"].items()},
                           grippers={k: v["vertices"] for k, v in meta["grippers"].items()})


def _save_truth(path, scene, rendering) -> None:
    """Write ``gt.npz``: the per-pixel ground truth, the mesh and the camera."""
    panel = np.where(rendering.mask, scene.panel[np.maximum(rendering.triangle, 0)], -1)
    np.savez_compressed(
        path, depth=rendering.depth, triangle=rendering.triangle,
        uv=rendering.interpolate(scene.triangles, scene.uv), front=rendering.front,
        panel=panel.astype(np.int8), layers=rendering.layers, vertices=scene.vertices,
        rest_vertices=scene.rest, triangles=scene.triangles, vertex_uv=scene.uv,
        triangle_panel=scene.panel, K=scene.camera.K,
        camera_from_world=scene.camera.camera_from_world)


def retrace_sample(folder) -> dict:
    """Trace a written towel sample's visible edges and landmarks again, from its mesh.

    The cloth in ``gt.npz`` is rendered again (exact ray casting, the same image), and
    ``edge_graph.json`` and the ``visible`` flags of the landmarks and grippers in
    ``meta.json`` are written again with today's tracer. No physics is run. Samples
    written before the visibility test read the rendered triangles
    (:func:`~garment_perception.sim.edge_graph.seen_on`) missed the folds on the
    silhouette, where the cloth is seen edge-on: this brings them up to date. The other
    files (``viz.png`` too) are left as they are.

    Parameters
    ----------
    folder : str or path-like
        A towel sample written by :func:`write_sample`.

    Returns
    -------
    dict
        The new edge graph.

    Raises
    ------
    GarmentPerceptionError
        If the folder is not a towel sample, or its rendering no longer matches its
        ground truth.
    """
    from garment_perception.errors import GarmentPerceptionError

    root = Path(folder)
    gt, meta = _stored_towel(root)
    scene = _stored_scene(gt, meta, gt["camera_from_world"])
    rendering = render_scene(scene)
    if not np.array_equal(rendering.triangle, gt["triangle"]):
        raise GarmentPerceptionError(f"{root}: the mesh no longer renders as its gt.npz")
    meta["landmarks"] = landmark_table(scene, rendering)
    meta["grippers"] = _gripper_table(scene, rendering)
    graph = towel_edge_graph(scene, rendering, meta["grippers"])
    (root / "edge_graph.json").write_text(json.dumps(graph, indent=1))
    (root / "meta.json").write_text(json.dumps(meta, indent=1))
    return graph


def reshoot_sample(folder, out, *, back: float = 0.0, rise: float = 0.0,
                   noise_seed: int | None = None) -> dict:
    """Write a towel sample again as seen from a camera moved farther, nearer or higher.

    The camera moves ``back`` metres away from the held corner (closer when negative),
    along the ray from the camera through the gripper, and keeps its orientation: the
    same towel, smaller or larger in the image, its depth farther or nearer, and the
    sensor noise of that depth (:func:`~garment_perception.sim.camera.structured_light_noise`
    grows with the square of the distance). No physics is run: the mesh in ``gt.npz``
    is rendered again and traced with today's tracer. ``out`` gets ``depth_mm.png``,
    ``depth_noisy_mm.png``, ``mask.png``, ``gt.npz``, ``edge_graph.json`` and
    ``meta.json`` (its camera, landmarks and grippers new, ``reshot_back_m`` and
    ``reshot_rise_m`` added). With ``rise``, the camera is then raised that many metres
    (along the world's up, the simulator's +z) and turned about its x axis to look down
    at the held corner as steeply as it now must (the corner keeps its image row): a
    robot's head camera looking down at the towel.

    Parameters
    ----------
    folder : str or path-like
        A towel sample written by :func:`write_sample`.
    out : str or path-like
        The new sample's folder (created; files there are replaced).
    back, rise : float
        Metres.
    noise_seed : int, optional
        Seed of the sensor noise (default: the sample's simulation seed).

    Returns
    -------
    dict
        The new ``meta.json``.

    Raises
    ------
    GarmentPerceptionError
        If the folder is not a towel sample, or the move would put the held corner at or
        behind the camera.
    """
    from garment_perception.errors import GarmentPerceptionError

    gt, meta = _stored_towel(folder)
    pose = np.asarray(gt["camera_from_world"], dtype=np.float64)
    held = next(iter(meta["grippers"].values()))["xyz"]
    at = pose[:3, :3] @ np.asarray(held) + pose[:3, 3]  # the held corner, camera frame
    ray = at / np.linalg.norm(at)
    if at[2] + back * ray[2] <= 0.05:
        raise GarmentPerceptionError(f"{folder}: moving the camera {back:g} m would put "
                                     "the held corner behind it")
    moved = pose.copy()
    moved[:3, 3] += back * ray  # every point farther along that ray
    if rise:
        up = pose[:3, :3] @ [0.0, 0.0, 1.0]  # the world's up in the camera frame
        before = at + back * ray
        after = before - rise * up  # the corner seen from a camera risen by `rise`
        turn = np.arctan2(after[1], after[2]) - np.arctan2(before[1], before[2])
        c, s = np.cos(turn), np.sin(turn)
        tilt = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # about x
        moved[:3] = tilt @ (moved[:3] - np.c_[np.zeros((3, 3)), rise * up])
    scene = _stored_scene(gt, meta, moved)
    rendering = render_scene(scene)
    seed = meta.get("params", {}).get("seed", 0) if noise_seed is None else noise_seed
    noisy = structured_light_noise(rendering.depth, scene.camera.K,
                                   rng=np.random.default_rng(seed))
    meta["camera"] = scene.camera.to_dict()
    meta["landmarks"] = landmark_table(scene, rendering)
    meta["grippers"] = _gripper_table(scene, rendering)
    meta["reshot_back_m"] = float(back)
    meta["reshot_rise_m"] = float(rise)
    graph = towel_edge_graph(scene, rendering, meta["grippers"])
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(root / "depth_mm.png"), depth_to_millimetres(rendering.depth))
    cv2.imwrite(str(root / "depth_noisy_mm.png"), depth_to_millimetres(noisy))
    cv2.imwrite(str(root / "mask.png"), rendering.mask.astype(np.uint8) * 255)
    _save_truth(root / "gt.npz", scene, rendering)
    (root / "edge_graph.json").write_text(json.dumps(graph, indent=1))
    (root / "meta.json").write_text(json.dumps(meta, indent=1))
    return meta

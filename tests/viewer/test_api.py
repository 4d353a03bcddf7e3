import base64
import json

import cv2
import numpy as np
import pytest

from tests.viewer.conftest import LIMITS


def _png(image) -> bytes:
    return cv2.imencode(".png", image)[1].tobytes()


def _upload(field, body, name="upload.png", kind="image/png"):
    return {field: (name, body, kind)}


def _is_png(b64: str) -> bool:
    return base64.b64decode(b64).startswith(b"\x89PNG")


def test_the_openapi_schema_lists_every_task_with_its_upload_fields(client):
    schema = client.get("/openapi.json").json()
    assert schema["info"]["title"] == "garment-perception viewer"
    for task in ("classify", "fold", "parse", "towel", "auto"):
        op = schema["paths"][f"/api/{task}"]["post"]
        ref = op["requestBody"]["content"]["multipart/form-data"]["schema"]["$ref"]
        fields = schema["components"]["schemas"][ref.rsplit("/", 1)[1]]["properties"]
        assert {"image", "depth", "mask", "intrinsics", "grasp", "up"} <= set(fields)
    assert "/api/live.mjpg" in schema["paths"] and "/api/prototypes" in schema["paths"]


def test_the_page_and_its_files_are_served_without_anything_from_outside(client):
    page = client.get("/")
    assert page.status_code == 200 and "garment-perception" in page.text
    for name in ("app.js", "style.css"):
        body = client.get(f"/static/{name}").text
        assert "http://" not in body and "https://" not in body  # no CDN
    assert "https://" not in page.text


def test_a_sample_is_classified_with_its_overlay(client):
    names = [s["name"] for s in client.get("/api/samples").json()]
    assert "trousers.png" in names and "towel-depth.png" in names
    body = client.get("/api/samples/trousers.png").content
    r = client.post("/api/classify", files=_upload("image", body))
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["task"] == "classify" and out["result"]["label"] == "trousers"
    assert _is_png(out["overlay_png"]) and out["ms"]["total"] > 0


def test_the_depth_sample_gives_a_towel_result_with_grasps(client):
    body = client.get("/api/samples/towel-depth.png").content
    K = json.dumps({"fx": 570.3, "fy": 570.3, "cx": 319.5, "cy": 239.5})
    r = client.post("/api/auto", files=_upload("depth", body),
                    data={"intrinsics_json": K, "grasp": "320,40"})
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["task"] == "towel" and _is_png(out["depth_png"])
    first = out["result"]["proposals"][0]
    assert first["point_m"] is not None and len(first["pixel"]) == 2
    assert {"edge_pixels", "hough", "topology_and_grasps"} <= set(out["ms"])
    r = client.post("/api/towel", files=_upload("depth", body),
                    data={"intrinsics_json": K, "grasp": "320,40", "up": "0.2,-1,0"})
    assert r.status_code == 200, r.text  # a camera rolled by 11 degrees, read upright
    assert r.json()["result"]["proposals"]


def test_fold_and_parse_answer_on_a_mask(client):
    body = client.get("/api/samples/tshirt.png").content
    for task, key in (("fold", "folded"), ("parse", "type")):
        r = client.post(f"/api/{task}", files=_upload("image", body))
        assert r.status_code == 200, r.text
        assert key in r.json()["result"]


def test_the_prototype_library_has_outlines_per_type(client):
    protos = client.get("/api/prototypes").json()
    assert {"trousers", "tshirt"} <= set(protos)
    outline = protos["trousers"][0]
    assert len(outline) == 64 and all(0 <= v <= 1 for p in outline for v in p)
    assert client.get("/api/prototypes", params={"kind": "../etc"}).status_code == 404


@pytest.mark.parametrize("case", [
    "text", "truncated", "huge_dimensions", "oversized_body", "no_fields",
    "towel_without_depth", "bad_intrinsics", "bad_grasp", "bad_up", "empty_file",
    "unknown_route",
    "wrong_method", "path_like_sample", "garment_missing"])
def test_bad_requests_get_a_4xx_and_a_message_and_the_server_keeps_serving(client, case):
    good = _png(np.full((60, 80), 255, np.uint8))
    if case == "text":
        r = client.post("/api/classify", files=_upload("image", b"hello", "a.txt", "text/plain"))
        expect, words = 415, "not an image"
    elif case == "truncated":
        whole = _png(np.random.default_rng(0).integers(0, 255, (200, 200), np.uint8))
        r = client.post("/api/classify", files=_upload("image", whole[:len(whole) // 2]))
        expect, words = 415, "truncated"
    elif case == "huge_dimensions":  # 25 MP of zeros compress to a few kB
        r = client.post("/api/classify",
                        files=_upload("image", _png(np.zeros((3000, 3000), np.uint8))))
        expect, words = 413, "too large"
    elif case == "oversized_body":
        r = client.post("/api/classify",
                        files=_upload("image", good + b"\0" * (LIMITS.max_upload_bytes + 1)))
        expect, words = 413, "larger than"
    elif case == "no_fields":
        r = client.post("/api/classify")
        expect, words = 400, "no input"
    elif case == "towel_without_depth":
        r = client.post("/api/towel", files=_upload("image", good))
        expect, words = 422, "needs a depth image"
    elif case == "bad_intrinsics":
        r = client.post("/api/towel", files=_upload("depth", good),
                        data={"intrinsics_json": "{not json"})
        expect, words = 400, "intrinsics"
    elif case == "bad_grasp":
        r = client.post("/api/towel", files=_upload("depth", good), data={"grasp": "1"})
        expect, words = 400, "grasp"
    elif case == "bad_up":
        r = client.post("/api/towel", files=_upload("depth", good), data={"up": "0,1"})
        expect, words = 400, "up"
    elif case == "empty_file":
        r = client.post("/api/classify", files=_upload("image", b""))
        expect, words = 400, "empty"
    elif case == "unknown_route":
        r = client.post("/api/dance", files=_upload("image", good))
        expect, words = 404, "not found"
    elif case == "wrong_method":
        r = client.get("/api/classify")
        expect, words = 405, "not allowed"
    elif case == "path_like_sample":
        r = client.get("/api/samples/..%2F..%2Fetc%2Fpasswd")
        expect, words = 404, "not found"
    else:  # a white image: no garment in it
        r = client.post("/api/classify", files=_upload("image", good, "../../etc/passwd"))
        expect, words = 422, ""
    assert r.status_code == expect, r.text
    body = r.json()
    assert set(body) == {"error"} and words in body["error"].lower()
    assert "Traceback" not in r.text
    assert client.get("/api/health").json()["status"] == "ok"


def test_an_upload_s_name_is_never_used_as_a_path(client):
    body = client.get("/api/samples/trousers.png").content
    r = client.post("/api/classify", files=_upload("image", body, "/etc/passwd"))
    assert r.status_code == 200 and r.json()["result"]["label"] == "trousers"


def test_without_a_live_source_the_stream_says_how_to_start_one(client):
    r = client.get("/api/live.mjpg")
    assert r.status_code == 404 and "--source" in r.json()["error"]
    assert client.get("/api/live/stats").json()["source"] is False


def test_a_live_source_streams_processed_frames(tmp_path):
    import httpx

    from garment_perception.bench.viewer import serve_in_thread
    from garment_perception.live.synthetic import synthetic_stream
    from garment_perception.viewer.app import ViewerSettings, create_app

    for k, (frame, _) in enumerate(synthetic_stream(14, size=(160, 120), empty_frames=10)):
        cv2.imwrite(str(tmp_path / f"{k:03d}.png"), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    server, url = serve_in_thread(create_app(ViewerSettings(source=str(tmp_path))))
    try:
        with httpx.Client(base_url=url, timeout=60) as c:
            with c.stream("GET", "/api/live.mjpg") as r:
                assert r.status_code == 200
                assert r.headers["content-type"].startswith("multipart/x-mixed-replace")
                data = b"".join(r.iter_bytes())
            assert data.count(b"--frame") == 14 and data.count(b"\xff\xd8") >= 14
            stats = c.get("/api/live/stats").json()
            assert stats["frames"] == 14 and stats["fps"] > 0 and not stats["streaming"]
    finally:
        server.should_exit = True


def test_a_live_depth_source_streams_the_towel_analysis(tmp_path):
    import httpx

    from garment_perception.bench.viewer import serve_in_thread
    from garment_perception.datasets.synthetic import hanging_towel_depth
    from garment_perception.viewer.app import ViewerSettings, create_app

    depth, _, _ = hanging_towel_depth()
    for k in range(4):
        cv2.imwrite(str(tmp_path / f"{k:03d}.png"), depth)
    server, url = serve_in_thread(create_app(ViewerSettings(source=str(tmp_path),
                                                            live_task="towel")))
    try:
        with httpx.Client(base_url=url, timeout=60) as c:
            with c.stream("GET", "/api/live.mjpg") as r:
                data = b"".join(r.iter_bytes())
            assert data.count(b"--frame") == 4
            assert c.get("/api/live/stats").json()["label"] == "corner"
    finally:
        server.should_exit = True

import json

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from garment_perception.cli.main import app
from garment_perception.datasets.synthetic import garment_outline
from garment_perception.errors import BadImageError, EmptyMaskError
from garment_perception.geometry import Contour
from garment_perception.imaging.background import BackgroundModel
from garment_perception.live import LiveLoop, open_source
from garment_perception.live.synthetic import synthetic_stream
from garment_perception.recognition import PrototypeSet

runner = CliRunner()
KINDS = ("tshirt", "longsleeve", "trousers", "shorts", "skirt")


@pytest.fixture(scope="module")
def protos():
    rng = np.random.default_rng(11)
    labels = [k for k in KINDS for _ in range(2)]
    contours = [Contour(garment_outline(k, rng=rng) * 200) for k in labels]
    return PrototypeSet(tuple(labels), tuple(contours), tuple(labels), n_points=60)


def test_the_loop_learns_the_table_then_recognises_the_garments(protos):
    loop = LiveLoop(protos, background_frames=10)
    results = [(loop.process(f), label) for f, label in synthetic_stream(60, per_garment=10)]
    assert all(r.message == "learning the background" for r, _ in results[:9])
    shown = [(r, label) for r, label in results if label is not None]
    assert sum(r.label == label for r, label in shown) >= 0.8 * len(shown)
    assert all(set(r.seconds) == {"segment", "classify"} for r, _ in shown)


def test_depth_frames_are_cut_by_the_depth_band(protos):
    loop = LiveLoop(protos)
    empty = np.zeros((480, 640), np.uint16)
    r = loop.process(empty)
    assert r.label is None and "no valid pixel" in r.message  # a message, not a crash
    picture = loop.draw(empty, r, fps=30.0)
    assert picture.shape == (480, 640, 3)


def test_the_background_model_checks_its_input():
    bg = BackgroundModel()
    with pytest.raises(BadImageError, match="not learnt"):
        bg.mask(np.zeros((20, 20, 3), np.uint8))
    frames = [np.full((40, 40, 3), 100, np.uint8)] * 3
    bg.learn(frames)
    with pytest.raises(EmptyMaskError):
        bg.mask(frames[0])
    with pytest.raises(BadImageError, match="frame is"):
        bg.mask(np.zeros((30, 30, 3), np.uint8))


def test_sources_folder_and_video(tmp_path):
    for k in range(3):
        cv2.imwrite(str(tmp_path / f"{k}.png"), np.full((32, 48, 3), 40 * k, np.uint8))
    (tmp_path / "broken.png").write_bytes(b"nope")  # skipped, as a camera drops a frame
    assert len(list(open_source(tmp_path))) == 3
    assert len(list(open_source(tmp_path, limit=2))) == 2
    with pytest.raises(BadImageError, match="no such folder"):
        list(open_source(tmp_path / "missing.mp4"))


def test_live_and_bench_live_commands(tmp_path):
    r = runner.invoke(app, ["live", "--frames", "25"])
    assert r.exit_code == 0, r.output
    assert "25 frames" in r.output
    out = tmp_path / "live.json"
    r = runner.invoke(app, ["bench", "live", "--frames", "30", "--repeats", "1",
                            "--json", str(out)])
    assert r.exit_code == 0, r.output
    result = json.loads(out.read_text())
    assert set(result["methods"]) == {"idsc", "opencv-sc"} and result["size"] == [640, 480]
    assert result["methods"]["idsc"]["fps"] > 0 and "opencv-sc" in result["ratio"]

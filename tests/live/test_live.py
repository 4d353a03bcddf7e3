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


def test_the_towel_loop_reads_depth_frames_and_reports_bad_ones(tmp_path):
    from garment_perception.datasets.synthetic import hanging_towel_depth
    from garment_perception.live import TowelLoop

    depth, K, grasp = hanging_towel_depth()
    loop = TowelLoop(K, grasp)
    good = loop.process(depth)
    assert good.label == "corner" and good.analysis.proposals[0].point is not None
    picture = TowelLoop.draw(depth, good, fps=30.0)
    assert picture.shape == (480, 640, 3)
    for bad in (np.zeros((48, 64), np.uint16), np.zeros((48, 64, 3), np.uint8)):
        r = loop.process(bad)
        assert r.label is None and r.message and r.analysis is None
        assert TowelLoop.draw(bad, r).shape[:2] == (48, 64)
    # the command on a folder of depth frames
    for k in range(3):
        cv2.imwrite(str(tmp_path / f"{k}.png"), depth)
    r = runner.invoke(app, ["live", "--task", "towel", "--source", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "3 frames" in r.output and "corner 3" in r.output
    assert "error:" in runner.invoke(app, ["live", "--task", "dance"]).output

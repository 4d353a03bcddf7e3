"""The page in a real browser: Debian's Chromium driven by Playwright (never its own).

Skipped, with the reason in the summary, where Playwright or /usr/bin/chromium is
missing; `.ci/run` installs Chromium so that CI runs them every time.
"""

from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.viewer.conftest import LIMITS

CHROMIUM = Path("/usr/bin/chromium")
sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright is not installed "
                               "(pip install -e '.[browser]'): browser tests skipped")
if not CHROMIUM.exists():
    pytest.skip(f"no Chromium at {CHROMIUM} (Debian package chromium): browser tests "
                "skipped", allow_module_level=True)

# flags for a closed network: no background connections, no sandbox as root
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=ARGS)
        yield b
        b.close()


@pytest.fixture()
def page(browser, viewer_url):
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    pg = context.new_page()
    errors = []
    pg.on("pageerror", lambda exc: errors.append(str(exc)))
    pg.goto(viewer_url + "/")
    pg.wait_for_selector("#samples button")
    yield pg
    assert not errors, errors  # no JavaScript error on the way
    context.close()


def test_the_page_loads_with_samples_and_the_prototype_library(page):
    assert page.title() == "garment-perception viewer"
    assert page.locator("#samples button").count() >= 5
    page.wait_for_selector("#prototypes canvas")
    assert page.locator("#prototypes .type").count() >= 5
    assert "version" in page.inner_text("#health")


def test_a_sample_is_classified_and_its_overlay_appears(page):
    page.click("button[data-sample='trousers.png']")
    page.wait_for_function("document.getElementById('summary').textContent.includes('classify')")
    assert "trousers" in page.inner_text("#summary")
    src = page.get_attribute("#overlay", "src")
    assert src.startswith("data:image/png;base64,")
    assert page.evaluate("document.getElementById('overlay').naturalWidth") > 0
    assert '"label": "trousers"' in page.inner_text("#json")
    assert page.locator("#timing tr").count() >= 1


def test_the_depth_sample_gives_a_towel_result(page):
    page.click("button[data-sample='towel-depth.png']")
    page.wait_for_function("document.getElementById('summary').textContent.includes('towel')")
    assert "grasp" in page.inner_text("#summary")
    assert page.is_visible("#depth")
    assert page.locator("#timing tr").count() >= 5  # the towel's stages


def test_an_oversized_upload_shows_a_clear_message(page, tmp_path):
    big = tmp_path / "big.png"
    big.write_bytes(cv2.imencode(".png", np.zeros((10, 10), np.uint8))[1].tobytes()
                    + b"\0" * (LIMITS.max_upload_bytes + 10))
    page.set_input_files("#file", str(big))
    page.click("#run")
    page.wait_for_selector("#message.error")
    assert "too large" in page.inner_text("#message")


def test_a_non_image_upload_shows_a_clear_message(page, tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("not a picture")
    page.set_input_files("#file", str(text))
    page.click("#run")
    page.wait_for_selector("#message.error")
    assert "not an image" in page.inner_text("#message")


def test_a_photo_is_uploaded_by_drop_in_and_classified(page, tmp_path):
    from garment_perception.datasets.synthetic import synthetic_shape

    mask = synthetic_shape("trousers", seed=7, size=300)
    photo = tmp_path / "trousers.png"
    cv2.imwrite(str(photo), np.where(mask, 60, 230).astype(np.uint8))
    page.set_input_files("#file", str(photo))
    page.select_option("#task", "classify")
    page.click("#run")
    page.wait_for_function("document.getElementById('summary').textContent.includes('classify')")
    assert page.get_attribute("#overlay", "src").startswith("data:image/png")

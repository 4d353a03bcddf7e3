"""Take the README's screenshot of the viewer with a result (needs the browser extra).

Run ``python benchmarks/viewer_screenshot.py benchmarks/viewer.png``.
"""

import sys

from playwright.sync_api import sync_playwright

from garment_perception.bench.viewer import serve_in_thread
from garment_perception.viewer.app import create_app

ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def main(out: str) -> None:
    """Serve the viewer on loopback, open a towel sample in Chromium, save the page."""
    server, url = serve_in_thread(create_app())
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(url + "/")
            page.wait_for_selector("#samples button")
            page.wait_for_selector("#prototypes canvas")
            page.click("button[data-sample='towel-depth.png']")
            page.wait_for_function(
                "document.getElementById('summary').textContent.includes('towel')")
            page.screenshot(path=out, full_page=True)
            browser.close()
    finally:
        server.should_exit = True


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/viewer.png")

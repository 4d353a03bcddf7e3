"""A live viewer on loopback for the API and browser tests (skipped without FastAPI)."""

import pytest

pytest.importorskip("fastapi", reason="the viewer extra is not installed "
                    "(pip install -e '.[viewer]')")
pytest.importorskip("uvicorn", reason="the viewer extra is not installed")
pytest.importorskip("httpx", reason="httpx is not installed (the browser extra)")

import httpx  # noqa: E402

from garment_perception.bench.viewer import serve_in_thread  # noqa: E402
from garment_perception.viewer.app import ViewerSettings, create_app  # noqa: E402

# small limits, so that the tests can exceed them cheaply
LIMITS = ViewerSettings(max_upload_bytes=2 * 2 ** 20, max_pixels=4_000_000, max_side=4000)


@pytest.fixture(scope="session")
def viewer_url():
    server, url = serve_in_thread(create_app(LIMITS))
    yield url
    server.should_exit = True


@pytest.fixture()
def client(viewer_url):
    with httpx.Client(base_url=viewer_url, timeout=120) as c:
        yield c

"""The explorer's server, one per test module, on a free port of 127.0.0.1."""
import pytest


@pytest.fixture(scope="module")
def server():
    pytest.importorskip("starlette")
    pytest.importorskip("uvicorn")
    from shoulderfire.explorer.app import Server

    s = Server("127.0.0.1", 0).start()
    yield s
    s.stop()

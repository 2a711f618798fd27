"""The explorer's web app: a small Starlette app around :mod:`.state`, a server on
127.0.0.1, and its view inside Jupyter.

Why this stack: Starlette and uvicorn are two small, pure-Python, well-kept packages (the
``explore`` extra adds well under 1 MB), the page is one static HTML file with its own
script and SVG drawing (no CDN, no plotting bundle, nothing from the network), and the
same server serves a notebook through an IFrame. Every computation is a plain function
of the state the page sends, so tabs never share state and the server keeps none.

What the server refuses, each with a JSON answer and a 4xx (never a 500 for a request):
a Host other than the address it is bound to (DNS rebinding), a cross-site request
(Origin, Sec-Fetch-Site), a POST body that is not JSON (``Content-Type``), over
:data:`MAX_BODY` bytes, not sent within :data:`BODY_TIMEOUT_S`, or not a JSON object,
and unknown request keys. A bad *value* is an answer (200) with the error and its field.
A bug of the server is a 500 that says so, never dressed as an input error. A request's
work is sized before it starts (:class:`.state.Work`) and cancelled when its client goes
away or a newer request of the same page and view replaces it.
"""
from __future__ import annotations

import asyncio
import json
import math
import socket
import sys
import threading
import traceback
import webbrowser
from pathlib import Path
from typing import Any, Callable, Dict, Optional, Tuple

from . import state as S

STATIC = Path(__file__).parent / "static"
def _extra() -> str:
    from ..util.extras import install_hint

    return f"the explorer needs its extra: {install_hint('explore')}"
#: Largest request body (bytes): a state is a few hundred bytes.
MAX_BODY = 65536
#: How long a client may take to send its body (s).
BODY_TIMEOUT_S = 10.0
#: How often a running request checks that its client is still there (s).
DISCONNECT_POLL_S = 0.05
_LOOPBACK = ("127.0.0.1", "localhost", "::1", "[::1]")


class Refused(Exception):
    """A request refused as a whole: an HTTP status and what to tell the client."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


def _finite(obj: Any) -> Any:
    """``obj`` with every non-finite float as null (strict JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def json_bytes(obj: Any) -> bytes:
    """Strict JSON of ``obj``; a NaN (a failed solve's value) is null, never an error."""
    try:
        return json.dumps(obj, allow_nan=False, separators=(",", ":")).encode()
    except ValueError:
        return json.dumps(_finite(obj), allow_nan=False, separators=(",", ":")).encode()


def allowed_hosts(host: str, port: int) -> Tuple[str, ...]:
    """The Host headers the server answers: the address it is bound to (and, on the
    loopback, its other names), with the port."""
    names = _LOOPBACK if host in _LOOPBACK else (f"[{host}]" if ":" in host else host,)
    return tuple(f"{n}:{port}" for n in names)


def check_headers(headers: Any, method: str, hosts: Tuple[str, ...]) -> None:
    """Refuse a foreign Host, a cross-site request and a POST that is not JSON."""
    host = headers.get("host", "")
    if host not in hosts:
        raise Refused(421, f"this server answers only for {', '.join(hosts)}, not for Host {host!r}")
    origin = headers.get("origin")
    if origin is not None and origin.split("://", 1)[-1] not in hosts:
        raise Refused(403, f"cross-site request from {origin!r} refused")
    site = headers.get("sec-fetch-site")
    if site is not None and site not in ("same-origin", "none"):
        raise Refused(403, f"cross-site request ({site}) refused")
    if method == "POST" and headers.get("content-type", "").split(";")[0].strip() != "application/json":
        raise Refused(415, "the request body must be JSON (Content-Type: application/json)")


async def read_body(request: Any) -> bytes:
    """The request's body, read in pieces and stopped at :data:`MAX_BODY`."""
    declared = request.headers.get("content-length")
    if declared is not None:
        if not declared.isdigit():
            raise Refused(400, "bad Content-Length")
        if int(declared) > MAX_BODY:
            raise Refused(413, f"request too large ({int(declared):,} bytes; at most {MAX_BODY:,})")
    body = bytearray()

    async def collect() -> None:
        async for piece in request.stream():
            body.extend(piece)
            if len(body) > MAX_BODY:
                raise Refused(413, f"request too large (over {MAX_BODY:,} bytes)")

    try:
        await asyncio.wait_for(collect(), BODY_TIMEOUT_S)
    except asyncio.TimeoutError:
        raise Refused(408, f"the request body did not arrive within {BODY_TIMEOUT_S:g} s") from None
    return bytes(body)


def parse_payload(body: bytes) -> Dict[str, Any]:
    """A request body as a JSON object."""
    try:
        payload = json.loads(body or b"{}")
    except RecursionError:
        raise Refused(400, "bad request: the JSON is nested too deeply") from None
    except ValueError as e:  # JSONDecodeError and UnicodeDecodeError
        raise Refused(400, f"bad request: not JSON ({e})") from None
    if not isinstance(payload, dict):
        raise Refused(400, "bad request: the body must be a JSON object")
    return payload


class Supersede:
    """The newest request of each page and view: a newer one cancels the older."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._latest: Dict[Tuple[str, str], threading.Event] = {}

    def start(self, page: Any, view: str) -> threading.Event:
        cancel = threading.Event()
        if isinstance(page, str) and page:
            with self._lock:
                old = self._latest.get((page, view))
                if old is not None:
                    old.set()
                self._latest[(page, view)] = cancel
        return cancel

    def done(self, page: Any, view: str, cancel: threading.Event) -> None:
        with self._lock:
            if self._latest.get((page, view)) is cancel:
                del self._latest[(page, view)]


def _app(host: str, port: int) -> Any:
    try:
        from starlette.applications import Starlette
        from starlette.concurrency import run_in_threadpool
        from starlette.requests import Request
        from starlette.responses import FileResponse, PlainTextResponse, Response
        from starlette.routing import Mount, Route
        from starlette.staticfiles import StaticFiles
    except ImportError:  # pragma: no cover - the extra is installed where the explorer runs
        raise ImportError(_extra()) from None

    hosts = allowed_hosts(host, port)
    latest = Supersede()

    def reply(obj: Any, status: int = 200) -> Any:
        return Response(json_bytes(obj), status_code=status, media_type="application/json")

    def view_endpoint(view: str) -> Callable[..., Any]:
        async def handler(request: Request) -> Any:
            try:
                payload = parse_payload(await read_body(request))
            except Refused as e:
                return reply({"error": str(e), "field": None}, e.status)
            page = payload.get("page")
            work = S.Work(latest.start(page, view))

            async def watch() -> None:  # the client gone: stop its work
                while not work.cancel.is_set():
                    if await request.is_disconnected():
                        work.cancel.set()
                    await asyncio.sleep(DISCONNECT_POLL_S)

            watcher = asyncio.ensure_future(watch())
            try:
                out = await run_in_threadpool(S.answer, view, payload, work)
            except S.Cancelled:
                return reply({"error": "cancelled: a newer request replaced it", "field": None, "cancelled": True})
            except S.RequestError as e:
                return reply({"error": str(e), "field": None}, 400)
            except S.StateError as e:
                # A bad value is an answer, not a failed request: the page shows it beside
                # its control (and the browser logs no network error for it).
                return reply({"error": str(e), "field": e.field})
            except Exception as e:  # a bug of the explorer or the package: say so, do not blame the input
                traceback.print_exc(file=sys.stderr)
                return reply({"error": f"internal error in the explorer (please report): {type(e).__name__}: {e}",
                              "field": None, "internal": True}, 500)
            finally:
                work.cancel.set()  # ends the watcher
                watcher.cancel()
                latest.done(page, view, work.cancel)
            if isinstance(out, str):
                return PlainTextResponse(out, media_type="application/toml")
            return reply({"ok": out})
        return handler

    routes = [
        Route("/", lambda request: FileResponse(STATIC / "index.html")),
        Route("/api/schema", lambda request: reply(S.schema())),
        *(Route(f"/api/{view}", view_endpoint(view), methods=["POST"]) for view in S.REQUESTS),
        Mount("/static", StaticFiles(directory=str(STATIC)), name="static"),
    ]
    inner = Starlette(routes=routes)

    async def guarded(scope: Dict[str, Any], receive: Any, send: Any) -> None:
        """Every HTTP request's headers checked before any route sees it."""
        if scope["type"] == "http":
            headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}
            try:
                check_headers(headers, scope["method"], hosts)
            except Refused as e:
                await reply({"error": str(e), "field": None}, e.status)(scope, receive, send)
                return
        await inner(scope, receive, send)

    return guarded


def _socket(host: str, port: int) -> socket.socket:
    sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as e:
        raise S.StateError(f"cannot listen on {host}:{port}: {e.strerror}") from None
    sock.listen(64)
    return sock


class Server:
    """The explorer's server on a bound socket (port 0: a free one)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0):
        try:
            import uvicorn
        except ImportError:  # pragma: no cover - the extra is installed where the explorer runs
            raise ImportError(_extra()) from None

        self.sock = _socket(host, port)
        self.host, self.port = host, self.sock.getsockname()[1]
        # A short graceful shutdown: a stop (Ctrl-C, SIGTERM) waits at most this long for
        # open connections, whose work is cancelled with them.
        self._server = uvicorn.Server(uvicorn.Config(_app(self.host, self.port), log_level="warning",
                                                     lifespan="off", timeout_graceful_shutdown=1,
                                                     timeout_keep_alive=2))
        self.thread: Optional[threading.Thread] = None

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    def run(self) -> None:
        """Serve in this thread until interrupted."""
        self._server.run(sockets=[self.sock])

    def start(self) -> "Server":
        """Serve in a background thread (the notebook's way)."""
        self.thread = threading.Thread(target=self.run, daemon=True, name="shoulderfire-explore")
        self.thread.start()
        import time

        for _ in range(200):  # until it answers
            if self._server.started:
                break
            time.sleep(0.01)
        return self

    def stop(self) -> None:
        self._server.should_exit = True
        if self.thread is not None:
            self.thread.join(timeout=5)
        self.sock.close()


def serve(host: str = "127.0.0.1", port: int = 0, open_browser: bool = True) -> None:
    """Run the explorer until Ctrl-C or SIGTERM (the ``shoulderfire explore`` command)."""
    if host not in _LOOPBACK:
        print(f"warning: the explorer listens on {host}: anyone who can reach this machine can use it",
              file=sys.stderr)
    server = Server(host, port)
    print(f"shoulderfire explorer at {server.url} (Ctrl-C stops it)", flush=True)
    if open_browser:
        threading.Timer(0.5, webbrowser.open, [server.url]).start()
    try:
        server.run()
    except KeyboardInterrupt:  # pragma: no cover - interactive
        pass
    finally:
        server.sock.close()


_NOTEBOOK: Dict[str, Server] = {}


def explore(port: int = 0, width: int = 1280, height: int = 820) -> Any:
    """The explorer inside a Jupyter notebook: starts the server once in the background
    (127.0.0.1) and returns an IFrame showing it (outside IPython: the URL)."""
    server = _NOTEBOOK.get("server")
    if server is None:
        server = _NOTEBOOK.setdefault("server", Server("127.0.0.1", port).start())
    try:
        from IPython.display import IFrame  # type: ignore[import-not-found, unused-ignore]
    except ImportError:
        return server.url
    return IFrame(server.url, width=width, height=height)

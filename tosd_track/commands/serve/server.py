"""The HTTP side of ``serve``: the standard library's threading server, bound to 127.0.0.1 by
default, answering with :class:`~.app.App`; Ctrl-C (or SIGTERM) stops it within about a
second, every job stopped first (exports already written stay complete: they are renamed
into place only when whole)."""

from __future__ import annotations

import contextlib
import ipaddress
import signal
import sys
import threading
import warnings
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from types import FrameType
from urllib.parse import parse_qsl, urlsplit

from ...errors import ConfigError, InputPathError
from ...registry import validate_tracker_name
from .app import App, ServeSettings, _error
from .inputs import kind_of, resolve_input

__all__ = ["is_loopback", "make_server", "serve"]

_MAX_JSON = 64 * 1024  # bytes a JSON request body may have


class _Handler(BaseHTTPRequestHandler):
    app: App
    server_version = "tosd-track"
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: object) -> None:  # quiet: the page says it all
        pass

    def _send(self, answer: tuple[int, str, bytes]) -> None:
        status, kind, body = answer
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        if kind.startswith("text/html"):
            self.send_header(
                "Content-Security-Policy",
                "default-src 'self'; img-src 'self' blob:; connect-src 'self'",
            )
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _split(self) -> tuple[str, dict[str, str]]:
        url = urlsplit(self.path)
        return url.path, dict(parse_qsl(url.query))

    def do_GET(self) -> None:
        path, query = self._split()
        self._send(self.app.get(path, query))

    do_HEAD = do_GET

    def do_POST(self) -> None:
        path, query = self._split()
        limit = self.app.settings.max_upload if path == "/api/uploads" else _MAX_JSON
        try:
            length = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            length = -1
        if length < 0 or length > limit:
            self.close_connection = True
            what = "an upload" if path == "/api/uploads" else "a request"
            self._send(_error(413, f"{what} of {length} bytes: the limit is {limit} bytes"))
            return
        self._send(self.app.post(path, query, self.rfile.read(length)))


def is_loopback(host: str) -> bool:
    """Whether ``host`` is this machine alone (``localhost``, 127.0.0.0/8, ``::1``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def make_server(
    settings: ServeSettings, host: str = "127.0.0.1", port: int = 8765
) -> tuple[ThreadingHTTPServer, App]:
    """A server (not yet serving) and its app; port 0 takes a free one (``server_address``)."""
    app = App(settings)
    handler = type("Handler", (_Handler,), {"app": app})
    srv = ThreadingHTTPServer((host, port), handler)
    srv.daemon_threads = True
    return srv, app


def _settings(
    input: str | Path, out: str | Path, tracker: str, max_upload_mb: float
) -> ServeSettings:
    validate_tracker_name(tracker)
    if not max_upload_mb > 0:
        raise ConfigError(f"--max-upload {max_upload_mb:g}: must be positive (MB)")
    path = Path(input)
    if not path.exists():
        raise InputPathError(f"{input}: no such file or folder")
    root, first = (path, "") if path.is_dir() else (path.parent, path.name)
    if path.is_dir() and kind_of(path) in ("sequence", "frames"):
        first = "."  # the folder is the input itself
    if first:
        resolve_input(root, first)
    mb = int(max_upload_mb * 1024 * 1024)
    return ServeSettings(root, Path(out), first, mb, tracker, single=path.is_file())


def serve(
    input: str | Path = ".",
    host: str = "127.0.0.1",
    port: int = 8765,
    out: str | Path = "out/serve",
    tracker: str = "tosd:fusion",
    max_upload_mb: float = 512.0,
    ready: Callable[[str], None] | None = None,
) -> None:
    """Serve the page for ``input`` (a folder whose inputs the page may open, or one video,
    frame folder or sequence, whose folder the page may then list) on ``host``:``port`` until
    Ctrl-C or SIGTERM; ``ready(url)`` is called once it listens. A host other than a loopback
    one gives a warning: anyone who reaches it can read the videos under ``input``."""
    settings = _settings(input, out, tracker, max_upload_mb)
    if not is_loopback(host):
        warnings.warn(
            f"--host {host}: the page, the frames under {settings.root} and its exports are open "
            "to every machine that reaches this address (no password)",
            stacklevel=2,
        )
    try:
        srv, app = make_server(settings, host, port)
    except OSError as exc:
        raise ConfigError(f"--host {host} --port {port}: cannot listen ({exc.strerror})") from None
    url = f"http://{host}:{srv.server_address[1]}/"
    if ready is not None:
        ready(url)
    stop = threading.Event()

    def handler(signum: int, frame: FrameType | None) -> None:
        stop.set()
        threading.Thread(target=srv.shutdown, daemon=True).start()

    old = {}
    if threading.current_thread() is threading.main_thread():
        old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        srv.serve_forever(poll_interval=0.1)
    finally:
        app.stop_all()
        srv.server_close()
        for s, h in old.items():
            signal.signal(s, h)
        with contextlib.suppress(Exception):
            sys.stderr.flush()

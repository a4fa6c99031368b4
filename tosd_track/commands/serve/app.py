"""The JSON API of ``serve`` (``/api/...``), independent of HTTP: each call takes the request's
parts and answers ``(status, content type, body)``; every input error is a JSON
``{"error": "..."}`` with status 400 (404 for what does not exist), and the server runs on."""

from __future__ import annotations

import json
import re
import threading
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ...errors import ConfigError, InputPathError, TosdError
from ...registry import known_trackers
from .export import export_job
from .inputs import Clip, list_folder, resolve_input
from .jobs import Job, check_box

__all__ = ["Answer", "App", "ServeSettings"]

Answer = tuple[int, str, bytes]
_JSON = "application/json"
_STATIC = {
    "/": "index.html",
    "/app.js": "app.js",
    "/style.css": "style.css",
    "/favicon.svg": "favicon.svg",
}
_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".svg": "image/svg+xml",
}
_UPLOAD_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,120}$")


@dataclass(frozen=True)
class ServeSettings:
    """``root``: the folder whose files the page may open (INPUT, or the folder of an INPUT
    file); ``first``: the input to open at start (relative to ``root``; "" for none); ``out``:
    where exports go (uploads in ``out/uploads``); ``max_upload``: bytes an upload may have;
    ``tracker``: the tracker the page proposes; ``single``: INPUT was one file, the only one
    the page may open (with uploads)."""

    root: Path
    out: Path
    first: str = ""
    max_upload: int = 512 * 1024 * 1024
    tracker: str = "tosd:fusion"
    single: bool = False


def _json(status: int, data: Any) -> Answer:
    return status, _JSON, json.dumps(data).encode()


def _error(status: int, message: str) -> Answer:
    return _json(status, {"error": message})


class App:
    """Opened inputs and jobs, shared by the server's threads."""

    def __init__(self, settings: ServeSettings) -> None:
        self.settings = settings
        self.uploads = settings.out / "uploads"
        self.clips: dict[str, Clip] = {}
        self.jobs: dict[str, Job] = {}
        self._lock = threading.Lock()

    # -- helpers ----------------------------------------------------------------------------

    def clip(self, name: str) -> Clip:
        s = self.settings
        if s.single and name != s.first and not name.startswith("upload:") and "://" not in name:
            raise InputPathError(f"{name}: this server opens {s.first} only")
        source = resolve_input(s.root, name, self.uploads)
        key = str(source)
        with self._lock:
            hit = self.clips.get(key)
        if hit is not None and not hit.live:
            return hit
        clip = Clip(source)
        with self._lock:
            return self.clips.setdefault(key, clip) if not clip.live else clip

    def job(self, jid: str) -> Job:
        with self._lock:
            job = self.jobs.get(jid)
        if job is None:
            raise KeyError(f"no job {jid}")
        return job

    def stop_all(self, timeout: float = 1.5) -> None:
        """Stop every job and wait for them (``timeout`` seconds in all, about)."""
        with self._lock:
            jobs = list(self.jobs.values())
        for j in jobs:
            j.stop()
        per = timeout / max(len(jobs), 1)
        for j in jobs:
            j.join(per)
        for c in list(self.clips.values()):
            c.close()

    # -- the API -----------------------------------------------------------------------------

    def get(self, path: str, query: dict[str, str]) -> Answer:
        try:
            return self._get(path, query)
        except KeyError as exc:
            return _error(404, str(exc.args[0]))
        except TosdError as exc:
            return _error(404 if isinstance(exc, InputPathError) else 400, str(exc))

    def post(self, path: str, query: dict[str, str], body: bytes) -> Answer:
        try:
            return self._post(path, query, body)
        except KeyError as exc:
            return _error(404, str(exc.args[0]))
        except TosdError as exc:
            return _error(400, str(exc))

    def _get(self, path: str, q: dict[str, str]) -> Answer:
        if path in _STATIC:
            name = _STATIC[path]
            data = resources.files(__package__).joinpath("static", name).read_bytes()
            return 200, _TYPES[Path(name).suffix], data
        if path == "/api/settings":
            s = self.settings
            return _json(
                200,
                {
                    "input": s.first,
                    "tracker": s.tracker,
                    "trackers": known_trackers(),
                    "max_upload": s.max_upload,
                },
            )
        if path == "/api/inputs":
            entries = list_folder(self.settings.root, q.get("dir", ""))
            if self.settings.single:
                entries = [e for e in entries if e.path == self.settings.first]
            return _json(200, {"dir": q.get("dir", ""), "entries": [asdict(e) for e in entries]})
        if path == "/api/input":
            clip = self.clip(q.get("input", ""))
            return _json(200, _clip_json(q.get("input", ""), clip))
        m = re.fullmatch(r"/api/frames/(\d+)\.jpg", path)
        if m:
            return 200, "image/jpeg", self.clip(q.get("input", "")).jpeg(int(m.group(1)))
        if path == "/api/jobs":
            with self._lock:
                jobs = list(self.jobs.values())
            return _json(200, {"jobs": [j.state_json() for j in jobs]})
        m = re.fullmatch(r"/api/jobs/(\w+)(/boxes\.csv|/frames/(\d+)\.jpg)?", path)
        if m:
            job = self.job(m.group(1))
            if m.group(2) is None:
                return _json(200, job.state_json())
            if m.group(3) is not None:
                return 200, "image/jpeg", job.frame_jpeg(int(m.group(3)))
            return 200, "text/csv; charset=utf-8", job.csv_text().encode()
        m = re.fullmatch(r"/api/files/([^/]+)", path)
        if m:
            return self._download(m.group(1))
        raise KeyError(f"{path}: not found")

    def _download(self, name: str) -> Answer:
        from ...files.outputs import OutputManifest

        manifest = OutputManifest(self.settings.out)
        path = self.settings.out / name
        if name.startswith(".") or not manifest.ours(path):
            raise KeyError(f"{name}: no such export")
        kinds = {".csv": "text/csv", ".txt": "text/plain", ".json": _JSON, ".mp4": "video/mp4"}
        return 200, kinds.get(path.suffix, "application/octet-stream"), path.read_bytes()

    def _post(self, path: str, q: dict[str, str], body: bytes) -> Answer:
        if path == "/api/uploads":
            return self._upload(q.get("name", ""), body)
        try:
            data = json.loads(body or b"{}")
        except (ValueError, UnicodeDecodeError):
            raise ConfigError("the request body is not JSON") from None
        if not isinstance(data, dict):
            raise ConfigError("the request body must be a JSON object")
        if path == "/api/jobs":
            return _json(201, self._new_job(data).state_json())
        m = re.fullmatch(r"/api/jobs/(\w+)/(stop|export)", path)
        if m:
            job = self.job(m.group(1))
            if m.group(2) == "stop":
                job.stop()
                job.join(5.0)
                return _json(200, job.state_json())
            if job.state == "running":
                raise ConfigError(f"job {job.id} is running: stop it or wait until it is done")
            video = bool(data.get("video", True)) and not job.clip.live
            files = export_job(job, self.settings.out, video, bool(data.get("force", False)))
            return _json(200, {"files": [p.name for p in files], "folder": str(self.settings.out)})
        raise KeyError(f"{path}: not found")

    def _new_job(self, data: dict[str, Any]) -> Job:
        name = data.get("input")
        if not isinstance(name, str) or not name:
            raise ConfigError('"input": expected a path inside the input folder or a stream URL')
        tracker = data.get("tracker", self.settings.tracker)
        if not isinstance(tracker, str):
            raise ConfigError(f'"tracker" {tracker!r}: expected a name such as tosd:fusion')
        start, limit = data.get("start", 0), data.get("max_frames")
        if isinstance(start, bool) or not isinstance(start, int):
            raise ConfigError(f'"start" {start!r}: expected a frame number (0-based)')
        if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int)):
            raise ConfigError(f'"max_frames" {limit!r}: expected a number of frames')
        after = None if data.get("after") is None else self.job(str(data["after"]))
        clip = self.clip(name)
        box = None if data.get("box") is not None else clip.init_box(start)
        if data.get("box") is None and after is not None and after.rows():
            last = [r for r in after.rows() if r.frame < start] or after.rows()
            box = last[-1].box  # resume: from the box held at the frame before
        if box is None:
            box = check_box(data.get("box"), clip.size)
        job = Job(clip, name, box, tracker, start, after, limit)
        with self._lock:
            self.jobs[job.id] = job
        return job

    def _upload(self, name: str, body: bytes) -> Answer:
        if not _UPLOAD_NAME.fullmatch(name):
            raise ConfigError(f"upload name {name!r}: letters, digits, '.', '_', '-' only")
        self.uploads.mkdir(parents=True, exist_ok=True)
        from ...files.atomic import atomic_write_bytes

        atomic_write_bytes(self.uploads / name, body)
        with self._lock:  # a file uploaded again under its name is opened afresh
            self.clips.pop(str((self.uploads / name).resolve()), None)
        try:
            clip = self.clip(f"upload:{name}")
        except TosdError:
            (self.uploads / name).unlink(missing_ok=True)
            raise
        return _json(201, _clip_json(f"upload:{name}", clip))


def _clip_json(name: str, clip: Clip) -> dict[str, Any]:
    return {
        "input": name,
        "name": clip.name,
        "frames": clip.total,
        "fps": clip.fps,
        "width": clip.size[0],
        "height": clip.size[1],
        "live": clip.live,
        "box": None if clip.first_box is None else list(clip.first_box),
        "ground_truth": clip.gt is not None,
    }

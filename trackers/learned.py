"""OpenCV's learned trackers: NanoTrack (``cv:Nano``), VitTrack (``cv:Vit``) and DaSiamRPN
(``cv:DaSiamRPN``), each running ONNX model files the user downloads once.

The folder holding the model files is, in order: the ``models`` argument (``--models DIR``), the
``TOSD_TRACK_MODELS`` environment variable, and ``models = "DIR"`` in the user config file
``$XDG_CONFIG_HOME/tosd-track/config.toml`` (default ``~/.config/tosd-track/config.toml``; a
relative folder there is relative to the file). The first of these that is set is the one looked
in. :func:`check_models` loads the files and tracks one synthetic frame with them, so that a
missing file, a file that is not ONNX or a model for another tracker is refused before any run
starts, in one line. The result's ``score`` is the tracker's own ``getTrackingScore()``.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from tosd_track.datasets.frames import quiet_opencv
from tosd_track.errors import ConfigError
from tosd_track.tracker.config import tomllib
from tosd_track.tracker.tosd_tracker import TrackResult

from .opencv import OpenCVTracker

__all__ = [
    "CONFIG_FILE_ENV",
    "LEARNED_TRACKERS",
    "MODELS_ENV",
    "LearnedTracker",
    "check_models",
    "find_models",
    "models_folder",
    "user_config_file",
]

MODELS_ENV = "TOSD_TRACK_MODELS"
CONFIG_FILE_ENV = "XDG_CONFIG_HOME"


@dataclass(frozen=True)
class _Spec:
    """A learned tracker: its cv2 class, its parameters' file names (alternatives in order) and
    where to download them."""

    cls: str
    files: tuple[tuple[str, tuple[str, ...]], ...]  # (Params attribute, file names)
    source: str


_SPECS = {
    "Nano": _Spec(
        "TrackerNano",
        (
            ("backbone", ("nanotrack_backbone_sim.onnx",)),
            ("neckhead", ("nanotrack_head_sim.onnx",)),
        ),
        "https://github.com/HonglinChu/SiamTrackers/tree/master/NanoTrack/models/nanotrackv2",
    ),
    "Vit": _Spec(
        "TrackerVit",
        (("net", ("vitTracker.onnx", "object_tracking_vittrack_2023sep.onnx")),),
        "https://github.com/opencv/opencv_zoo/tree/main/models/object_tracking_vittrack",
    ),
    "DaSiamRPN": _Spec(
        "TrackerDaSiamRPN",
        (
            ("model", ("dasiamrpn_model.onnx",)),
            ("kernel_r1", ("dasiamrpn_kernel_r1.onnx",)),
            ("kernel_cls1", ("dasiamrpn_kernel_cls1.onnx",)),
        ),
        "the links in OpenCV's samples/dnn/dasiamrpn_tracker.cpp",
    ),
}

#: the learned trackers by their ``cv:`` name
LEARNED_TRACKERS = tuple(_SPECS)


def user_config_file() -> Path:
    """``$XDG_CONFIG_HOME/tosd-track/config.toml`` (``~/.config/...`` when unset)."""
    base = os.environ.get(CONFIG_FILE_ENV) or str(Path.home() / ".config")
    return Path(base) / "tosd-track" / "config.toml"


def _config_models(path: Path) -> Path | None:
    """The ``models`` folder of the user config file (None when the file or the key is absent)."""
    if not path.is_file():
        return None
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    unknown = sorted(set(data) - {"models"})
    if unknown:
        raise ConfigError(f"{path}: unknown keys: {', '.join(unknown)} (known: models)")
    if "models" not in data:
        return None
    value = data["models"]
    if not isinstance(value, str) or not value:
        raise ConfigError(f"{path}: models must be a folder path (a string), got {value!r}")
    folder = Path(value).expanduser()
    return folder if folder.is_absolute() else path.parent / folder


def models_folder(models: str | Path | None = None) -> tuple[Path | None, str]:
    """The model folder and where it came from (``--models``, ``$TOSD_TRACK_MODELS`` or the
    config file); ``(None, what was tried)`` when none of them names one."""
    if models is not None and str(models):
        return Path(models).expanduser().absolute(), "--models"
    env = os.environ.get(MODELS_ENV)
    if env:
        return Path(env).expanduser().absolute(), f"${MODELS_ENV}"
    cfg = user_config_file()
    found = _config_models(cfg)
    if found is not None:
        return found.absolute(), str(cfg)
    return None, f"no --models, no ${MODELS_ENV}, no models in {cfg}"


def _spec(name: str) -> _Spec:
    if name not in _SPECS:
        raise ConfigError(f"unknown learned tracker {name!r}; known: {', '.join(_SPECS)}")
    return _SPECS[name]


def _wanted(spec: _Spec) -> str:
    return " and ".join(" or ".join(names) for _, names in spec.files)


def find_models(name: str, models: str | Path | None = None) -> dict[str, Path]:
    """The model file of each parameter of learned tracker ``name`` (``"Nano"``...); a one-line
    :class:`ConfigError` naming the files, where they were looked for and where to get them."""
    spec = _spec(name)
    folder, where = models_folder(models)
    get = (
        f"download them from {spec.source} and give their folder with --models DIR, "
        f'${MODELS_ENV} or models = "DIR" in {user_config_file()}'
    )
    if folder is None:
        raise ConfigError(f"cv:{name} needs {_wanted(spec)} ({where}); {get}")
    found: dict[str, Path] = {}
    for attr, names in spec.files:
        hit = next((folder / n for n in names if (folder / n).is_file()), None)
        if hit is None:
            raise ConfigError(
                f"cv:{name} needs {_wanted(spec)}: {' or '.join(names)} is not in {folder} "
                f"(from {where}); {get}"
            )
        found[attr] = hit
    return found


def _cv_reason(exc: cv2.error) -> str:
    """OpenCV's message without its source location: ``Can't read ONNX file: ...``."""
    text = " ".join(str(exc).split())
    found = re.search(r"error: \([^)]*\) (.*?)(?: in function .*)?$", text)
    return found.group(1) if found else text


def _create(name: str, files: dict[str, Path]) -> object:
    spec = _spec(name)
    params = getattr(cv2, f"{spec.cls}_Params")()
    for attr, path in files.items():
        setattr(params, attr, str(path))
    with quiet_opencv():  # its notes on unsupported DNN targets stay out of stderr
        return getattr(cv2, spec.cls).create(params)


_CHECKED: dict[tuple[str, tuple[Path, ...]], bool] = {}


def check_models(name: str, models: str | Path | None = None) -> dict[str, Path]:
    """Find ``name``'s model files, load them and track one synthetic frame with them (once per
    process and set of files); a one-line :class:`ConfigError` where any of that fails."""
    files = find_models(name, models)
    key = (name, tuple(files.values()))
    if key in _CHECKED:
        return files
    frame = np.random.default_rng(0).integers(0, 256, (240, 320, 3), dtype=np.uint8)
    try:
        tracker = _create(name, files)
        with quiet_opencv():
            tracker.init(frame, (120, 90, 60, 50))  # type: ignore[attr-defined]
            tracker.update(frame)  # type: ignore[attr-defined]
    except cv2.error as exc:
        shown = ", ".join(str(p) for p in files.values())
        raise ConfigError(
            f"cv:{name}: the model files {shown} do not load as {spec_name(name)}'s "
            f"({_cv_reason(exc)}); get them from {_spec(name).source}"
        ) from None
    _CHECKED[key] = True
    return files


def spec_name(name: str) -> str:
    """OpenCV's class name of learned tracker ``name`` (``TrackerNano``)."""
    return f"cv2.{_spec(name).cls}"


class LearnedTracker(OpenCVTracker):
    """A learned OpenCV tracker (``"Nano"``, ``"Vit"``, ``"DaSiamRPN"``) with its model files
    (:func:`find_models`); ``score`` is its ``getTrackingScore()``, ``lost`` its ``update``'s
    failure (the box is then the last one it found)."""

    def __init__(self, name: str, models: str | Path | None = None) -> None:
        files = check_models(name, models)
        self.name = name
        self._factory = lambda: _create(name, files)
        self._box = (0.0, 0.0, 0.0, 0.0)

    def update(self, frame: NDArray[np.uint8]) -> TrackResult:
        ok, box = self._tracker.update(frame)  # type: ignore[attr-defined]
        score = float(self._tracker.getTrackingScore())  # type: ignore[attr-defined]
        if ok and box[2] > 0 and box[3] > 0:
            self._box = tuple(float(v) for v in box)  # type: ignore[assignment]
        return TrackResult(self._box, score if np.isfinite(score) else 0.0, not ok, self._box)

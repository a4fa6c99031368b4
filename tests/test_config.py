"""The tracker's configuration: one source of truth (the dataclass defaults are ``fusion``, the
variants list what they change), declared ranges and choices, and the segmenter and the cues
chosen by name."""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

import cv2
import numpy as np
import pytest

from tosd_track.descriptors import hsv_bin_index
from tosd_track.descriptors.fusion import CUES, Cue, CueInput, register_cue
from tosd_track.descriptors.keypoints import DETECTORS
from tosd_track.descriptors.objects import describe_masks
from tosd_track.errors import ConfigError
from tosd_track.tracker.config import (
    CONFIG_DIR,
    Range,
    TrackerConfig,
    available_configs,
    check_types,
    config_table,
    load_config,
    tomllib,
)
from tosd_track.tracker.segmentation import (
    SEGMENTERS,
    GridSegmenter,
    SuperpixelSegmenter,
    register_segmenter,
)
from tosd_track.tracker.tosd_tracker import Tracker

from .conftest import REPO, run_cli

FIELDS = {f.name: f for f in dataclasses.fields(TrackerConfig)}
HINTS = typing.get_type_hints(TrackerConfig)
RANGED = [name for name, f in FIELDS.items() if "range" in f.metadata]
CHOICES = [name for name in FIELDS if get_origin(HINTS[name]) is Literal]
VARIANTS = [c for c in available_configs() if c != "fusion"]


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


# -- one source of truth ------------------------------------------------------------------------


def test_the_defaults_are_fusion() -> None:
    assert TrackerConfig() == load_config("fusion")


def test_the_defaults_are_what_the_cross_validated_tuning_chose() -> None:
    """configs/tune/tuned.toml is scripts/tune.py's --write: the default holds its keys, and
    its header holds the cross-validated figure it was chosen by."""
    tuned = CONFIG_DIR / "tune" / "tuned.toml"
    assert "cross-validated SR" in tuned.read_text()
    assert load_config(tuned) == dataclasses.replace(TrackerConfig(), name="tuned")
    assert tomllib.loads((CONFIG_DIR / "fusion.toml").read_text()) == {}


@pytest.mark.parametrize("name", VARIANTS)
def test_variants_list_only_what_they_change(name: str) -> None:
    path = CONFIG_DIR / f"{name}.toml"
    assert len(path.read_text().splitlines()) < 15
    data = tomllib.loads(path.read_text())
    assert data.pop("base") == "fusion"
    fusion = load_config("fusion")
    same = [
        k
        for k, v in data.items()
        if check_types(TrackerConfig, {k: v}, "")[k] == getattr(fusion, k)
    ]
    assert not same, f"{name}.toml restates fusion's {same}"
    cfg = load_config(name)
    assert cfg.name == name
    assert dataclasses.replace(cfg, name="fusion") != fusion
    assert {k for k in FIELDS if getattr(cfg, k) != getattr(fusion, k)} == set(data) | {"name"}


def test_fusion_learned_is_fusion_with_the_learned_descriptor() -> None:
    assert load_config("fusion-learned") == dataclasses.replace(
        TrackerConfig(), name="fusion-learned", descriptor="learned"
    )


def test_every_field_is_documented_and_bounded() -> None:
    for name, f in FIELDS.items():
        assert f.metadata.get("doc"), name
        tp = HINTS[name]
        numeric = tp in (int, float) or (get_origin(tp) is tuple and get_args(tp)[0] is int)
        if numeric:
            bounds = f.metadata["range"]
            assert math.isfinite(bounds.hi) and math.isfinite(bounds.lo), name
            defaults = f.default if isinstance(f.default, tuple) else (f.default,)
            assert all(v in bounds for v in defaults), name
    assert get_args(HINTS["salient_detector"]) == DETECTORS
    # the segmentation's own names for the SLIC variants
    from tosd_track.tracker.segmentation import SLIC_ALGORITHMS

    assert set(get_args(HINTS["superpixel_algorithm"])) == set(SLIC_ALGORITHMS)


def test_the_docs_table_is_generated() -> None:
    docs = (REPO / "docs" / "config.md").read_text()
    assert config_table() in docs, "regenerate docs/config.md: python -m tosd_track.tracker.config"


# -- bases --------------------------------------------------------------------------------------


def test_a_file_builds_on_a_base(tmp_path: Path) -> None:
    mine = tmp_path / "mine.toml"
    mine.write_text('base = "shape"\ntemplate_px = 48\n')
    cfg = load_config(mine)
    assert cfg == dataclasses.replace(load_config("shape"), name="mine", template_px=48)
    (tmp_path / "sub").mkdir()
    child = tmp_path / "sub" / "child.toml"
    child.write_text('base = "../mine.toml"\nn_candidates = 7\n')
    assert load_config(child) == dataclasses.replace(cfg, name="child", n_candidates=7)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('base = "nope"', "unknown configuration 'nope'; known: color, fusion"),
        ("base = 3", "{path}: base must be a configuration name or a TOML path, got 3"),
        ('base = "loop.toml"', "{path}: base 'loop.toml' includes this file again"),
        ('base = "gone.toml"', "{dir}/gone.toml: configuration file not found"),
        ('base = "bad.toml"', "{dir}/bad.toml: template_px must be in [8, 160], got 100000"),
    ],
)
def test_bad_bases_are_refused(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "loop.toml"
    path.write_text(text + "\n")
    (tmp_path / "bad.toml").write_text("template_px = 100000\n")
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    assert str(exc.value).startswith(message.format(path=path, dir=tmp_path))
    assert "\n" not in str(exc.value)


# -- declared ranges and choices ----------------------------------------------------------------


def _outside(bounds: Range, integer: bool) -> list[float]:
    """Values just outside ``bounds`` and far beyond its upper end."""
    if integer:
        return [int(bounds.lo) - 1, int(bounds.hi) + 1, 2**63 - 1]
    below = bounds.lo if bounds.lo_open else math.nextafter(bounds.lo, -math.inf)
    return [below, math.nextafter(bounds.hi, math.inf), 1e308]


def _value(name: str, item: float) -> Any:
    """``item`` as the value of field ``name`` (a tuple's first item)."""
    return (item, *FIELDS[name].default[1:]) if get_origin(HINTS[name]) is tuple else item


@pytest.mark.parametrize("name", RANGED)
def test_every_bound_is_refused_in_one_line(tmp_path: Path, name: str) -> None:
    bounds: Range = FIELDS[name].metadata["range"]
    integer = HINTS[name] is int or get_origin(HINTS[name]) is tuple
    each = " each" if get_origin(HINTS[name]) is tuple else ""
    path = tmp_path / "x.toml"
    for item in _outside(bounds, integer):
        value = _value(name, item)
        path.write_text(f"{name} = {_toml(value)}\n")
        with pytest.raises(ConfigError) as exc:
            load_config(path)
        shown = repr(list(value) if isinstance(value, tuple) else value)
        assert str(exc.value) == f"{path}: {name} must be in {bounds}{each}, got {shown}"
    # and both ends of a closed range pass the check (an open end is the value just inside)
    lo = (
        bounds.lo
        if not bounds.lo_open
        else (bounds.lo + 1 if integer else math.nextafter(bounds.lo, math.inf))
    )
    for item in (lo, bounds.hi):
        item = int(item) if integer else float(item)
        assert check_types(TrackerConfig, {name: _value(name, item)}, "x")


@pytest.mark.parametrize(
    ("line", "message"),
    [  # issue 28 item 9: each of these ran out of memory or time, or crashed, before
        ("search_factor = 1e6", "search_factor must be in [1, 8], got 1000000.0"),
        ("template_px = 100000", "template_px must be in [8, 160], got 100000"),
        ("shape_points = 1e9", "shape_points must be an int, got 1000000000.0"),
        ("shape_points = 1000000000", "shape_points must be in [3, 256], got 1000000000"),
        (
            "color_bins = [1e5, 1e5, 1e5]",
            "color_bins must be a list of 3 ints, got [100000.0, 100000.0, 100000.0]",
        ),
        ("color_bins = [100000, 8, 4]", "color_bins must be in [1, 32] each, got [100000, 8, 4]"),
        ("dsst_scales = 1000000001", "dsst_scales must be in [1, 65], got 1000000001"),
        (
            "superpixel_iterations = 1000000",
            "superpixel_iterations must be in [1, 10], got 1000000",
        ),
    ],
)
def test_the_reported_huge_values_are_refused(tmp_path: Path, line: str, message: str) -> None:
    path = tmp_path / "x.toml"
    path.write_text(line + "\n")
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    assert str(exc.value) == f"{path}: {message}"


@pytest.mark.parametrize("name", CHOICES)
def test_every_choice_is_declared(name: str) -> None:
    allowed = ", ".join(repr(a) for a in get_args(HINTS[name]))
    bad = 3 if isinstance(FIELDS[name].default, str) else "3"
    with pytest.raises(ConfigError) as exc:
        TrackerConfig(**{name: bad})
    assert str(exc.value) == f"config 'fusion': {name} must be one of {allowed}, got {bad!r}"
    for a in get_args(HINTS[name]):
        assert TrackerConfig(**{name: a}).__getattribute__(name) == a


def test_bound_error_through_the_command(tmp_path: Path) -> None:
    path = tmp_path / "huge.toml"
    path.write_text("search_factor = 1e6\n")
    out = run_cli("demo", "--config", str(path), "--out", str(tmp_path / "demo"))
    assert out.returncode == 2, out.stderr
    assert (
        out.stderr.strip()
        .splitlines()[-1]
        .endswith(f"{path}: search_factor must be in [1, 8], got 1000000.0")
    ), out.stderr
    assert "Traceback" not in out.stderr and not (tmp_path / "demo").exists()


# -- segmenters and cues by name ------------------------------------------------------------------


def _scene(n: int = 12) -> tuple[list[np.ndarray], tuple[float, float, float, float]]:
    """A red disc with a white cross moving right over a noisy green background."""
    rng = np.random.default_rng(3)
    frames = []
    for i in range(n):
        img = cv2.add(
            np.full((120, 160, 3), (40, 120, 40), np.uint8),
            rng.integers(0, 30, (120, 160, 3), dtype=np.uint8),
        )
        cx, cy = 40 + 2 * i, 60
        cv2.circle(img, (cx, cy), 14, (30, 30, 220), -1)
        cv2.line(img, (cx - 8, cy), (cx + 8, cy), (255, 255, 255), 2)
        frames.append(img)
    return frames, (26.0, 46.0, 28.0, 28.0)


def _boxes(tracker: Tracker) -> np.ndarray:
    frames, box = _scene()
    tracker.init(frames[0], box)
    return np.array([tracker.update(f).box for f in frames[1:]])


def test_segmenter_by_name(tmp_path: Path) -> None:
    assert isinstance(Tracker().segmenter, SuperpixelSegmenter)
    path = tmp_path / "grid.toml"
    path.write_text('segmenter = "grid"\nsuperpixel_size = 6\n')
    tracker = Tracker(path)
    assert isinstance(tracker.segmenter, GridSegmenter) and tracker.segmenter.region_size == 6
    boxes = _boxes(tracker)
    assert np.abs(boxes[-1, 0] + 14 - (40 + 2 * 11)) < 6  # it still follows the disc
    labels = GridSegmenter(6).segment(np.zeros((13, 20, 3), np.uint8))
    assert labels.shape == (13, 20) and labels.max() == 3 * 4 - 1 and labels[6, 6] == 5
    path.write_text('segmenter = "fastsam"\n')
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    assert str(exc.value) == f"{path}: segmenter must be one of 'superpixel', 'grid', got 'fastsam'"


def test_a_registered_segmenter_is_chosen_by_name(tmp_path: Path) -> None:
    made: list[int] = []

    class Halves:
        def segment(self, image: np.ndarray) -> np.ndarray:
            made.append(image.shape[0])
            return (
                (np.arange(image.shape[1])[None] * 2 // image.shape[1])
                .repeat(image.shape[0], 0)
                .astype(np.int32)
            )

    register_segmenter("halves", lambda cfg: Halves())
    try:
        path = tmp_path / "halves.toml"
        path.write_text('base = "color"\nsegmenter = "halves"\n')
        tracker = Tracker(path)
        assert isinstance(tracker.segmenter, Halves)
        _boxes(tracker)
        assert len(made) >= 12  # init and every update segmented with it
    finally:
        del SEGMENTERS["halves"]
    with pytest.raises(ConfigError, match="segmenter must be one of 'superpixel', 'grid'"):
        load_config(path)


def test_cues_by_name(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('cues = ["color"]\n')
    only = Tracker(path)
    assert only.config.cues == ("color",)
    # the colour cue alone is the default with the shape cue's weight 0: the same boxes
    zero = Tracker(dataclasses.replace(TrackerConfig(), w_shape=0.0))
    np.testing.assert_allclose(_boxes(only), _boxes(zero), atol=1e-9)
    for text, message in [
        (
            'cues = ["shape", "texture"]',
            "cues must be each one of 'shape', 'color', got ['shape', 'texture']",
        ),
        ("cues = []", "config 'c': cues must name each cue once, got []"),
        (
            'cues = ["color", "color"]',
            "config 'c': cues must name each cue once, got ['color', 'color']",
        ),
        (
            'cues = ["shape"]\nw_shape = 0',
            "config 'c': the cues' weights must sum to at least 0.001",
        ),
    ]:
        path.write_text(text + "\n")
        with pytest.raises(ConfigError) as exc:
            load_config(path)
        assert str(exc.value).endswith(message), str(exc.value)


def test_a_registered_cue_joins_the_descriptor() -> None:
    def grey_levels(x: CueInput) -> np.ndarray:
        """A histogram of the grey levels inside each mask, 8 bins, unit rows."""
        bins = (x.grey // 32).astype(np.intp)
        h = np.stack([np.bincount(bins[m], minlength=8) for m in x.masks]).astype(np.float64)
        return h / np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-12)

    register_cue(Cue("grey", grey_levels, lambda cfg: 0.5))
    try:
        cfg = dataclasses.replace(TrackerConfig(), cues=("shape", "color", "grey"))
        frames, (x, y, w, h) = _scene(2)
        img = frames[0]
        grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        masks = np.zeros((2, *grey.shape), bool)
        masks[0, int(y) : int(y + h), int(x) : int(x + w)] = True
        masks[1, 10:40, 100:130] = True
        wins = np.array([[x, y, w, h], [100, 10, 30, 30]], float)
        d = describe_masks(grey, hsv_bin_index(img, cfg.color_bins, False), masks, wins, cfg)
        assert d.names == ("shape", "color", "grey") and d.part("grey").shape == (2, 8)
        cos = d.fused[0] @ d.fused[1]
        parts = [p[0] @ p[1] for p in d.parts]
        expected = (0.2 * parts[0] + 0.8 * parts[1] + 0.5 * parts[2]) / 1.5
        assert cos == pytest.approx(expected)
        _boxes(Tracker(cfg))  # the tracker runs with three cues
    finally:
        del CUES["grey"]

"""Fuzzing the readers: any input gives a result or a :class:`TosdError`, never another exception
(issue 16). Examples are drawn deterministically (the suite's hypothesis profile)."""

from __future__ import annotations

import dataclasses
import io
import json
import math
import struct
import tempfile
import time
import typing
import warnings
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tosd_track.commands.bench import BenchConfig
from tosd_track.datasets import load_otb_sequence, load_pysot_json, load_vot_sequence
from tosd_track.errors import TosdError
from tosd_track.regions.lists import RegionList
from tosd_track.regions.mask_raster import toolkit_overlaps
from tosd_track.results import read_otb_result, read_vot_result
from tosd_track.results.multistart import read_region_file
from tosd_track.results.otb import read_times
from tosd_track.submission import check_archive
from tosd_track.tracker.config import TrackerConfig, load_config

from .conftest import write_images

FUZZ = settings(max_examples=150, suppress_health_check=[HealthCheck.too_slow])

# pieces of the numeric text files of the field, and the ways they go wrong
TOKENS = [*"0123456789", ",", "\t", " ", "\n", "\r\n", "-", ".", "e", "nan", "inf", "\ufeff", "+"]
numeric_text = st.lists(st.sampled_from(TOKENS), max_size=80).map("".join)
region_line = st.lists(
    st.one_of(
        st.integers(-1000, 1000).map(str),
        st.floats(allow_nan=True, allow_infinity=True).map(str),
        st.sampled_from(["nan", "", "x", "1e999"]),
    ),
    max_size=10,
).map(lambda vs: ",".join(vs))
lines_text = st.lists(region_line, max_size=6).map(lambda ls: "\n".join(ls))
any_text = st.one_of(numeric_text, lines_text, st.text(max_size=60))


def _accepts(fn: Callable[[], Any]) -> None:
    """``fn()`` returns or raises a TosdError; the error is one line."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            fn()
        except TosdError as exc:
            assert "\n" not in str(exc), repr(str(exc))


@pytest.fixture(scope="module")
def work() -> Iterator[Path]:
    # hypothesis replays a test many times in one function call: one folder per module
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        write_images(root / "otb" / "Seq" / "img", range(1, 4))
        write_images(root / "vot" / "seq" / "color", range(1, 4), digits=8)
        yield root


def _write(path: Path, data: str | bytes) -> Path:
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data, encoding="utf-8", newline="")
    return path


@FUZZ
@given(data=st.one_of(any_text, st.binary(max_size=120)))
def test_otb_ground_truth(work: Path, data: str | bytes) -> None:
    _write(work / "otb" / "Seq" / "groundtruth_rect.txt", data)
    _accepts(lambda: load_otb_sequence(work / "otb" / "Seq"))


@FUZZ
@given(data=st.one_of(any_text, st.binary(max_size=120)))
def test_vot_ground_truth(work: Path, data: str | bytes) -> None:
    _write(work / "vot" / "seq" / "groundtruth.txt", data)
    _accepts(lambda: load_vot_sequence(work / "vot" / "seq"))


@FUZZ
@given(data=st.one_of(any_text, st.binary(max_size=120)))
def test_otb_result_and_times(work: Path, data: str | bytes) -> None:
    path = _write(work / "r.txt", data)
    _accepts(lambda: read_otb_result(path))
    _accepts(lambda: read_times(path))


@FUZZ
@given(data=st.one_of(any_text, st.binary(max_size=120)))
def test_vot_result_text(work: Path, data: str | bytes) -> None:
    path = _write(work / "seq_001.txt", data)
    _accepts(lambda: read_vot_result(path))


frame = st.one_of(
    st.tuples(st.just(0), st.integers(0, 2**32 - 1)).map(lambda t: struct.pack("<BI", *t)),
    st.lists(st.floats(width=32), min_size=4, max_size=4).map(lambda v: struct.pack("<B4f", 1, *v)),
    st.lists(st.floats(width=32), max_size=12).map(
        lambda v: struct.pack(f"<BH{len(v)}f", 2, len(v) // 2, *v)
    ),
    st.binary(max_size=6),
)
trajectory = st.tuples(st.integers(-5, 5), st.integers(0, 20), st.lists(frame, max_size=8)).map(
    lambda t: struct.pack("<hI", t[0], t[1]) + b"".join(t[2])
)


@FUZZ
@given(data=st.one_of(trajectory, st.binary(max_size=120)))
def test_vot_result_binary(work: Path, data: bytes) -> None:
    path = _write(work / "seq_001.bin", data)
    _accepts(lambda: read_vot_result(path))


# the toolkit's binary trajectories (multistart and unsupervised runs): every region type,
# float32 extremes, masks of any size and run-length code, counts that lie, unknown types
mask_frame = st.tuples(
    st.integers(-(2**15), 2**15 - 1),
    st.integers(-(2**15), 2**15 - 1),
    st.integers(0, 2**16 - 1),
    st.integers(0, 2**16 - 1),
    st.lists(st.integers(0, 2**16 - 1), max_size=8),
    st.one_of(st.none(), st.integers(0, 2**16 - 1)),
).map(
    lambda t: struct.pack(
        f"<BhhHHH{len(t[4])}H", 3, *t[:4], len(t[4]) if t[5] is None else t[5], *t[4]
    )
)
region_frame = st.one_of(
    frame,
    mask_frame,
    st.lists(st.floats(width=32), min_size=6, max_size=12).map(
        lambda v: struct.pack(f"<BH{len(v) // 2 * 2}f", 2, len(v) // 2, *v[: len(v) // 2 * 2])
    ),
    st.integers(4, 255).map(lambda k: bytes([k])),
)
region_trajectory = st.tuples(
    st.one_of(st.none(), st.integers(0, 2**32 - 1)), st.lists(region_frame, max_size=8)
).map(lambda t: struct.pack("<hI", 1, len(t[1]) if t[0] is None else t[0]) + b"".join(t[1]))


def _read_and_score(path: Path) -> None:
    """Read a trajectory file as ``score vot --stack`` does and count its overlaps against a
    rectangle ground truth in a 32x24 image: each in [0, 1] (or NaN)."""
    regions = read_region_file(path)
    truth = RegionList.build([np.array([4.0, 4.0, 10.0, 8.0])] * len(regions))
    overlaps = toolkit_overlaps(regions, truth, (32, 24))
    assert overlaps.shape == (len(regions),)
    assert (np.isnan(overlaps) | ((overlaps >= 0) & (overlaps <= 1))).all(), overlaps


@FUZZ
@given(data=st.one_of(region_trajectory, st.binary(max_size=120)))
def test_region_binary_read_and_scored(work: Path, data: bytes) -> None:
    _accepts(lambda: _read_and_score(_write(work / "seq_00000000.bin", data)))


mask_line = st.lists(st.integers(-3, 40).map(str), min_size=4, max_size=9).map(
    lambda vs: "m" + ",".join(vs)
)


# rectangles and polygons of any floats (NaN, infinities, 1e308), the shapes scoring meets
shape_line = st.lists(st.floats(), min_size=4, max_size=8).map(
    lambda v: ",".join(map(str, v[: 4 if len(v) < 6 else len(v) // 2 * 2]))
)


@FUZZ
@given(data=st.lists(st.one_of(region_line, mask_line, shape_line), max_size=6).map("\n".join))
def test_region_text_read_and_scored(work: Path, data: str) -> None:
    _accepts(lambda: _read_and_score(_write(work / "seq_00000000.txt", data)))


# submission archives for `pack --check`: entries under the names the server expects and others,
# bodies of numeric text, every compression, and bytes of the zip changed anywhere
SEQ = "GOT-10k_Test_000001"
ENTRY_NAMES = [f"{SEQ}/{SEQ}_00{k}.txt" for k in (1, 2, 3)] + [
    f"{SEQ}/{SEQ}_time.txt",
    f"{SEQ}.txt",
    f"t/{SEQ}/{SEQ}_001.txt",
    f"{SEQ}/",
]
GOOD_BOXES = b"1,2,3,4\n1.5,2,3,4\n1,2,3,4.25\n"
entry_body = st.one_of(
    st.just(GOOD_BOXES),
    st.just(b"0.01\n0.02\n0.5\n"),
    any_text.map(lambda t: t.encode("utf-8", "surrogatepass")),
    st.binary(max_size=80),
)
entry_name = st.one_of(
    st.sampled_from(ENTRY_NAMES),
    st.text(
        st.characters(exclude_categories=["Cs"], exclude_characters="\x00"), min_size=1, max_size=8
    ),
)
COMPRESSIONS = [zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED, zipfile.ZIP_BZIP2, zipfile.ZIP_LZMA]


def _zip_bytes(
    entries: dict[str, bytes], compression: int, changes: list[tuple[int, int]]
) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression) as z:
        for name, body in entries.items():
            z.writestr(name, body)
    raw = bytearray(buf.getvalue())
    for at, value in changes:
        raw[at % len(raw)] = value
    return bytes(raw)


archive_bytes = st.builds(
    _zip_bytes,
    st.dictionaries(entry_name, entry_body, max_size=6),
    st.sampled_from(COMPRESSIONS),
    st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), max_size=3),
)


@pytest.fixture(scope="module")
def got_test(work: Path) -> Path:
    seq = work / "got" / SEQ
    write_images(seq, range(1, 4), digits=8)
    (seq / "groundtruth.txt").write_text("1,2,3,4\n")
    (work / "got" / "list.txt").write_text(f"{SEQ}\n")
    return work / "got"


@FUZZ
@given(data=st.one_of(archive_bytes, st.binary(max_size=200)))
def test_submission_archive_check(work: Path, got_test: Path, data: bytes) -> None:
    path = _write(work / "sub.zip", data)

    def check() -> None:
        result = check_archive("got10k", path, got_test)
        assert all("\n" not in p and p.startswith(f"{path}: ") for p in result.problems)

    _accepts(check)


json_value = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=5)
    ),
    max_leaves=20,
)
numbers = st.lists(st.one_of(st.integers(-10, 1000), st.floats()), max_size=9)
entry = st.fixed_dictionaries(
    {},
    optional={
        "video_dir": st.one_of(st.text(max_size=5), json_value),
        "init_rect": st.one_of(numbers, json_value),
        "img_names": st.one_of(st.lists(st.text(max_size=5), max_size=4), json_value),
        "gt_rect": st.one_of(st.lists(numbers, max_size=4), json_value),
        "attr": st.one_of(st.lists(st.text(max_size=5), max_size=3), json_value),
        "width": st.one_of(st.integers(-5, 2000), json_value),
        "height": st.one_of(st.integers(-5, 2000), json_value),
        "occlusion": st.one_of(st.lists(st.integers(-1, 2), max_size=4), json_value),
        "other": json_value,
    },
)
VALID = {
    "video_dir": "S",
    "init_rect": [1, 2, 3, 4],
    "img_names": ["a", "b"],
    "gt_rect": [[1, 2, 3, 4], [1, 2, 3, 4]],
    "attr": ["IV"],
    "width": 10,
    "height": 10,
    "occlusion": [0, 1],
}
# a valid entry with one field replaced: reaches the checks behind the structural ones
one_field_wrong = st.builds(
    lambda key, value: {**VALID, key: value},
    st.sampled_from([*VALID, "camera_motion"]),
    st.one_of(json_value, numbers, st.lists(numbers, min_size=2, max_size=2)),
)
dataset = st.dictionaries(
    st.text(max_size=6), st.one_of(one_field_wrong, entry, json_value), max_size=3
)


@FUZZ
@given(data=st.one_of(dataset, json_value))
def test_pysot_json_structures(work: Path, data: Any) -> None:
    path = _write(work / "d.json", json.dumps(data))
    _accepts(lambda: load_pysot_json(path))


@FUZZ
@given(data=st.one_of(any_text, st.binary(max_size=120)))
def test_pysot_json_bytes(work: Path, data: str | bytes) -> None:
    path = _write(work / "d.json", data)
    _accepts(lambda: load_pysot_json(path))


def _toml_value(v: Any) -> str:
    """A TOML literal of a scalar or a list (inline)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return (
            "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
        )
    if isinstance(v, int | str):
        return json.dumps(v)
    return "[" + ", ".join(_toml_value(x) for x in v) + "]"


toml_scalar = st.one_of(
    st.booleans(), st.integers(-(2**63), 2**63 - 1), st.floats(), st.text(max_size=8)
)
toml_value = st.one_of(toml_scalar, st.lists(toml_scalar, max_size=4))


def _toml(keys: list[str]) -> st.SearchStrategy[str]:
    mapping = st.dictionaries(st.sampled_from([*keys, "unknown_key"]), toml_value, max_size=4)
    return mapping.map(lambda m: "".join(f"{k} = {_toml_value(v)}\n" for k, v in m.items()))


TRACKER_KEYS = [f for f in TrackerConfig.__dataclass_fields__]
TRACKER_FIELDS = {f.name: f for f in dataclasses.fields(TrackerConfig)}
BENCH_KEYS = [f for f in BenchConfig.__dataclass_fields__ if f not in ("kind", "data")]


@FUZZ
@given(text=st.one_of(_toml([*TRACKER_KEYS, "base"]), any_text, st.binary(max_size=80)))
def test_tracker_toml(work: Path, text: str | bytes) -> None:
    path = _write(work / "t.toml", text)
    _accepts(lambda: load_config(path))


# issue 28 item 9: huge values (search_factor = 1e6, template_px = 100000, color_bins =
# [1e5, 1e5, 1e5], dsst_scales = 1000000001, ...) are refused when read, before any frame
huge_number = st.one_of(
    st.integers(1_000_001, 2**63 - 1), st.floats(1e6, 1e308), st.integers(-(2**63), -1)
)
huge_value = st.one_of(huge_number, st.lists(huge_number, min_size=3, max_size=3))
huge_toml = st.dictionaries(st.sampled_from(TRACKER_KEYS), huge_value, min_size=1, max_size=4)


@FUZZ
@given(values=huge_toml)
def test_tracker_toml_huge_values_are_refused(work: Path, values: dict[str, Any]) -> None:
    path = _write(work / "h.toml", "".join(f"{k} = {_toml_value(v)}\n" for k, v in values.items()))
    with pytest.raises(TosdError) as exc:
        load_config(path)
    assert "\n" not in str(exc.value) and str(exc.value).startswith(f"{path}: ")


def _in_range(name: str) -> st.SearchStrategy[Any]:
    """Any value field ``name`` declares acceptable (a choice, a number in its range)."""
    f = TRACKER_FIELDS[name]
    hint = typing.get_type_hints(TrackerConfig)[name]
    if typing.get_origin(hint) is Literal:
        return st.sampled_from([a for a in typing.get_args(hint) if a not in ("xfeat", "learned")])
    if isinstance(f.default, bool):
        return st.booleans()
    r = f.metadata["range"]
    if isinstance(f.default, tuple):
        return st.tuples(*[st.integers(int(r.lo), int(r.hi))] * 3)
    if isinstance(f.default, int):
        return st.integers(int(r.lo), int(r.hi))
    return st.floats(r.lo, r.hi, exclude_min=r.lo_open)


SETTABLE = [
    k
    for k, f in TRACKER_FIELDS.items()
    if "range" in f.metadata
    or isinstance(f.default, bool)
    or typing.get_origin(typing.get_type_hints(TrackerConfig)[k]) is Literal
]


@settings(max_examples=25, suppress_health_check=[HealthCheck.too_slow])
@given(
    values=st.lists(st.sampled_from(SETTABLE), min_size=1, max_size=5, unique=True).flatmap(
        lambda keys: st.fixed_dictionaries({k: _in_range(k) for k in keys})
    )
)
def test_any_config_in_range_tracks(values: dict[str, Any]) -> None:
    """A configuration inside the declared ranges is refused only for a relation between its
    keys (a TosdError); otherwise it tracks without an exception or a numeric warning."""
    import numpy as np

    from tosd_track.tracker.tosd_tracker import Tracker

    try:
        cfg = dataclasses.replace(TrackerConfig(), **values)
    except TosdError:
        return
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (48, 64, 3), dtype=np.uint8) for _ in range(3)]
    with warnings.catch_warnings():  # an overflow or a division by zero: a range too wide
        warnings.simplefilter("error", RuntimeWarning)
        tracker = Tracker(cfg)
        tracker.init(frames[0], (20.0, 14.0, 16.0, 12.0))
        for f in frames[1:]:
            r = tracker.update(f)
            assert 0 <= r.score <= 1


@FUZZ
@given(text=st.one_of(_toml(BENCH_KEYS), any_text), kind=st.sampled_from(["otb", "vot", 3]))
def test_bench_toml(work: Path, text: str | bytes, kind: Any) -> None:
    head = f"kind = {_toml_value(kind)}\ndata = {json.dumps(str(work))}\n"
    path = _write(work / "b.toml", head + text if isinstance(text, str) else text)
    _accepts(lambda: BenchConfig.from_toml(path))


# -- a loose time bound: one call on a 1 MB input -----------------------------------------------

MB = 1 << 20


def _megabyte(line: str) -> str:
    return line * (MB // len(line))


@pytest.mark.parametrize(
    ("name", "text", "read"),
    [
        ("otb result", _megabyte("1.5,2,3,4\n"), read_otb_result),
        ("otb result, one bad line at the end", _megabyte("1.5,2,3,4\n") + "x\n", read_otb_result),
        ("times", _megabyte("0.0123\n"), read_times),
        ("vot result", _megabyte("1,2,3,4,5,6,7,8\n"), read_vot_result),
        ("garbage", _megabyte("nan,-e\t1,,inf\n"), read_otb_result),
        ("one long line", "1," * (MB // 2), read_otb_result),
        (
            "json",
            json.dumps({"S": {"img_names": ["a"] * 40000, "gt_rect": [[1, 2, 3, 4]] * 40000}}),
            load_pysot_json,
        ),
        ("nested json", "[" * (MB // 2) + "]" * (MB // 2), load_pysot_json),
    ],
)
def test_one_megabyte_in_linear_time(
    work: Path, name: str, text: str, read: Callable[[Path], Any]
) -> None:
    path = _write(work / f"big_{read.__name__}.txt", text)
    assert path.stat().st_size >= MB // 2
    start = time.perf_counter()
    _accepts(lambda: read(path))
    # about 0.3-1 s alone; 2 s failed with the load at 10 on 2 cores (vot result: 2.4 s). A
    # reader quadratic in the lines would take minutes: 15 s tells one apart with room.
    took = time.perf_counter() - start
    assert took < 15.0, f"{name}: {took:.1f} s for 1 MB"

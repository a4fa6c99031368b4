"""Scoring published results against pysot dataset JSONs (issue: published results)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tosd_track.commands.score import score
from tosd_track.datasets import load_pysot_json
from tosd_track.errors import DatasetError
from tosd_track.results import write_otb_result

jsonschema = pytest.importorskip("jsonschema")
SCHEMA = json.loads(
    (
        Path(__file__).resolve().parents[1] / "tosd_track/report/schemas/report-v3.schema.json"
    ).read_text()
)


def _write_json(path: Path, data: dict) -> Path:
    path.write_text(json.dumps(data))
    return path


def _otb_entry(n: int, start: int = 1, folder: str = "Seq") -> dict:
    gt = [[10 + i, 5, 8, 8] for i in range(n)]
    return {
        "video_dir": folder,
        "init_rect": gt[0],
        "gt_rect": gt,
        "attr": ["Occlusion"],
        "img_names": [f"{folder}/img/{start + i:04d}.jpg" for i in range(n)],
    }


def test_json_quirks(tmp_path: Path) -> None:
    data = {
        "Tiger1": _otb_entry(4, start=6, folder="Tiger1"),
        "Jogging-1": _otb_entry(3, folder="Jogging"),
        "Board": {
            **_otb_entry(3, folder="Board"),
            "gt_rect": [[1, 2, 3, 4], [1, 2, 3, 4], [0, 0, 0, 0]],
        },
    }
    seqs = {
        s.name: s
        for s in load_pysot_json(_write_json(tmp_path / "OTB.json", data), images=tmp_path / "imgs")
    }
    assert seqs["Tiger1"].frames[0] == tmp_path / "imgs/Tiger1/img/0006.jpg"
    assert seqs["Jogging-1"].frames[0].parent.parent.name == "Jogging"
    assert seqs["Board"].boxes[-1].tolist() == [0, 0, 0, 0]
    assert seqs["Tiger1"].attributes == ("Occlusion",) and seqs["Tiger1"].size == (0, 0)
    vot = {
        "conduction1": {
            "video_dir": "c",
            "init_rect": [1, 2, 3, 4],
            "img_names": ["a", "b"],
            "gt_rect": [[1, 2, 3, 4], [2, 2, 3, 4]],
            "width": 50,
            "height": 40,
            "occlusion": [],
            "camera_motion": [0, 1],
        },
        "ants1": {
            "video_dir": "a",
            "init_rect": [0, 0, 10, 0, 10, 10, 0, 10],
            "img_names": ["x"],
            "gt_rect": [[0, 0, 10, 0, 10, 10, 0, 10]],
            "width": 50,
            "height": 40,
        },
    }
    c, a = load_pysot_json(_write_json(tmp_path / "VOT.json", vot))
    assert c.polygons is None and c.regions.shape == (2, 4) and c.size == (50, 40)
    assert list(c.tags) == ["camera_motion"]  # the empty occlusion list is ignored, as pysot does
    assert a.regions.shape == (1, 8) and a.init_box == pytest.approx((0, 0, 11, 11))


def test_json_errors(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="lacks the key 'gt_rect'"):
        load_pysot_json(_write_json(tmp_path / "a.json", {"S": {"img_names": []}}))
    with pytest.raises(DatasetError, match="not a pysot dataset"):
        load_pysot_json(_write_json(tmp_path / "b.json", [1, 2]))  # type: ignore[arg-type]
    bad = _otb_entry(3)
    bad["gt_rect"][1] = [1, 2, 3]
    with pytest.raises(DatasetError, match=r"sequence 'S': gt_rect\[1\] has 3 values"):
        load_pysot_json(_write_json(tmp_path / "c.json", {"S": bad}))
    (tmp_path / "d.json").write_text("{nope")
    with pytest.raises(DatasetError, match="not a JSON file"):
        load_pysot_json(tmp_path / "d.json")


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("width", "abc", "sequence 'S': width must be an integer >= 0, got 'abc'"),
        ("height", -1, "sequence 'S': height must be an integer >= 0, got -1"),
        ("width", True, "sequence 'S': width must be an integer >= 0, got True"),
        ("attr", 5, "sequence 'S': attr must be a list of strings, got 5"),
        ("attr", [1], "sequence 'S': attr must be a list of strings, got [1]"),
        ("init_rect", "abc", "sequence 'S': init_rect is not a list of numbers"),
        ("init_rect", [1, 2, 3], "sequence 'S': init_rect has 3 values"),
        ("init_rect", [1, 2, 3, 4, 5, 6, 7], "sequence 'S': init_rect has 7 values"),
        ("gt_rect", "abc", "sequence 'S': gt_rect must be a non-empty list"),
        ("gt_rect", [[1, 2, 3, 4], "x", [1, 2, 3, 4]], "sequence 'S': gt_rect[1] is not a list"),
        ("gt_rect", [[1, 2, 3, 4], [1, [2], 3, 4], [1, 2, 3, 4]], "gt_rect[1] is not a list"),
        ("gt_rect", [[1, 2, 3, 4], [1, 2, True, 4], [1, 2, 3, 4]], "gt_rect[1] is not a list"),
        ("gt_rect", [[1, 2, 3, 4]] * 2 + [[1, 2, 3, 1e400]], "gt_rect[2] has an infinite value"),
        ("img_names", "abc", "sequence 'S': img_names must be a list of strings"),
        ("img_names", [1, 2, 3], "sequence 'S': img_names must be a list of strings"),
        ("video_dir", 3, "sequence 'S': video_dir must be a string, got 3"),
        ("occlusion", 5, "sequence 'S': tag 'occlusion' must be a list of 0/1, got 5"),
        ("occlusion", [0, 2, 1], "sequence 'S': tag 'occlusion'[1] must be 0 or 1, got 2"),
    ],
)
def test_json_field_types(tmp_path: Path, field: str, value: object, message: str) -> None:
    """Every field of a wrong type is a DatasetError naming file, sequence and field (issue 16)."""
    entry = {**_otb_entry(3), field: value}
    path = _write_json(tmp_path / "x.json", {"S": entry})
    with pytest.raises(DatasetError) as exc:
        load_pysot_json(path)
    text = str(exc.value)
    assert text.startswith(f"{path}: ") and message in text and "\n" not in text, text


@pytest.mark.parametrize(
    "text", ["[" * 100_000 + "]" * 100_000, '{"S": ' + "[" * 100_000 + "]" * 100_000 + "}", "3"]
)
def test_json_deep_nesting_and_top_level(tmp_path: Path, text: str) -> None:
    (tmp_path / "x.json").write_text(text)
    with pytest.raises(DatasetError, match=r"x\.json: not a pysot dataset"):
        load_pysot_json(tmp_path / "x.json")


def test_json_triangle_init_rect_is_min_max(tmp_path: Path) -> None:
    entry = {
        "video_dir": "t",
        "init_rect": [500, 417, 548, 430, 520, 464],
        "img_names": ["a", "b"],
        "gt_rect": [[500, 417, 548, 430, 520, 464], [1, 2, 3, 4]],
        "width": 1000,
        "height": 800,
    }
    (seq,) = load_pysot_json(_write_json(tmp_path / "v.json", {"t": entry}))
    assert seq.init_box == pytest.approx((500, 417, 48, 47))


def test_json_nan_and_negative_ground_truth_warns_once(tmp_path: Path) -> None:
    entry = _otb_entry(6)
    entry["gt_rect"][2] = [1, 2, -3, 4]
    entry["gt_rect"][4] = [1, 2, 3, float("nan")]
    path = _write_json(tmp_path / "n.json", {"S": entry})
    with pytest.warns(UserWarning) as record:
        load_pysot_json(path)
    assert [str(w.message) for w in record] == [
        f"{path}: sequence 'S': 2 gt_rect entries are NaN or of negative size, the first "
        "gt_rect[2] (one-pass scoring counts them as misses)"
    ]


def test_missing_and_mismatched_results(tmp_path: Path) -> None:
    data = {f"S{i}": _otb_entry(10, folder=f"S{i}") for i in range(4)}
    js = _write_json(tmp_path / "d.json", data)
    gt = np.array(data["S0"]["gt_rect"], float)
    write_otb_result(tmp_path / "res/T", "S0", gt)
    write_otb_result(tmp_path / "res/T", "s1", gt[:9])  # one line short, other case
    write_otb_result(tmp_path / "res/T", "S2", gt[:5])  # far too short
    report = score("otb", tmp_path / "res", gt=js, out=tmp_path / "out")
    t = report["trackers"]["T"]["onepass"]
    assert t["sequences_scored"] == 2 and t["missing"] == ["S3"]
    assert "S2" in t["not_scored"]
    text = "\n".join(report["warnings"])
    assert "S3" in text and "9 result lines for 10" in text and "5 result lines for 10" in text
    jsonschema.validate(json.loads((tmp_path / "out/report.json").read_text()), SCHEMA)
    assert (tmp_path / "out/success.png").stat().st_size > 0 and (
        tmp_path / "out/report.md"
    ).is_file()


def test_published_otb_report(published: Path, tmp_path: Path) -> None:
    report = score("otb", published / "results/OTB100", gt=published / "OTB100.json", out=tmp_path)
    siamfc = report["trackers"]["SiamFC"]["onepass"]
    assert round(siamfc["sr"], 4) == 0.5868 and round(siamfc["pr"], 4) == 0.7716
    assert siamfc["sequences_scored"] == 100  # human4-2.txt and jogging_1.txt matched
    assert len(siamfc["success_curve"]) == 21 and len(siamfc["precision_curve"]) == 51
    assert "Human4-2" in siamfc["sequences"]
    jsonschema.validate(json.loads((tmp_path / "report.json").read_text()), SCHEMA)


@pytest.mark.parametrize(
    ("convention", "eao", "acc"), [("vot", 0.3355, 0.5854), ("pysot", 0.3406, 0.5831)]
)
def test_published_vot_cli(
    published: Path, tmp_path: Path, convention: str, eao: float, acc: float
) -> None:
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "tosd_track.commands.cli",
            "score",
            "vot",
            "--results",
            str(published / "results/VOT2018"),
            "--gt",
            str(published / "VOT2018.json"),
            "--convention",
            convention,
            "--out",
            str(tmp_path),
            "--summary",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    jsonschema.validate(report, SCHEMA)
    sb = report["trackers"]["siamban"]["baseline"]
    assert (round(sb["eao"], 4), round(sb["accuracy"], 4), sb["failures"]) == (eao, acc, 63)
    ocean = report["trackers"]["Ocean"]["baseline"]
    if convention == "vot":
        assert set(ocean["not_scored"]) == {"bag", "fish1"} and ocean["sequences_scored"] == 58
        assert "fish1_001.txt: 436 result lines for 366 ground-truth frames" in out.stderr
    else:
        assert (round(ocean["eao"], 4), round(ocean["accuracy"], 4), ocean["failures"]) == (
            0.3849,
            0.5859,
            47,
        )
    assert (tmp_path / "eao.png").is_file()


def test_pysot_lasot_json_absent_means_visible(tmp_path: Path) -> None:
    # pysot's LaSOT.json "absent" is 1 where the target is visible (its OPEBenchmark keeps the
    # frames with absent == 1): read as our tag, it is inverted
    entry = {**_otb_entry(4, folder="airplane-1"), "absent": [1, 1, 0, 1]}
    (seq,) = load_pysot_json(_write_json(tmp_path / "LaSOT.json", {"airplane-1": entry}))
    assert seq.tags["absent"].tolist() == [False, False, True, False]

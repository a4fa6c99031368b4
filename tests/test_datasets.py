from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from tosd_track.datasets import OTB_SPANS, load_otb, load_otb_sequence, load_vot, load_vot_sequence
from tosd_track.errors import DatasetError, FrameError, TosdError
from tosd_track.regions.shapes import init_box, polygons_to_boxes_area, polygons_to_boxes_minmax

from .conftest import write_images, write_otb_sequence


def _boxes(n: int) -> np.ndarray:
    return np.array([[10 + i, 5 + i, 8, 9] for i in range(n)], dtype=float)


@pytest.mark.parametrize(
    ("sep", "newline", "final"),
    [
        (",", "\n", True),
        ("\t", "\n", False),
        (" ", "\r\n", True),
        (", ", "\r\n", False),
        ("\t ", "\n", True),
    ],
)
def test_otb_separators_and_line_endings(
    tmp_path: Path, sep: str, newline: str, final: bool
) -> None:
    write_otb_sequence(tmp_path, "Seq", _boxes(5), sep=sep, newline=newline, final_newline=final)
    (seq,) = load_otb(tmp_path)
    assert seq.name == "Seq" and len(seq) == 5
    np.testing.assert_array_equal(seq.boxes, _boxes(5))
    assert seq.size == (32, 24)
    assert seq.frame(0).shape == (24, 32, 3)


def test_otb_five_digit_names(tmp_path: Path) -> None:
    write_otb_sequence(tmp_path, "Board", _boxes(3), digits=5)
    (seq,) = load_otb(tmp_path)
    assert [p.name for p in seq.frames] == ["00001.jpg", "00002.jpg", "00003.jpg"]


def test_otb_multi_target_names_like_pysot(tmp_path: Path) -> None:
    seq_dir = write_otb_sequence(tmp_path, "Jogging", _boxes(4), gt_name="groundtruth_rect.1.txt")
    (seq_dir / "groundtruth_rect.2.txt").write_text("\n".join("1,2,3,4" for _ in range(4)))
    seqs = load_otb(tmp_path)
    assert [s.name for s in seqs] == ["Jogging-1", "Jogging-2"]
    assert seqs[1].boxes[0].tolist() == [1, 2, 3, 4]
    assert seqs[0].frames == seqs[1].frames


@pytest.mark.parametrize("name", sorted(OTB_SPANS))
def test_otb_official_spans(tmp_path: Path, name: str) -> None:
    """Each entry of the start/end table: images from 1 to beyond the span, gt as OTB ships it."""
    span = OTB_SPANS[name]
    n_frames = (span.end - span.start + 1) if span.end else 40
    n_gt = n_frames + (span.start - span.gt_from)
    last_image = span.start + n_frames - 1 + (7 if span.end else 0)
    proper = {"david": "David", "tiger1": "Tiger1", "football1": "Football1"}.get(
        name, name.capitalize()
    )
    seq_dir = tmp_path / proper
    write_images(seq_dir / "img", range(1, last_image + 1))
    boxes = np.array([[span.gt_from + i, 0, 5, 5] for i in range(n_gt)], dtype=float)
    (seq_dir / "groundtruth_rect.txt").write_text(
        "\n".join(",".join(f"{v:g}" for v in b) for b in boxes)
    )
    (seq,) = load_otb_sequence(seq_dir)
    assert len(seq) == n_frames
    assert int(seq.frames[0].stem) == span.start
    assert int(seq.frames[-1].stem) == span.start + n_frames - 1
    # gt line k belongs to image gt_from + k: the first box is the start image's
    assert seq.boxes[0, 0] == span.start


def test_otb_spans_match_official_values() -> None:
    assert (OTB_SPANS["david"].start, OTB_SPANS["david"].end) == (300, 770)
    assert OTB_SPANS["blurcar1"].start == 247 and OTB_SPANS["blurcar3"].start == 3
    assert OTB_SPANS["blurcar4"].start == 18 and OTB_SPANS["football1"].end == 74
    assert OTB_SPANS["freeman3"].end == 460 and OTB_SPANS["freeman4"].end == 283
    assert OTB_SPANS["diving"].end == 215
    assert OTB_SPANS["tiger1"].start == 6 and OTB_SPANS["tiger1"].gt_from == 1


def test_otb_malformed_line_names_file_and_line(tmp_path: Path) -> None:
    seq = write_otb_sequence(tmp_path, "Seq", _boxes(3))
    (seq / "groundtruth_rect.txt").write_text("1,2,3,4\n1,2,x,4\n1,2,3,4\n")
    with pytest.raises(DatasetError, match=r"groundtruth_rect\.txt:2: expected 4 values"):
        load_otb(tmp_path)


def test_otb_count_mismatch_names_both_counts(tmp_path: Path) -> None:
    write_otb_sequence(tmp_path, "Seq", _boxes(5), n_images=7)
    with pytest.raises(DatasetError, match=r"sequence Seq: 5 ground-truth boxes .* 7 images"):
        load_otb(tmp_path)


def test_otb_missing_image_named(tmp_path: Path) -> None:
    seq = write_otb_sequence(tmp_path, "Seq", _boxes(5))
    (seq / "img" / "0003.jpg").unlink()
    with pytest.raises(DatasetError, match="first missing image number 3"):
        load_otb(tmp_path)


def test_unreadable_image_named(tmp_path: Path) -> None:
    seq = write_otb_sequence(tmp_path, "Seq", _boxes(3))
    (seq / "img" / "0002.jpg").write_bytes(b"not a jpeg")
    (s,) = load_otb(tmp_path)
    with pytest.raises(FrameError, match=r"0002\.jpg: cannot decode image"):
        s.frame(1)


def test_empty_and_missing_dataset_folders(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="no OTB sequences found"):
        load_otb(tmp_path)
    with pytest.raises(DatasetError, match="dataset folder not found"):
        load_otb(tmp_path / "nope")
    with pytest.raises(DatasetError, match=r"no list\.txt"):
        load_vot(tmp_path)
    assert issubclass(DatasetError, ValueError) and issubclass(DatasetError, TosdError)


def test_otb_folder_without_img_warns_unless_unrelated(tmp_path: Path) -> None:
    write_otb_sequence(tmp_path, "Good", _boxes(3))
    flat = tmp_path / "Flat"  # frames beside the ground truth, not in img/
    write_images(flat, range(1, 4))
    (flat / "groundtruth_rect.txt").write_text("1,2,3,4\n" * 3)
    (tmp_path / "NoImg").mkdir()
    (tmp_path / "NoImg" / "groundtruth_rect.1.txt").write_text("1,2,3,4\n")
    for quiet in (".cache", "notes"):  # hidden, and unrelated to any sequence
        (tmp_path / quiet).mkdir()
        (tmp_path / quiet / "readme.md").write_text("x")
    (tmp_path / "list.txt").write_text("Good\n")
    with pytest.warns(UserWarning) as record:
        (seq,) = load_otb(tmp_path)
    assert seq.name == "Good"
    assert sorted(str(w.message) for w in record) == [
        f"{tmp_path / name}: no img/ folder (the OTB layout is <Seq>/img/0001.jpg); "
        "sequence not loaded"
        for name in ("Flat", "NoImg")
    ]


def test_otb_nan_and_negative_ground_truth_warns_once(tmp_path: Path) -> None:
    boxes = _boxes(8)
    boxes[3] = [np.nan] * 4
    boxes[5, 2] = -4
    boxes[6, 3] = np.nan
    write_otb_sequence(tmp_path, "Seq", boxes)
    with pytest.warns(UserWarning) as record:
        (seq,) = load_otb(tmp_path)
    gt = tmp_path / "Seq" / "groundtruth_rect.txt"
    assert [str(w.message) for w in record] == [
        f"{gt}: 3 ground-truth boxes are NaN or of negative size, the first at line 4 "
        "(one-pass scoring counts them as misses)"
    ]
    assert np.isnan(seq.boxes[3]).all()
    # line numbers are the file's, also where the official span skips its first lines (Tiger1)
    boxes = _boxes(45)
    boxes[10] = [np.nan] * 4
    write_otb_sequence(tmp_path / "t", "Tiger1", boxes)
    with pytest.warns(UserWarning, match=r"1 ground-truth boxes .* first at line 11 "):
        load_otb(tmp_path / "t")


def test_otb_clean_ground_truth_gives_no_warning(tmp_path: Path) -> None:
    boxes = _boxes(4)
    boxes[-1] = 0  # all-zero: the toolkits' "no target" (Board, Twinnings), not a warning
    write_otb_sequence(tmp_path, "Seq", boxes)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_otb(tmp_path)


def _write_vot(
    root: Path, name: str, lines: list[str], color: bool, n_frames: int | None = None
) -> Path:
    seq = root / name
    write_images(seq / "color" if color else seq, range(1, (n_frames or len(lines)) + 1), digits=8)
    (seq / "groundtruth.txt").write_text("\n".join(lines) + "\n")
    return seq


def test_vot_layouts_polygons_rects_nan_and_tags(tmp_path: Path) -> None:
    _write_vot(
        tmp_path, "a", ["1,1,11,1,11,6,1,6", "2,2,12,2,12,7,2,7", "nan", "1,2,3,4"], color=True
    )
    seq_b = _write_vot(tmp_path, "b", ["3,4,5,6", "3,4,5,6"], color=False)
    (seq_b / "occlusion.tag").write_text("0\n1\n")
    (seq_b / "camera_motion.label").write_text("1\n1")
    (tmp_path / "list.txt").write_text("a\nb\n")
    a, b = load_vot(tmp_path)
    assert a.frames[0].parent.name == "color" and b.frames[0].parent.name == "b"
    assert a.polygons is not None and a.polygons.shape == (4, 8)
    np.testing.assert_allclose(a.boxes[0], [1, 1, 10, 5])
    assert np.isnan(a.boxes[2]).all()
    np.testing.assert_allclose(a.boxes[3], [1, 2, 3, 4])
    assert b.init_box == (3.0, 4.0, 5.0, 6.0)
    assert b.tags["occlusion"].tolist() == [False, True]
    assert b.tags["camera_motion"].tolist() == [True, True]


def test_vot_errors(tmp_path: Path) -> None:
    _write_vot(tmp_path, "a", ["1,1,11,1,11,6,1,6", "1,2,3"], color=True)
    with pytest.raises(
        DatasetError, match=r"groundtruth\.txt:2: expected 4 values .* got 3 values"
    ):
        load_vot_sequence(tmp_path / "a")
    _write_vot(tmp_path, "b", ["1,2,3,4"], color=True, n_frames=2)
    with pytest.raises(DatasetError, match="sequence b: 2 frames but 1 ground-truth lines"):
        load_vot_sequence(tmp_path / "b")
    (tmp_path / "list.txt").write_text("missing\n")
    with pytest.raises(DatasetError, match="missing: sequence folder not found"):
        load_vot(tmp_path)


def test_polygon_to_box_conversions() -> None:
    # a 10 x 4 rectangle rotated by 45 degrees around (50, 50)
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    corners = np.array([[-5, -2], [5, -2], [5, 2], [-5, 2]]) @ np.array([[c, -s], [s, c]]).T + 50
    poly = corners.reshape(1, 8)
    mm = polygons_to_boxes_minmax(poly)[0]
    np.testing.assert_allclose(mm[2:], [7 * np.sqrt(2)] * 2)
    area = polygons_to_boxes_area(poly)[0]
    # pysot: area-preserving side lengths plus one, centred on the corners' mean
    np.testing.assert_allclose((area[2] - 1) * (area[3] - 1), 40.0)
    np.testing.assert_allclose(area[:2] + (area[2:] - 1) / 2, [50, 50])


@pytest.mark.parametrize(
    ("first", "others", "box"),
    [
        # a triangle: padded to 4 points for the polygon array, but its init box is min-max
        ("500,417,548,430,520,464", ["1,2,3,4"], (500, 417, 48, 47)),
        ("500,417,548,430,520,464", ["0,0,10,0,10,10,0,10,5,12"], (500, 417, 48, 47)),
        ("0,0,10,0,12,6,10,12,0,12", ["1,2,3,4"], (0, 0, 12, 12)),  # 5 points
        ("1,1,5,1,7,4,5,7,1,7,0,4", [], (0, 1, 7, 6)),  # 6 points
    ],
)
def test_vot_polygon_init_box_is_min_max_unless_4_points(
    tmp_path: Path, first: str, others: list[str], box: tuple[float, ...]
) -> None:
    """The init box follows the documented rule whatever the point count (issue 16)."""
    _write_vot(tmp_path, "a", [first, *others], color=True)
    seq = load_vot_sequence(tmp_path / "a")
    assert seq.init_box == pytest.approx(box)
    np.testing.assert_allclose(seq.boxes[0], box)  # the same as the min-max ground-truth box
    assert init_box([float(v) for v in first.split(",")]) == pytest.approx(box)


def test_vot_odd_polygon_names_file_and_line(tmp_path: Path) -> None:
    _write_vot(tmp_path, "a", ["1,1,11,1,11,6,1,6", "1,1,11,1,11,6,1"], color=True)
    with pytest.raises(DatasetError, match=r"a/groundtruth\.txt:2: expected .* got 7 values"):
        load_vot_sequence(tmp_path / "a")


# -- real data -------------------------------------------------------------------------------


def test_real_otb_sequences(otb_root: Path) -> None:
    seqs = {s.name: s for s in load_otb(otb_root)}
    expected = {
        "Car4": 659,
        "Couple": 140,
        "Crossing": 120,
        "David": 471,
        "Diving": 215,
        "FaceOcc1": 892,
        "Football1": 74,
        "Human3": 199,
        "Jogging1": 307,
    }
    # facts about named sequences only: the shared set grows, its list is not pinned
    assert {k: len(seqs[k]) for k in expected if k in seqs} == expected
    assert (
        seqs["David"].frames[0].name == "0300.jpg" and seqs["David"].frames[-1].name == "0770.jpg"
    )
    assert seqs["Human3"].size == (480, 640)
    np.testing.assert_array_equal(seqs["Jogging1"].boxes[0], [111, 98, 25, 101])
    # Car4 is greyscale on disk; frames come back as 3-channel BGR
    assert seqs["Car4"].frame(0).shape == (240, 360, 3)


def test_real_vot_sequences(vot_root: Path) -> None:
    seqs = {s.name: s for s in load_vot(vot_root)}
    expected = {"bag": 196, "ball1": 105, "book": 175}
    assert {k: len(seqs[k]) for k in expected if k in seqs} == expected
    assert seqs["book"].frames[0].parent.name == "color"
    assert set(seqs["book"].tags) == {
        "camera_motion",
        "illum_change",
        "motion_change",
        "occlusion",
        "size_change",
    }
    assert not seqs["book"].tags["occlusion"].any()
    assert seqs["ball1"].size == (1280, 720)

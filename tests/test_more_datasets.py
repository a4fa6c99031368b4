"""The LaSOT, UAV123 (@10fps, UAV20L), DTB70, GOT-10k, TrackingNet, NfS and TC128 readers on
small sequences generated in each layout, with the datasets' quirks; ``bench`` and ``score`` on
them; the real DTB70 and UAV123@10fps sequences of ../shared."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track.commands.score import score
from tosd_track.datasets import (
    ONE_PASS_DATASETS,
    load_dtb70,
    load_got10k,
    load_lasot,
    load_nfs,
    load_tc128,
    load_trackingnet,
    load_uav123,
    read_dataset,
)
from tosd_track.datasets.uav123 import UAV123_SUBSEQUENCES, subsequence_range
from tosd_track.errors import DatasetError
from tosd_track.evaluation.protocols import KINDS, OnePass, protocol_for
from tosd_track.results import write_otb_result

from .conftest import run_cli, shared_path, write_otb_sequence


def _images(
    folder: Path, numbers: range | list[int], digits: int, size: tuple[int, int] = (16, 12)
) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    img = np.zeros((size[1], size[0], 3), np.uint8)
    for n in numbers:
        cv2.imwrite(str(folder / f"{n:0{digits}d}.jpg"), img)


def _boxes(n: int, x0: float = 2) -> np.ndarray:
    return np.array([[x0 + i, 3, 5 + 0.5 * i, 4] for i in range(n)], dtype=float)


def _write(path: Path, rows: np.ndarray | list[str], sep: str = ",", newline: str = "\n") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = rows if isinstance(rows, list) else [sep.join(f"{v:g}" for v in r) for r in rows]
    path.write_text(newline.join(lines) + newline, newline="")


def test_image_size_from_headers_as_decoded(tmp_path: Path) -> None:
    from tosd_track.datasets.annotations import _header_size, image_size

    img = np.zeros((13, 21, 3), np.uint8)
    for name in ("a.png", "b.jpg"):
        cv2.imwrite(str(tmp_path / name), img)
        assert _header_size(tmp_path / name) == (21, 13) == image_size(tmp_path / name)
    (tmp_path / "c.bmp").write_bytes(cv2.imencode(".bmp", img)[1].tobytes())
    assert _header_size(tmp_path / "c.bmp") is None and image_size(tmp_path / "c.bmp") == (21, 13)
    surf = shared_path("dtb70", "Surfing06", "img", "00001.jpg")
    assert _header_size(surf) == (1280, 720)
    vase = shared_path("otb", "Vase", "img", "0001.jpg")  # an EXIF block: decoded instead
    assert _header_size(vase) is None and image_size(vase) == (320, 240)


# --- LaSOT -----------------------------------------------------------------------------------


def _lasot_seq(parent: Path, name: str, n: int, occ: str, oov: str) -> Path:
    seq = parent / name
    _images(seq / "img", range(1, n + 1), 8)
    _write(seq / "groundtruth.txt", _boxes(n))
    (seq / "full_occlusion.txt").write_text(occ)
    (seq / "out_of_view.txt").write_text(oov)
    (seq / "nlp.txt").write_text("white airplane landing on the ground\n")
    return seq


def test_lasot_class_folders_absent_and_nlp(tmp_path: Path) -> None:
    _lasot_seq(tmp_path / "airplane", "airplane-1", 4, "0,1,0,0", "0,0,0,1\n")
    _lasot_seq(tmp_path / "airplane", "airplane-10", 3, "0,0,0", "0,0,0")
    _lasot_seq(tmp_path, "bird-2", 2, "0,0", "0,0")  # a flat <class>-<n> folder beside
    seqs = load_lasot(tmp_path)
    assert [s.name for s in seqs] == ["airplane-1", "airplane-10", "bird-2"]
    a = seqs[0]
    assert [p.name for p in a.frames] == [f"{i:08d}.jpg" for i in range(1, 5)]
    assert a.tags["full_occlusion"].tolist() == [False, True, False, False]
    assert a.tags["absent"].tolist() == [False, True, False, True]  # occluded or out of view
    assert a.meta == {"class": "airplane", "nlp": "white airplane landing on the ground"}
    np.testing.assert_array_equal(a.boxes, _boxes(4))


def test_lasot_testing_set_subset_and_errors(tmp_path: Path) -> None:
    _lasot_seq(tmp_path / "cat", "cat-1", 2, "0,0", "0,0")
    _lasot_seq(tmp_path / "cat", "cat-3", 2, "0,0", "0,0")
    (tmp_path / "testing_set.txt").write_text("cat-3\r\ncat-1\r\n")
    assert [s.name for s in load_lasot(tmp_path)] == ["cat-3", "cat-1"]
    (tmp_path / "testing_set.txt").write_text("cat-3\ncat-7\n")
    with pytest.raises(
        DatasetError, match=r"testing_set\.txt: 1 of its 2 sequences not found.*cat-7"
    ):
        load_lasot(tmp_path)
    (tmp_path / "testing_set.txt").unlink()
    (tmp_path / "cat/cat-1/out_of_view.txt").write_text("0,0,0")
    with pytest.raises(DatasetError, match=r"out_of_view\.txt: 3 values but the sequence has 2"):
        load_lasot(tmp_path)
    _write(tmp_path / "cat/cat-1/groundtruth.txt", ["1,2,3,4", "1,2,x,4"])
    with pytest.raises(DatasetError, match=r"cat-1/groundtruth\.txt:2: expected 4 values"):
        load_lasot(tmp_path)


def test_lasot_images_beyond_the_ground_truth(tmp_path: Path) -> None:
    seq = _lasot_seq(tmp_path, "paddle-1", 3, "0,0,0", "0,0,0")
    _images(seq / "img", [4, 5], 8)  # more images than boxes, as some downloads hold
    with pytest.warns(
        UserWarning, match=r"paddle-1: 5 images but 3 ground-truth boxes .*frames 1-3"
    ):
        (s,) = load_lasot(tmp_path)
    assert len(s) == 3 and s.frames[-1].name == "00000003.jpg"
    for p in (seq / "img").iterdir():
        p.unlink()
    _images(seq / "img", [1, 3, 4], 8)
    with pytest.raises(DatasetError, match=r"sequence paddle-1: .*first missing image number 2"):
        load_lasot(tmp_path)


def test_wrong_layout_names_expected_and_found(tmp_path: Path) -> None:
    for name in ("A", "B", "C"):
        write_otb_sequence(tmp_path, name, _boxes(2))
    with pytest.raises(DatasetError) as err:
        load_lasot(tmp_path)
    assert str(err.value) == (
        f"{tmp_path}: not a LaSOT folder: expected <class>/<class>-<n>/img/ with groundtruth.txt "
        "(or <class>-<n>/ folders at the root), found 3 folders with img/ and "
        "groundtruth_rect.txt (an OTB or DTB70 layout?)"
    )
    with pytest.raises(DatasetError, match=r"not an NfS \(30 fps\) folder: .*OTB or DTB70"):
        load_nfs(tmp_path)
    for load, what in (
        (load_uav123, "not a UAV123@10fps folder"),
        (load_got10k, "not a GOT-10k folder"),
        (load_trackingnet, "not a TrackingNet folder"),
        (load_tc128, "not a TC128 folder"),
    ):
        with pytest.raises(DatasetError, match=what + r": expected .*found 3 folders"):
            load(tmp_path)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(DatasetError, match=r"not a DTB70 folder: .*found an empty folder"):
        load_dtb70(empty)


def test_wrong_layout_recognises_the_other_layouts(tmp_path: Path) -> None:
    uav = tmp_path / "uav"
    _uav(uav, "UAV123", {"car7": _boxes(2)}, {"car7": [1, 2]})
    with pytest.raises(DatasetError, match=r"found data_seq/ and anno/ \(a UAV123 layout\?\)$"):
        load_tc128(uav)
    tn = tmp_path / "tn"
    for split in ("TRAIN_0", "TEST"):
        (tn / split / "anno").mkdir(parents=True)
        (tn / split / "frames").mkdir()
    with pytest.raises(
        DatasetError, match=r"found 2 folders with anno/ and frames/ \(a TrackingNet"
    ):
        load_dtb70(tn)
    nfs = tmp_path / "nfs"
    (nfs / "bee" / "240" / "bee").mkdir(parents=True)
    with pytest.raises(DatasetError, match=r"found 1 folder with 30/ or 240/ \(an NfS layout\?\)$"):
        load_lasot(nfs)
    got = tmp_path / "got"
    _got_seq(got, "GOT-10k_Val_000001", 2)
    with pytest.raises(DatasetError, match=r"groundtruth.txt and absence.label \(a GOT-10k layout"):
        read_dataset("uav20l", got)


# --- UAV123 ----------------------------------------------------------------------------------


def test_uav123_subsequence_table_matches_the_toolkits() -> None:
    # 30 fps: the UAV123 configuration as got10k's uav123.json and pytracking give it;
    # 10 fps: as the UAV123@10fps readers built on pytracking give it
    assert subsequence_range("bird1_2", "UAV123") == ("bird1", 775, 1477)
    assert subsequence_range("uav1_3", "UAV123") == ("uav1", 2473, 3469)
    assert subsequence_range("bird1_2", "UAV123_10fps") == ("bird1", 259, 493)
    assert subsequence_range("uav1_3", "UAV123_10fps") == ("uav1", 825, 1157)
    assert subsequence_range("car6_5", "UAV123_10fps") == ("car6", 1309, 1621)
    assert subsequence_range("group3_4", "UAV123_10fps") == ("group3", 1457, 1843)
    assert subsequence_range("car1_s", "UAV123") == ("car1_s", 1, None)  # a folder of its own
    assert subsequence_range("bird1", "UAV20L") == ("bird1", 1, None)
    assert sum(len(v) for v in UAV123_SUBSEQUENCES.values()) == 51  # 123 = 91 + 51 - 19 folders


def _uav(
    root: Path, version: str, seqs: dict[str, np.ndarray], folders: dict[str, list[int]]
) -> None:
    for folder, numbers in folders.items():
        _images(root / "data_seq" / version / folder, numbers, 6)
    for name, boxes in seqs.items():
        _write(
            root / "anno" / version / f"{name}.txt", [",".join(f"{v:g}" for v in b) for b in boxes]
        )


def test_uav123_10fps_subsequences_and_nan_rows(tmp_path: Path) -> None:
    b1, b2 = _boxes(85), _boxes(235)
    b2[[3, 4]] = np.nan  # UAV123 writes NaN,NaN,NaN,NaN where the target is out of view
    w = _boxes(5)
    _uav(
        tmp_path,
        "UAV123_10fps",
        {"bird1_1": b1, "bird1_2": b2, "wakeboard7": w},
        {"bird1": [*range(1, 86), *range(259, 494)], "wakeboard7": list(range(1, 8))},
    )
    seqs = load_uav123(tmp_path)
    assert [s.name for s in seqs] == ["bird1_1", "bird1_2", "wakeboard7"]
    s2 = seqs[1]
    assert s2.frames[0].name == "000259.jpg" and s2.frames[-1].name == "000493.jpg"
    assert s2.frames[0].parent.name == "bird1" and len(s2) == 235
    assert np.flatnonzero(s2.tags["absent"]).tolist() == [3, 4]
    assert s2.meta == {"folder": "bird1", "frames": "259-493", "version": "UAV123_10fps"}
    assert len(seqs[2]) == 5  # images beyond the annotation are not frames (as the toolkits)
    _write(tmp_path / "anno/UAV123_10fps/bird1_2.txt", b2[:-1])
    with pytest.raises(
        DatasetError, match=r"234 boxes but UAV123_10fps's sub-sequence bird1_2 is images 259-493"
    ):
        load_uav123(tmp_path)


def test_uav123_names_sharing_a_key_stay_apart(tmp_path: Path) -> None:
    # car1_1 and car11, person2_2 and person22: one name_key each pair, two sequences
    from tosd_track.datasets import select_sequences
    from tosd_track.results import find_result_file

    _uav(
        tmp_path,
        "UAV123_10fps",
        {"car1_1": _boxes(251), "car11": _boxes(3)},  # car1_1: images 1-251 of car1
        {"car1": list(range(1, 252)), "car11": [1, 2, 3]},
    )
    seqs = load_uav123(tmp_path)
    assert [s.name for s in select_sequences(seqs, ["car11"])] == ["car11"]
    assert [s.name for s in select_sequences(seqs, ["CAR1_1"])] == ["car1_1"]
    assert len(select_sequences(seqs, ["car-1-1"])) == 2  # another spelling: its key, both
    res = tmp_path / "res"
    for name in ("car1_1", "car11"):
        write_otb_result(res / "T", name, _boxes(251 if name == "car1_1" else 3))
    assert find_result_file(res / "T", "car1_1") == res / "T" / "car1_1.txt"
    report = score("uav123_10fps", res, data=tmp_path)
    assert report["trackers"]["T"]["onepass"]["sequences_scored"] == 2


def test_uav123_versions_and_uav20l(tmp_path: Path) -> None:
    _uav(tmp_path, "UAV123", {"car7": _boxes(4)}, {"car7": list(range(1, 5))})
    _write(tmp_path / "anno/UAV20L/car7.txt", _boxes(4))
    _uav(tmp_path, "UAV123_10fps", {"car7": _boxes(2)}, {"car7": [1, 2]})
    assert len(load_uav123(tmp_path)[0]) == 4  # UAV123 where both are there
    assert len(read_dataset("uav123_10fps", tmp_path)[0]) == 2
    (seq,) = read_dataset("uav20l", tmp_path)
    assert seq.frames[0].parent == tmp_path / "data_seq/UAV123/car7"
    _write(tmp_path / "anno/UAV20L/car7.txt", _boxes(6))
    with pytest.raises(
        DatasetError, match="sequence car7: 6 ground-truth boxes from image 1 but 4 images"
    ):
        read_dataset("uav20l", tmp_path)


# --- DTB70 -----------------------------------------------------------------------------------


def test_dtb70_decimals_crlf_and_counts(tmp_path: Path) -> None:
    boxes = np.array([[722.5, 308, 41, 60], [723.25, 309, 40.5, 61], [724, 310, 41, 60]])
    _images(tmp_path / "Surf" / "img", range(1, 4), 5)
    _write(tmp_path / "Surf" / "groundtruth_rect.txt", boxes, newline="\r\n")
    (seq,) = load_dtb70(tmp_path)
    np.testing.assert_array_equal(seq.boxes, boxes)
    assert seq.frames[0].name == "00001.jpg" and seq.size == (16, 12)
    _images(tmp_path / "Surf" / "img", [4], 5)
    with pytest.raises(DatasetError, match=r"sequence Surf: 3 ground-truth boxes .* but 4 images"):
        load_dtb70(tmp_path)


# --- GOT-10k ---------------------------------------------------------------------------------


def _got_seq(split: Path, name: str, n: int, first_only: bool = False) -> Path:
    seq = split / name
    _images(seq, range(1, n + 1), 8)
    _write(seq / "groundtruth.txt", _boxes(1 if first_only else n))
    if not first_only:
        (seq / "absence.label").write_text(
            "\n".join("1" if i == 2 else "0" for i in range(n)) + "\n"
        )
        (seq / "cover.label").write_text("\n".join(str(8 - i) for i in range(n)) + "\n")
        (seq / "cut_by_image.label").write_text("\n".join("0" for _ in range(n)) + "\n")
        (seq / "meta_info.ini").write_text(
            "[METAINFO]\nurl: https://youtu.be/x\nobject_class: ichneumon\nmotion_class: walking\n"
        )
    return seq


def test_got10k_val_labels_and_meta(tmp_path: Path) -> None:
    val = tmp_path / "val"
    for name in ("GOT-10k_Val_000002", "GOT-10k_Val_000001"):
        _got_seq(val, name, 4)
    (val / "list.txt").write_text("GOT-10k_Val_000002\nGOT-10k_Val_000001\n")
    seqs = load_got10k(tmp_path)  # the root, holding one split
    assert [s.name for s in seqs] == ["GOT-10k_Val_000002", "GOT-10k_Val_000001"]
    s = seqs[0]
    assert s.tags["absent"].tolist() == [False, False, True, False]
    assert s.values["cover"].tolist() == [8, 7, 6, 5]
    assert s.meta["object_class"] == "ichneumon" and s.meta["url"] == "https://youtu.be/x"
    (val / "GOT-10k_Val_000001/cover.label").write_text("8\n8\n8\n")
    with pytest.raises(DatasetError, match=r"000001/cover\.label: 3 values but the sequence has 4"):
        load_got10k(val)
    (val / "list.txt").write_text("GOT-10k_Val_000002\nGOT-10k_Val_000009\n")
    with pytest.raises(DatasetError, match=r"list\.txt: 1 of its 2 sequence folders not found"):
        load_got10k(val)


def test_got10k_test_split_first_box_only(tmp_path: Path) -> None:
    test = tmp_path / "test"
    _got_seq(test, "GOT-10k_Test_000001", 5, first_only=True)
    (test / "list.txt").write_text("GOT-10k_Test_000001")
    (seq,) = load_got10k(test)
    assert len(seq) == 5 and seq.init_box == tuple(_boxes(1)[0])
    assert np.isnan(seq.boxes[1:]).all() and not seq.tags
    (tmp_path / "val").mkdir()
    (tmp_path / "val" / "list.txt").write_text("x\n")
    with pytest.raises(
        DatasetError, match="GOT-10k root with the splits val, test: pass the split folder"
    ):
        load_got10k(tmp_path)


# --- TrackingNet -----------------------------------------------------------------------------


def test_trackingnet_zero_based_frames_and_test_split(tmp_path: Path) -> None:
    _images(tmp_path / "TRAIN_0/frames/a-b_0", range(12), 1)
    _write(tmp_path / "TRAIN_0/anno/a-b_0.txt", _boxes(12))
    _images(tmp_path / "TRAIN_1/frames/zz_1", range(2), 1)
    _write(tmp_path / "TRAIN_1/anno/zz_1.txt", _boxes(2))
    seqs = load_trackingnet(tmp_path)
    assert [s.name for s in seqs] == ["a-b_0", "zz_1"]
    assert [p.name for p in seqs[0].frames][8:] == ["8.jpg", "9.jpg", "10.jpg", "11.jpg"]
    assert seqs[0].meta == {"split": "TRAIN_0"}
    _images(tmp_path / "TEST/frames/t_0", range(3), 1)
    _write(tmp_path / "TEST/anno/t_0.txt", _boxes(1))
    with pytest.raises(DatasetError, match="training splits and TEST: pass the split folder"):
        load_trackingnet(tmp_path)
    (seq,) = load_trackingnet(tmp_path / "TEST")
    assert len(seq) == 3 and np.isnan(seq.boxes[1:]).all()
    (tmp_path / "TRAIN_1/frames/zz_1/1.jpg").rename(tmp_path / "TRAIN_1/frames/zz_1/2.jpg")
    with pytest.raises(DatasetError, match=r"sequence zz_1: .*first missing image number 1"):
        load_trackingnet(tmp_path / "TRAIN_1")


# --- NfS -------------------------------------------------------------------------------------


def _vatic(n: int, lost: set[int] = frozenset()) -> list[str]:  # type: ignore[assignment]
    # track_id xmin ymin xmax ymax frame lost occluded generated "label"
    return [
        f'1 {10 + i} 20 {30 + i} 45 {i + 1} {int(i in lost)} {int(i == 1)} 0 "person"'
        for i in range(n)
    ]


def test_nfs_240_annotation_subsampled_for_30_fps(tmp_path: Path) -> None:
    seq = tmp_path / "Gymnastics"
    _images(seq / "240" / "Gymnastics", range(1, 17), 5)
    _images(seq / "30" / "Gymnastics", range(1, 3), 5)
    _write(seq / "240" / "Gymnastics.txt", _vatic(16, lost={8}))
    _write(seq / "30" / "Gymnastics.txt", _vatic(16, lost={8}))  # the 240 fps lines, as shipped
    (s30,) = load_nfs(tmp_path)
    np.testing.assert_array_equal(s30.boxes, [[10, 20, 20, 25], [18, 20, 20, 25]])  # lines 1, 9
    assert s30.tags["absent"].tolist() == [False, True]
    (s240,) = load_nfs(tmp_path, fps=240)
    assert len(s240) == 16 and s240.tags["occluded"].tolist()[:3] == [False, True, False]
    (seq / "30" / "Gymnastics.txt").unlink()  # no 30 fps file: the 240 fps one, subsampled
    assert len(load_nfs(tmp_path)[0]) == 2
    (tmp_path / "bee" / "240").mkdir(parents=True)  # a sequence without its 30 fps folder
    with pytest.warns(UserWarning, match=r"1 sequence folders have no 30/ folder, not loaded: bee"):
        assert [s.name for s in load_nfs(tmp_path)] == ["Gymnastics"]
    _write(seq / "240" / "Gymnastics.txt", [*_vatic(2), "1 2 3"])
    with pytest.raises(DatasetError, match=r"240/Gymnastics\.txt:3: expected 'id xmin ymin"):
        load_nfs(tmp_path, fps=240)


# --- TC128 -----------------------------------------------------------------------------------


def test_tc128_frame_range_and_gt_name(tmp_path: Path) -> None:
    seq = tmp_path / "Yo_yos_ce1"
    _images(seq / "img", range(1, 9), 4)
    _write(seq / "Yo-yos_ce1_gt.txt", _boxes(4))
    (seq / "Yo-yos_ce1_frames.txt").write_text("3,6\n")
    (s,) = load_tc128(tmp_path)
    assert s.name == "Yo_yos_ce1" and [p.name for p in s.frames] == [
        "0003.jpg",
        "0004.jpg",
        "0005.jpg",
        "0006.jpg",
    ]
    (seq / "Yo-yos_ce1_frames.txt").write_text("3,7\n")
    with pytest.raises(
        DatasetError, match=r"_gt\.txt: 4 boxes but the frames file gives images 3-7"
    ):
        load_tc128(tmp_path)
    (seq / "Yo-yos_ce1_frames.txt").unlink()
    with pytest.raises(DatasetError, match=r"Yo_yos_ce1: no \*_frames\.txt"):
        load_tc128(tmp_path)


# --- kinds, scoring and the command line -----------------------------------------------------


def test_kinds_are_one_list() -> None:
    from tosd_track.commands.cli import _KINDS

    assert _KINDS == KINDS and set(KINDS) == {"vot", *ONE_PASS_DATASETS}
    p = protocol_for("lasot")
    assert isinstance(p, OnePass) and p.dataset == "lasot" and p.kind == "otb"


def _textured_uav(root: Path, n: int = 12) -> np.ndarray:
    """A UAV123 sequence of a bright square moving on noise, with two NaN (absent) rows."""
    rng = np.random.default_rng(0)
    folder = root / "data_seq" / "UAV123" / "car7"
    folder.mkdir(parents=True)
    boxes = np.array([[20 + 2 * i, 16 + i, 14, 12] for i in range(n)], dtype=float)
    for i, (x, y, w, h) in enumerate(boxes.astype(int)):
        img = rng.integers(0, 80, (64, 96, 3), dtype=np.uint8)
        img[y : y + h, x : x + w] = (40, 200, 250)
        cv2.imwrite(str(folder / f"{i + 1:06d}.jpg"), img)
    gt = boxes.copy()
    gt[[5, 6]] = np.nan
    _write(root / "anno/UAV123/car7.txt", [",".join(f"{v:g}" for v in b) for b in gt])
    return boxes


def test_score_with_unknown_ground_truth_frames(tmp_path: Path) -> None:
    boxes = _textured_uav(tmp_path / "data")
    write_otb_result(tmp_path / "res" / "Perfect", "car7", boxes)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from the NaN rows
        report = score("uav123", tmp_path / "res", data=tmp_path / "data")
    t = report["trackers"]["Perfect"]["onepass"]
    # got10k's ExperimentUAV123 leaves the 2 unknown (NaN) frames out: 10 of 10 counted frames
    assert t["success_curve"][0] == pytest.approx(1.0)
    assert t["n_frames"] == 12
    # pytracking's uav branch counts them as misses for success
    report = score("uav123", tmp_path / "res", data=tmp_path / "data", convention="pytracking")
    assert report["trackers"]["Perfect"]["onepass"]["success_curve"][0] == pytest.approx(10 / 12)


def test_cli_bench_and_score_on_a_uav123_sequence(tmp_path: Path) -> None:
    _textured_uav(tmp_path / "data")
    out = tmp_path / "bench"
    r = run_cli(
        "bench",
        "uav123",
        str(tmp_path / "data"),
        "--trackers",
        "cv:KCF",
        "--out",
        str(out),
        "--workers",
        "1",
        "--summary",
    )
    assert r.returncode == 0, r.stderr
    assert "| cv:KCF |" in r.stdout
    assert len((out / "results/cv-KCF/car7.txt").read_text().splitlines()) == 12
    report = json.loads((out / "report.json").read_text())
    assert report["trackers"]["cv:KCF"]["onepass"]["sequences_scored"] == 1
    s = run_cli(
        "score",
        "uav123",
        "--results",
        str(out / "results"),
        "--data",
        str(tmp_path / "data"),
        "--out",
        str(tmp_path / "score"),
        "--summary",
    )
    assert s.returncode == 0, s.stderr
    assert "| cv-KCF |" in s.stdout


def test_cli_wrong_layout_is_one_line(tmp_path: Path) -> None:
    write_otb_sequence(tmp_path / "data", "A", _boxes(2))
    r = run_cli(
        "bench",
        "lasot",
        str(tmp_path / "data"),
        "--trackers",
        "cv:KCF",
        "--out",
        str(tmp_path / "o"),
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert (
        len(lines) == 1 and "not a LaSOT folder" in lines[0] and "OTB or DTB70 layout?" in lines[0]
    )


# --- the real sequences in ../shared ---------------------------------------------------------


def test_real_dtb70_surfing06() -> None:
    seq = next(s for s in load_dtb70(shared_path("dtb70")) if s.name == "Surfing06")
    assert len(seq) == 106 and seq.size == (1280, 720)
    assert seq.boxes[1].tolist() == [722.5, 308, 41, 60]  # a decimal value, as annotated
    assert seq.frames[0].name == "00001.jpg" and seq.frames[-1].name == "00106.jpg"
    assert seq.frame(105).shape == (720, 1280, 3)


def test_real_dtb70_bench_and_score(tmp_path: Path) -> None:
    from tosd_track.commands.bench import BenchConfig, run_benchmark

    data = shared_path("dtb70")
    cfg = BenchConfig(
        "dtb70", data, ("cv:KCF",), tmp_path / "bench", sequences=("Surfing06",), workers=1
    )
    report = run_benchmark(cfg, log=lambda m: None)
    kcf = report["trackers"]["cv:KCF"]["onepass"]
    assert kcf["sequences_scored"] == 1 and 0 < kcf["sr"] <= 1
    lines = (tmp_path / "bench/results/cv-KCF/Surfing06.txt").read_text().splitlines()
    assert len(lines) == 106
    again = score("dtb70", tmp_path / "bench" / "results", data=data)  # only Surfing06 has results
    assert again["trackers"]["cv-KCF"]["onepass"]["sr"] == pytest.approx(kcf["sr"], abs=1e-12)


def test_real_vot_folder_is_not_got10k() -> None:
    root = shared_path("vot")  # list.txt and <seq>/groundtruth.txt, as GOT-10k, of polygons
    with pytest.raises(
        DatasetError, match=r"not a GOT-10k folder: .* with groundtruth.txt of polygons"
    ):
        load_got10k(root)


def test_real_uav123_10fps_wakeboard7() -> None:
    root = shared_path("uav123_10fps")
    for kind in ("uav123", "uav123_10fps"):
        seqs = read_dataset(kind, root)
        seq = next(s for s in seqs if s.name == "wakeboard7")
        assert len(seq) == 67 and seq.size == (1280, 720)
        assert seq.frames[-1].name == "000067.jpg" and not seq.tags["absent"].any()
        assert np.isfinite(seq.boxes).all() and seq.meta["version"] == "UAV123_10fps"

"""Submission archives for GOT-10k and TrackingNet (tosd_track.submission.pack, ``tosd-track pack``),
on test sets generated in each layout: packing, checking, each malformation, the command."""

from __future__ import annotations

import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import run_cli, write_images
from tosd_track.errors import DatasetError, OutputError, SubmissionError
from tosd_track.results.otb import write_otb_result
from tosd_track.submission import (
    LINE_BYTES,
    MAX_FRAMES,
    PACK_MARK,
    check_archive,
    pack,
    read_test_sequences,
)

#: (name, frames, first box) of the generated test sets
GOT = [
    ("GOT-10k_Test_000001", 5, (10.0, 12.0, 20.0, 16.0)),
    ("GOT-10k_Test_000002", 3, (3.5, 4.25, 8.0, 9.0)),
]
TN = [("-3TIfnTSM6c_2", 4, (100.0, 50.0, 30.0, 40.0)), ("a1qoB1eERn0_0", 6, (7.0, 8.0, 9.0, 10.5))]


def _got10k(root: Path, with_list: bool = True) -> Path:
    test = root / "test"
    for name, n, box in GOT:
        write_images(test / name, range(1, n + 1), digits=8)
        (test / name / "groundtruth.txt").write_text(",".join(f"{v:.4f}" for v in box) + "\n")
    if with_list:
        (test / "list.txt").write_text("".join(f"{name}\n" for name, _, _ in GOT))
    return test


def _trackingnet(root: Path) -> Path:
    test = root / "TEST"
    (test / "anno").mkdir(parents=True)
    for name, n, box in TN:
        write_images(test / "frames" / name, range(n), digits=1)
        (test / "anno" / f"{name}.txt").write_text(",".join(f"{v:g}" for v in box) + "\n")
    return test


def _results(
    folder: Path, seqs: list[tuple[str, int, tuple[float, ...]]], times: bool = True
) -> Path:
    rng = np.random.default_rng(0)
    for name, n, box in seqs:
        boxes = np.asarray(box) + np.c_[rng.uniform(-2, 2, (n, 2)), np.zeros((n, 2))]
        boxes[0] = box
        write_otb_result(folder, name, boxes, rng.uniform(0.01, 0.05, n) if times else None)
    return folder


def _rewrite(archive: Path, out: Path, change: dict[str, bytes | None]) -> Path:
    """A copy of ``archive`` with entries replaced (bytes), removed (None) or added."""
    with zipfile.ZipFile(archive) as z:
        entries = {i.filename: z.read(i) for i in z.infolist()}
    for k, v in change.items():
        if v is None:
            entries.pop(k)
        else:
            entries[k] = v
    with zipfile.ZipFile(out, "w") as z:
        for k, v in entries.items():
            z.writestr(k, v)
    return out


def test_reads_both_layouts(tmp_path: Path) -> None:
    got = read_test_sequences("got10k", _got10k(tmp_path / "g", with_list=False).parent)
    assert [(s.name, s.frames, s.first_box) for s in got] == GOT
    tn = read_test_sequences("trackingnet", _trackingnet(tmp_path / "t"))
    assert [(s.name, s.frames, s.first_box) for s in tn] == sorted(TN)
    with pytest.raises(DatasetError, match=r"expected the TrackingNet layout .* found test/"):
        read_test_sequences("trackingnet", tmp_path / "g")
    with pytest.raises(
        DatasetError, match=r"expected the GOT-10k test layout .* found anno/, frames/"
    ):
        read_test_sequences("got10k", tmp_path / "t" / "TEST")


def test_got10k_archive_as_the_server_takes_it(tmp_path: Path) -> None:
    data = _got10k(tmp_path)
    results = _results(tmp_path / "res" / "tosd", GOT)
    packed = pack("got10k", results, tmp_path / "sub.zip", data=data)
    assert packed.sequences == 2 and packed.checked == 2
    with zipfile.ZipFile(packed.archive) as z:
        names = sorted(z.namelist())
        first = z.read("GOT-10k_Test_000002/GOT-10k_Test_000002_001.txt").decode()
        times = z.read("GOT-10k_Test_000002/GOT-10k_Test_000002_time.txt").decode()
    assert names == [f"{n}/{n}_{k}.txt" for n, _, _ in GOT for k in ("001", "time")]
    assert first.splitlines()[0] == "3.500,4.250,8.000,9.000" and len(first.splitlines()) == 3
    assert len(times.splitlines()) == 3 and len(times.splitlines()[0].split(".")[1]) == 8
    assert check_archive("got10k", packed.archive, data).problems == ()
    # deterministic: the same results make the same bytes
    again = pack("got10k", results, tmp_path / "again.zip", data=data)
    assert again.archive.read_bytes() == packed.archive.read_bytes()


def test_trackingnet_archive_at_the_root(tmp_path: Path) -> None:
    data = _trackingnet(tmp_path)
    results = _results(tmp_path / "res", TN, times=False)
    packed = pack("trackingnet", results, tmp_path / "tn.zip", data=data)
    with zipfile.ZipFile(packed.archive) as z:
        assert sorted(z.namelist()) == sorted(f"{n}.txt" for n, _, _ in TN)
        assert z.read("a1qoB1eERn0_0.txt").decode().splitlines()[0] == "7.00,8.00,9.00,10.50"
    assert check_archive("trackingnet", packed.archive, data).ok


@pytest.fixture
def got_archive(tmp_path: Path) -> tuple[Path, Path]:
    data = _got10k(tmp_path)
    return data, pack("got10k", _results(tmp_path / "res", GOT), tmp_path / "ok.zip", data).archive


S1, S2 = GOT[0][0], GOT[1][0]
B1 = f"{S1}/{S1}_001.txt"


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({B1: None}, [f"{B1}: missing (sequence {S1})"]),
        ({f"{S2}/{S2}_time.txt": None}, [f"{S2}/{S2}_time.txt: missing"]),
        ({"GOT-10k_Test_000003/GOT-10k_Test_000003_001.txt": b"1,2,3,4\n"}, ["extra entry"]),
        ({B1: b"10,12,20,16\n1,1,5,5\n"}, [f"{B1}: 2 lines for 5 frames"]),
        (
            {B1: b"10,12,20,16\n" + b"1,1,5,5\n" * 2 + b"nan,1,5,5\n1,1,5,inf\n"},
            [f"{B1}:4: NaN value", f"{B1}:5: infinite value"],
        ),
        (
            {B1: b"11,12,20,16\n" + b"1,1,5,5\n" * 4},
            [f"{B1}:1: first box 11,12,20,16, the given box is 10,12,20,16"],
        ),
        (
            {B1: b"10,12,20,16\n1 1 5 5\n" + b"1,1,5,5\n" * 3},
            [f"{B1}:2: expected 4 comma-separated numbers x,y,w,h, got '1 1 5 5'"],
        ),
        (
            {B1: b"10,12,20,16\n1,1,0x5,5\n" + b"1,1,5,5\n" * 3},
            [f"{B1}:2: expected 4 comma-separated"],
        ),
        (
            {B1: b"10,12,20,16\n" + b"1,1,5,-5\n" * 4},
            [f"{B1}:2: width or height < 0 (and 3 more lines)"],
        ),
        (
            {B1: None, f"{S2}/{S2}_time.txt": b"0.1\n-1\n0.1\n"},
            [f"{B1}: missing", f"{S2}_time.txt:2: expected a time"],
        ),
    ],
)
def test_each_malformation_is_one_line(
    got_archive: tuple[Path, Path],
    tmp_path: Path,
    change: dict[str, bytes | None],
    expected: list[str],
) -> None:
    data, good = got_archive
    bad = _rewrite(good, tmp_path / "bad.zip", change)
    problems = check_archive("got10k", bad, data).problems
    assert len(problems) == len(expected), problems
    for p, e in zip(problems, expected, strict=True):
        assert p.startswith(f"{bad}: ") and e in p and "\n" not in p


def test_archive_in_a_folder_or_not_a_zip(got_archive: tuple[Path, Path], tmp_path: Path) -> None:
    data, good = got_archive
    with zipfile.ZipFile(good) as z, zipfile.ZipFile(tmp_path / "nested.zip", "w") as n:
        for i in z.infolist():
            n.writestr(f"mytracker/{i.filename}", z.read(i))
    (problem,) = check_archive("got10k", tmp_path / "nested.zip", data).problems
    assert "every entry sits in the folder mytracker/" in problem
    (tmp_path / "not.zip").write_text("hello")
    (problem,) = check_archive("got10k", tmp_path / "not.zip", data).problems
    assert "not a readable zip archive" in problem


def test_pack_refuses_bad_results_and_writes_nothing(tmp_path: Path) -> None:
    data = _got10k(tmp_path)
    results = _results(tmp_path / "res", GOT)
    (results / f"{S2}.txt").unlink()  # a missing sequence
    (results / f"{S1}.txt").write_text("10,12,20,16\n" + "nan,1,5,5\n" * 4)
    out = tmp_path / "sub.zip"
    with pytest.raises(SubmissionError, match="no archive written") as exc:
        pack("got10k", results, out, data=data)
    # in sequence order
    assert len(exc.value.problems) == 2 and f"{S1}.txt:2: NaN" in exc.value.problems[0]
    assert "no result GOT-10k_Test_000002.txt" in exc.value.problems[1]
    assert list(tmp_path.glob("*.zip")) == [] and list(tmp_path.glob(".sub.zip*")) == []
    # a first box that is not the given one; times missing for GOT-10k
    results = _results(tmp_path / "res2", GOT, times=False)
    with pytest.raises(SubmissionError) as exc:
        pack("got10k", results, out, data=data)
    assert all("times/" in p for p in exc.value.problems) and not out.exists()


def test_pack_without_a_dataset_checks_the_format_only(tmp_path: Path) -> None:
    results = _results(tmp_path / "res", TN, times=False)
    packed = pack("trackingnet", results, tmp_path / "tn.zip")
    assert packed.sequences == 2 and packed.checked is None
    (results / "broken.txt").write_text("1,2,3\n")
    with pytest.raises(SubmissionError, match=r"broken.txt:1: expected 4 values"):
        pack("trackingnet", results, tmp_path / "tn2.zip")
    assert not (tmp_path / "tn2.zip").exists()


def test_command_exit_codes(tmp_path: Path) -> None:
    data = _got10k(tmp_path)
    results = _results(tmp_path / "res", GOT)
    out = tmp_path / "sub.zip"
    ok = run_cli("pack", "got10k", str(results), str(out), "--data", str(data))
    assert ok.returncode == 0 and "2 sequences for got10k, checked against 2" in ok.stdout, (
        ok.stderr
    )
    ok = run_cli("pack", "got10k", "--check", str(out), "--data", str(data))
    assert ok.returncode == 0 and "fit for the got10k server" in ok.stdout
    bad = _rewrite(out, tmp_path / "bad.zip", {B1: None, "extra.txt": b"1"})
    res = run_cli("pack", "got10k", "--check", str(bad), "--data", str(data))
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 3 and "Traceback" not in res.stderr
    assert "missing" in lines[0] and "extra entry" in lines[1] and "2 problem(s)" in lines[2]
    (results / f"{S1}.txt").write_text("1,2,3,4\n")
    (results / f"{S2}.txt").unlink()
    res = run_cli("pack", "got10k", str(results), str(tmp_path / "new.zip"), "--data", str(data))
    assert (
        res.returncode == 2
        and not (tmp_path / "new.zip").exists()
        and "Traceback" not in res.stderr
    )
    assert (
        res.stderr.strip().splitlines()[-1] == "tosd-track: error: 3 problems, no archive written"
    )
    res = run_cli("pack", "got10k", "--check", str(out))
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "needs --data" in res.stderr
    res = run_cli("pack", "trackingnet", "--check", str(out), "--data", str(data))
    assert res.returncode == 2 and "expected the TrackingNet layout" in res.stderr


def test_entries_are_got10k_toolkits_own(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The archive holds byte for byte what got10k's ExperimentGOT10k records and zips for
    the test set (its ``_record`` and ``report``), and our check accepts got10k's archive."""
    experiments = pytest.importorskip("got10k.experiments")
    from tosd_track.results.otb import read_otb_result, read_times

    data = _got10k(tmp_path)
    results = _results(tmp_path / "res", GOT)
    ours = pack("got10k", results, tmp_path / "ours.zip", data=data)
    exp = experiments.ExperimentGOT10k.__new__(experiments.ExperimentGOT10k)  # no dataset
    exp.subset, exp.result_dir = "test", str(tmp_path / "g")
    monkeypatch.setattr("builtins.print", lambda *a, **k: None)
    monkeypatch.chdir(tmp_path)  # report() changes folders and back
    for name, _, _ in GOT:
        record = tmp_path / "g" / "T" / name / f"{name}_001.txt"
        boxes = read_otb_result(results / f"{name}.txt")
        exp._record(str(record), boxes, read_times(results / "times" / f"{name}_time.txt"))
    exp.report(["T"])
    theirs = tmp_path / "g" / "T.zip"
    with zipfile.ZipFile(ours.archive) as a, zipfile.ZipFile(theirs) as b:
        mine = {i.filename: a.read(i) for i in a.infolist()}
        got = {i.filename: b.read(i) for i in b.infolist() if not i.is_dir()}
    assert mine == got
    assert check_archive("got10k", theirs, data).ok


# ---------------------------------------------------------------------------------- issue 28


def test_pack_never_replaces_an_input_or_a_file_it_did_not_write(tmp_path: Path) -> None:
    data = _got10k(tmp_path)
    results = _results(tmp_path / "res", GOT)
    box, times = results / f"{S1}.txt", results / "times" / f"{S1}_time.txt"
    before = {p: p.read_bytes() for p in (box, times)}
    (tmp_path / "link.txt").hardlink_to(box)  # another name of an input
    gt = data / S1 / "groundtruth.txt"
    before[gt] = gt.read_bytes()
    for out in (box, times, tmp_path / "link.txt", gt, data / "list.txt"):
        for force in ((), ("--force",)):
            res = run_cli("pack", "got10k", str(results), str(out), "--data", str(data), *force)
            assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
            assert "is one of the files pack reads" in res.stderr
    assert {p: p.read_bytes() for p in (box, times, gt)} == before
    # the user's own file: refused, kept; --force replaces it
    mine = tmp_path / "mine.zip"
    mine.write_text("my notes\n")
    res = run_cli("pack", "got10k", str(results), str(mine))
    assert res.returncode == 2 and "not an archive tosd-track pack wrote" in res.stderr
    assert mine.read_text() == "my notes\n" and "--force" in res.stderr
    with zipfile.ZipFile(tmp_path / "theirs.zip", "w") as z:  # a zip, but not ours
        z.writestr("a.txt", "1")
    with pytest.raises(OutputError, match="not an archive tosd-track pack wrote"):
        pack("got10k", results, tmp_path / "theirs.zip")
    assert zipfile.ZipFile(tmp_path / "theirs.zip").namelist() == ["a.txt"]
    res = run_cli("pack", "got10k", str(results), str(mine), "--force")
    assert res.returncode == 0, res.stderr
    assert zipfile.ZipFile(mine).comment == PACK_MARK
    # an archive pack wrote is replaced without --force
    box.write_text(box.read_text().replace("10.0000,12.0000", "10.0000,12.0004", 1))
    again = pack("got10k", results, mine, data=data)
    assert b"10.000,12.000" in zipfile.ZipFile(again.archive).read(B1)
    # a folder as OUT says so (no temporary name)
    (tmp_path / "adir").mkdir()
    res = run_cli("pack", "got10k", str(results), str(tmp_path / "adir"))
    assert res.returncode == 2 and res.stderr.count("\n") == 1
    assert "adir: is a folder: name the archive to write" in res.stderr and ".tmp" not in res.stderr
    res = run_cli("pack", "got10k", "--check", str(mine), "--data", str(data), "--force")
    assert res.returncode == 2 and "takes no RESULTS, OUT or --force" in res.stderr


def test_pack_names_each_kind_of_bad_box(tmp_path: Path) -> None:
    data = _got10k(tmp_path)
    results = _results(tmp_path / "res", GOT)
    (results / f"{S1}.txt").write_text(
        "10,12,20,16\n1,1,5,inf\nnan,1,5,5\n1 1 -5 5\n1\t1\t0\t5\n"  # tabs and spaces are fine
    )
    res = run_cli("pack", "got10k", str(results), str(tmp_path / "o.zip"), "--data", str(data))
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and not (tmp_path / "o.zip").exists(), res.stderr
    assert [ln.split(f"{S1}.txt:")[1] for ln in lines[:-1]] == [
        "3: NaN value",
        "2: infinite value",
        "4: width or height < 0",
        "5: width or height 0",
    ]
    assert lines[-1] == "tosd-track: error: 4 problems, no archive written"


def test_pack_counts_lines_before_parsing(tmp_path: Path) -> None:
    data = _got10k(tmp_path)
    results = _results(tmp_path / "res", GOT)
    with (results / f"{S1}.txt").open("a") as f:  # 5 frames, 2 million and 5 lines
        f.writelines(["1,1,5,5\n"] * 2_000_000)
    start = time.perf_counter()
    with pytest.raises(SubmissionError) as exc:
        pack("got10k", results, tmp_path / "o.zip", data=data)
    assert time.perf_counter() - start < 30  # stops at line 6: under 1 s, room for a busy machine
    assert f"{S1}.txt: more than 5 lines for 5 frames, read stopped at line 6" in str(exc.value)
    # without a dataset the bound is MAX_FRAMES lines; one endless line stops at LINE_BYTES
    (results / f"{S2}.txt").write_bytes(b"1" * (64 * LINE_BYTES))
    with pytest.raises(SubmissionError) as exc:
        pack("got10k", results, tmp_path / "o.zip")
    problems = exc.value.problems
    assert f"more than {MAX_FRAMES} lines (more than a test sequence has frames)" in problems[0]
    assert f"{S2}.txt:1: line longer than {LINE_BYTES} bytes" in problems[1]
    assert not (tmp_path / "o.zip").exists()


def _zeros_entry(z: zipfile.ZipFile, name: str, megabytes: int) -> None:
    with z.open(name, "w", force_zip64=True) as w:
        for _ in range(megabytes):
            w.write(bytes(1 << 20))


def _declare_size(archive: Path, member: str, size: int) -> None:
    """Rewrite the uncompressed size ``member``'s headers declare (local and central)."""
    raw = bytearray(archive.read_bytes())
    with zipfile.ZipFile(archive) as z:
        local = z.getinfo(member).header_offset
    raw[local + 22 : local + 26] = size.to_bytes(4, "little")
    at, patched = 0, 0
    while (at := raw.find(b"PK\x01\x02", at + 1)) > 0:  # central directory entries
        n = int.from_bytes(raw[at + 28 : at + 30], "little")
        if raw[at + 46 : at + 46 + n] == member.encode():
            raw[at + 24 : at + 28] = size.to_bytes(4, "little")
            patched += 1
    assert patched == 1
    archive.write_bytes(bytes(raw))


def test_check_bounds_what_it_decompresses(got_archive: tuple[Path, Path], tmp_path: Path) -> None:
    data, good = got_archive
    bomb = tmp_path / "bomb.zip"  # 100 MB of zeros in 100 KB
    with zipfile.ZipFile(good) as g, zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as z:
        for i in g.infolist():
            if i.filename != B1:
                z.writestr(i, g.read(i))
        _zeros_entry(z, B1, 50)
        _zeros_entry(z, f"{S1}/{S1}_002.txt", 50)
    assert bomb.stat().st_size < 1 << 20
    problems = check_archive("got10k", bomb, data).problems
    assert len(problems) == 2, problems
    assert f"{B1}: 52428800 bytes uncompressed, more than 5 lines can take" in problems[0]
    assert problems[0].endswith("not decompressed")
    # an entry whose headers lie about its size: never more than its bound is read
    liar = tmp_path / "liar.zip"
    with zipfile.ZipFile(good) as g, zipfile.ZipFile(liar, "w", zipfile.ZIP_DEFLATED) as z:
        for i in g.infolist():
            z.writestr(i.filename, g.read(i) if i.filename != B1 else b"1,2,3,4\n" * 100_000)
    _declare_size(liar, B1, 100)
    (problem,) = check_archive("got10k", liar, data).problems
    assert f"{B1}: cannot be decompressed (Bad CRC-32" in problem
    # an archive larger than its sequences' entries can be is not opened
    big = tmp_path / "big.zip"
    with zipfile.ZipFile(big, "w", zipfile.ZIP_STORED) as z:
        z.writestr(B1, np.random.default_rng(0).bytes(3 << 20))
    (problem,) = check_archive("got10k", big, data).problems
    assert "more than an archive of 2 sequences can take" in problem
    # many extra entries: 20 named, the rest counted
    many = _rewrite(good, tmp_path / "many.zip", {f"x{i}.txt": b"1" for i in range(50)})
    problems = check_archive("got10k", many, data).problems
    assert len(problems) == 21 and problems[-1].endswith("and 30 more extra entries")
    res = run_cli("pack", "got10k", "--check", str(bomb), "--data", str(data))
    assert (
        res.returncode == 2 and "Traceback" not in res.stderr and "not decompressed" in res.stderr
    )


def test_pack_refuses_an_empty_result(tmp_path: Path) -> None:
    results = _results(tmp_path / "res", TN, times=False)
    (results / f"{TN[0][0]}.txt").write_text("\n\n")
    with pytest.raises(SubmissionError, match=r"-3TIfnTSM6c_2\.txt: result file is empty"):
        pack("trackingnet", results, tmp_path / "tn.zip")
    assert not (tmp_path / "tn.zip").exists()

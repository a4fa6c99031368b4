"""Inside the field's toolkits: the official VOT toolkit through TraX, and got10k's experiments.

The VOT toolkit (0.7.4, with attributee 0.1.9) declares opencv-python, which would remove
OpenCV's contrib trackers from our environment, so the ``vot_toolkit`` fixture
(tests/conftest.py) installs it into a virtual environment of its own (from the package index,
about 20 s) and the tests let it run our tracker with this interpreter.
"""

from __future__ import annotations

import glob
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tosd_track.commands.score import score
from tosd_track.errors import DatasetError
from tosd_track.integrations.vot_workspace import write_workspace
from tosd_track.metrics.ope import evaluate_ope


def _one_sequence(vot_root: Path, tmp_path: Path, name: str) -> Path:
    data = tmp_path / "data"
    data.mkdir()
    os.symlink(vot_root / name, data / name)
    (data / "list.txt").write_text(f"{name}\n")
    return data


@pytest.mark.slow
def test_official_vot_toolkit_agrees_with_our_scorer(
    vot_root: Path, tmp_path: Path, vot_toolkit: Path
) -> None:
    data = _one_sequence(vot_root, tmp_path, "ball1")
    ws = tmp_path / "ws"
    out = subprocess.run(
        [sys.executable, "-m", "tosd_track.commands.cli", "vot-workspace", str(data), str(ws)],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    for cmd in (
        ["evaluate", "--workspace", str(ws), "tosd"],
        ["analysis", "--workspace", str(ws), "tosd", "--format", "json"],
    ):
        run = subprocess.run(
            [str(vot_toolkit), *cmd], capture_output=True, text=True, cwd=ws, timeout=600
        )
        assert run.returncode == 0, run.stdout + run.stderr
    assert (ws / "results/tosd/baseline/ball1/ball1_001.bin").is_file()
    analysis = json.loads(Path(sorted(glob.glob(str(ws / "analysis/*.json")))[-1]).read_text())
    ar, eao = analysis["results"]["baseline"]["results"][:2]
    accuracy, failures = ar[0][0], ar[0][1]
    ours = score("vot", ws / "results", data=data)["trackers"]["tosd"]["baseline"]
    assert abs(ours["accuracy"] - accuracy) < 0.001
    assert abs(ours["failures_per_sequence"] - failures) < 0.001 and ours["failures"] == round(
        failures
    )
    assert abs(ours["eao"] - eao[0][0]) < 0.001


def test_workspace_refusals(vot_root: Path, tmp_path: Path) -> None:
    ws = tmp_path / "ws"
    ws.mkdir()
    (ws / "keep.txt").write_text("x")
    with pytest.raises(DatasetError, match="exists and is not empty"):
        write_workspace(vot_root, ws)
    with pytest.raises(DatasetError, match=r"no list\.txt"):
        write_workspace(tmp_path / "ws", tmp_path / "other")
    # --force never deletes a folder it did not make: the user's file stays
    with pytest.raises(DatasetError, match=r"no \.tosd-track-workspace"):
        write_workspace(vot_root, ws, force=True)
    assert (ws / "keep.txt").read_text() == "x"
    ws = tmp_path / "ws2"
    write_workspace(vot_root, ws)
    seqs = (ws / "sequences/list.txt").read_text().split()
    assert {"bag", "ball1", "book"} <= set(seqs)
    assert "channels.color=color/%08d.jpg" in (ws / "sequences/bag/sequence").read_text()
    assert (ws / "sequences/bag/color/00000196.jpg").resolve().is_file()
    assert (ws / "sequences/book/occlusion.tag").is_file()
    ini = (ws / "trackers.ini").read_text()
    assert "protocol = traxpython" in ini and f"python = {sys.executable}" in ini


def test_trax_server_tracks_and_rejects_unsupported_region(vot_root: Path, tmp_path: Path) -> None:
    """A real TraX client runs a session; a client breaking the protocol gets a TraX quit."""
    pytest.importorskip("trax")
    from trax.client import Client
    from trax.image import FileImage
    from trax.region import Rectangle

    frames = [FileImage.create(str(vot_root / f"ball1/{i:08d}.jpg")) for i in (1, 2)]

    def start() -> tuple[subprocess.Popen[bytes], Client]:
        proc = subprocess.Popen(
            [sys.executable, "-m", "tosd_track.integrations.trax"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
        )
        assert proc.stdin is not None and proc.stdout is not None
        return proc, Client(
            stream=(proc.stdin.fileno(), proc.stdout.fileno()),
            timeout=60,
            log=str(tmp_path / "trax.log"),
        )

    proc, client = start()
    try:
        state, _ = client.initialize(
            {"color": frames[0]}, [(Rectangle.create(492, 417, 48, 47), {})], {}
        )
        state, _ = client.frame({"color": frames[1]}, {}, [])
        x, y, w, _ = state[0][0].bounds()
        assert abs(x - 492) < 30 and abs(y - 417) < 30 and w > 0
        client.quit()
        assert proc.wait(timeout=30) == 0  # a clean end of session
    finally:
        proc.kill()
    # a client that breaks the protocol (an URL image: not offered) or sends a mask with no pixel
    # of the target gets a TraX quit message and the server ends; nothing hangs
    frame = vot_root / "ball1/00000001.jpg"
    for line in (
        b'@@TRAX:initialize "http://example.com/x.jpg" "1,2,3,4"\n',
        f'@@TRAX:initialize "file://{frame}" "m1,1,3,3,9"\n'.encode(),
    ):
        raw = subprocess.Popen(
            [sys.executable, "-m", "tosd_track.integrations.trax"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        assert raw.stdout is not None and raw.stdout.readline().startswith(b"@@TRAX:hello")
        try:
            out, _ = raw.communicate(line, timeout=30)
        finally:
            raw.kill()
        assert b"@@TRAX:quit" in out


def test_got10k_experiment_runs_our_tracker(otb_root: Path, tmp_path: Path) -> None:
    """The real got10k ExperimentOTB, on one real sequence, with the adapter."""
    pytest.importorskip("got10k")
    from got10k.datasets import OTB
    from got10k.experiments import ExperimentOTB

    from tosd_track.integrations.got10k import TOSDGot10k

    # OTB(root, 2015, download=False) insists on all 100 sequences; build it around one real
    # folder with got10k's own reading code (its __getitem__ and ground-truth parsing)
    seq_dir = otb_root / "Crossing"
    dataset = OTB.__new__(OTB)
    dataset.root_dir, dataset.version = str(otb_root), 2015
    dataset.anno_files = [str(seq_dir / "groundtruth_rect.txt")]
    dataset.seq_dirs, dataset.seq_names = [str(seq_dir)], ["Crossing"]
    experiment = ExperimentOTB.__new__(ExperimentOTB)
    experiment.dataset = dataset
    experiment.result_dir, experiment.report_dir = (
        str(tmp_path / "results"),
        str(tmp_path / "reports"),
    )
    experiment.nbins_iou, experiment.nbins_ce = 21, 51
    tracker = TOSDGot10k("fusion")
    experiment.run(tracker)
    perf = experiment.report([tracker.name])[tracker.name]["overall"]
    boxes = np.loadtxt(tmp_path / "results" / tracker.name / "Crossing.txt", delimiter=",")
    gt = dataset[0][1]
    ours = evaluate_ope([boxes], [gt])
    assert abs(ours.sr - perf["success_score"]) < 1e-6
    assert abs(ours.pr - perf["precision_score"]) < 1e-6
    assert perf["success_score"] > 0.5  # and the tracker really tracked


MULTISTART_STACK = """\
title: VOT2020 short-term baseline (multistart) on a VOT2020-like copy
experiments:
  baseline:
    type: multistart
    analyses:
      - type: multistart_eao_score
        name: eaoscore
        low: 115
        high: 755
      - type: multistart_eao_curve
        name: eaocurve
        high: 755
      - type: multistart_average_ar
        name: ar
"""


@pytest.mark.slow
def test_official_vot_toolkit_multistart_agrees_with_our_runner_and_scorer(
    vot_root: Path, tmp_path: Path, vot_toolkit: Path
) -> None:
    """vot-toolkit 0.7.4 runs our tracker over TraX on the VOT2020 multistart baseline (a
    VOT2020-like copy of ball1: anchors 0 and 50 forward, 100 backward; mask ground truth): its
    analysis equals our scoring of its result files, and our runner makes the same runs."""
    from tosd_track.commands.score import score_stack
    from tosd_track.datasets.vot import load_vot_sequence
    from tosd_track.datasets.vot2020_like import make_vot2020_like
    from tosd_track.evaluation.multistart_run import run_multistart
    from tosd_track.regions.lists import MASK, RECTANGLE
    from tosd_track.registry import make_tracker
    from tosd_track.results.multistart import read_multistart_runs

    ws = tmp_path / "ws"
    make_vot2020_like(vot_root, ws / "sequences", sequences=["ball1"])
    repo = Path(__file__).resolve().parents[1]
    (ws / "stack.yaml").write_text(MULTISTART_STACK)
    # this checkout's server (paths puts it first on sys.path), whatever else is installed
    (ws / "trackers.ini").write_text(
        "[tosd]\nlabel = tosd\nprotocol = traxpython\n"
        "command = import runpy; runpy.run_module('tosd_track.integrations.trax', "
        "run_name='__main__')\n"
        f"paths = {repo}\npython = {sys.executable}\nenv_TOSD_TRACK_CONFIG = fusion\n"
    )
    (ws / "config.yaml").write_text(
        "registry:\n- ./trackers.ini\nstack: stack.yaml\nsequences: sequences\n"
    )
    for cmd in (
        ["evaluate", "--workspace", str(ws), "tosd"],
        ["analysis", "--workspace", str(ws), "tosd", "--format", "json"],
    ):
        run = subprocess.run(
            [str(vot_toolkit), *cmd], capture_output=True, text=True, cwd=ws, timeout=600
        )
        assert run.returncode == 0, run.stdout + run.stderr
    analysis = json.loads(Path(sorted(glob.glob(str(ws / "analysis/*.json")))[-1]).read_text())
    eao, curve, ar = analysis["results"]["baseline"]["results"]
    ours = score_stack("vot2020/shortterm", ws / "results", ws / "sequences")
    f = ours["trackers"]["tosd"]["baseline"]
    np.testing.assert_allclose(
        [f["eao"], f["accuracy"], f["robustness"]], [eao[0][0], ar[0][0], ar[0][1]], atol=1e-9
    )
    np.testing.assert_allclose(f["eao_curve"], curve[0][0], atol=1e-9)
    seq = load_vot_sequence(ws / "sequences" / "ball1")
    # the server answers the mask ground truth with the tracker's masks (its box where it has none)
    runs = run_multistart(make_tracker("tosd:fusion"), seq, output="mask")
    theirs = read_multistart_runs(ws / "results" / "tosd", "ball1", [r.anchor for r in runs])
    assert [r.anchor for r in runs] == [0, 50, 100]
    for r in runs:
        t = theirs[r.anchor]
        assert t.kinds.tolist() == r.regions.kinds.tolist()
        rect = np.flatnonzero(t.kinds == RECTANGLE)
        # the toolkit stores float32 coordinates
        np.testing.assert_allclose(t.params[rect, :4], r.regions.params[rect, :4], atol=1e-3)
        for i in np.flatnonzero(t.kinds == MASK):  # the same pixels (each cropped its own way)
            for a, b in zip(t.masks[i].runs, r.regions.masks[i].runs, strict=True):
                assert a.tolist() == b.tolist()


@pytest.mark.slow
def test_official_vot_toolkit_vot2020_stack_with_mask_answers_agrees_with_our_scorer(
    vot_root: Path, tmp_path: Path, vot_toolkit: Path
) -> None:
    """``vot-workspace --stack vot2020/shortterm`` on a VOT2020-like copy of ball1: the toolkit's
    own stack (baseline, realtime, unsupervised) runs our server, which answers the mask
    ground truth with masks; ``score vot --stack`` equals the toolkit's analysis (about 15 s)."""
    from tosd_track.datasets.vot2020_like import make_vot2020_like
    from tosd_track.regions.lists import MASK
    from tosd_track.results.multistart import read_multistart_runs

    make_vot2020_like(vot_root, tmp_path / "data", sequences=["ball1"])
    ws, out = tmp_path / "ws", tmp_path / "out"
    cli = [sys.executable, "-m", "tosd_track.commands.cli"]
    made = subprocess.run(
        [*cli, "vot-workspace", str(tmp_path / "data"), str(ws), "--stack", "vot2020/shortterm"],
        capture_output=True,
        text=True,
    )
    assert made.returncode == 0, made.stderr
    assert "stack: vot2020/shortterm\n" in (ws / "config.yaml").read_text()
    repo = Path(__file__).resolve().parents[1]
    (ws / "trackers.ini").write_text(  # this checkout's server, whatever else is installed
        "[tosd]\nlabel = tosd\nprotocol = traxpython\n"
        "command = import runpy; runpy.run_module('tosd_track.integrations.trax', "
        "run_name='__main__')\n"
        f"paths = {repo}\npython = {sys.executable}\nenv_TOSD_TRACK_CONFIG = fusion\n"
    )
    for cmd in (
        ["evaluate", "--workspace", str(ws), "tosd"],
        ["analysis", "--workspace", str(ws), "tosd", "--format", "json"],
    ):
        run = subprocess.run(
            [str(vot_toolkit), *cmd], capture_output=True, text=True, cwd=ws, timeout=600
        )
        assert run.returncode == 0, run.stdout + run.stderr
    for anchor, traj in read_multistart_runs(ws / "results/tosd", "ball1", [0, 50, 100]).items():
        # masks where the tracker has one (here: every frame after the initialisation)
        assert (traj.kinds[1:] == MASK).mean() > 0.9, anchor
    where = ["--results", str(ws / "results"), "--data", str(ws / "sequences"), "--out", str(out)]
    scored = subprocess.run(
        [*cli, "score", "vot", "--stack", "vot2020/shortterm", *where],
        capture_output=True,
        text=True,
    )
    assert scored.returncode == 0, scored.stderr
    ours = json.loads((out / "report.json").read_text())["trackers"]["tosd"]
    analysis = json.loads(Path(sorted(glob.glob(str(ws / "analysis/*.json")))[-1]).read_text())
    results = analysis["results"]
    for exp in ("baseline", "realtime"):
        eao, curve, ar = results[exp]["results"]
        f = ours[exp]
        np.testing.assert_allclose(
            [f["eao"], f["accuracy"], f["robustness"]], [eao[0][0], ar[0][0], ar[0][1]], atol=1e-9
        )
        np.testing.assert_allclose(f["eao_curve"], curve[0][0], atol=1e-9)
    (accuracy,) = results["unsupervised"]["results"]
    assert ours["unsupervised"]["accuracy"] == pytest.approx(accuracy[0][0], abs=1e-9)
    assert 0.3 < ours["baseline"]["accuracy"] <= 1  # the tracker really tracked


#: the toolkit's ``vot2020/longterm`` stack without its ``redetection`` experiment, which
#: vot-toolkit 0.7.4 cannot run (see the test below)
LONGTERM_ONLY_STACK = """\
title: VOT-LT2020 challenge, its longterm experiment only
experiments:
  longterm:
    type: unsupervised
    repetitions: 1
    analyses:
      - type: average_tpr
        name: average_tpr
      - type: pr_curve
      - type: f_curve
"""

#: the redetection experiment run through the toolkit's Python API with its transformer given
#: the workspace's cache (the workaround for votchallenge/toolkit issue 126)
REDETECTION_WITH_CACHE = """\
from vot.experiment import run_experiment
from vot.workspace import Workspace

ws = Workspace.load(".")
exp = ws.stack.experiments["redetection"]
for transformer in exp.transformers:
    transformer._cache = ws.storage.substorage("cache").substorage("transformer")
run_experiment(exp, ws.registry["tosd"], list(ws.dataset))
"""


@pytest.mark.slow
def test_official_vot_toolkit_longterm_stack_agrees_with_our_scorer_and_runner(
    vot_root: Path, tmp_path: Path, vot_toolkit: Path
) -> None:
    """``vot-workspace --stack vot2020/longterm`` on ball1 (plain VOT layout): the toolkit runs our
    server on the ``longterm`` experiment; ``score vot --stack`` equals its ``average_tpr``,
    ``pr_curve`` and ``f_curve`` to 1e-9, its trajectory and confidences are our runner's; its
    ``redetection`` experiment, run with the cache it lacks, is our ``mode="toolkit"``
    redetection sequence's run (10 to 30 s once the toolkit is installed)."""
    from contextlib import closing
    from dataclasses import replace

    from tosd_track.datasets import Sequence
    from tosd_track.datasets.redetection import make_redetection_sequence, toolkit_cache_name
    from tosd_track.datasets.vot import load_vot_sequence
    from tosd_track.evaluation.runner import (
        OnePassSchedule,
        init_box_at,
        prefetch_frames,
        run_frames,
    )
    from tosd_track.regions.lists import RECTANGLE, SPECIAL, RegionList
    from tosd_track.registry import make_tracker
    from tosd_track.results.longterm import read_longterm_runs

    data = _one_sequence(vot_root, tmp_path, "ball1")
    ws, out = tmp_path / "ws", tmp_path / "out"
    cli = [sys.executable, "-m", "tosd_track.commands.cli"]
    made = subprocess.run(
        [*cli, "vot-workspace", str(data), str(ws), "--stack", "vot2020/longterm"],
        capture_output=True,
        text=True,
    )
    assert made.returncode == 0, made.stderr
    repo = Path(__file__).resolve().parents[1]
    (ws / "trackers.ini").write_text(  # this checkout's server, whatever else is installed
        "[tosd]\nlabel = tosd\nprotocol = traxpython\n"
        "command = import runpy; runpy.run_module('tosd_track.integrations.trax', "
        "run_name='__main__')\n"
        f"paths = {repo}\npython = {sys.executable}\nenv_TOSD_TRACK_CONFIG = fusion\n"
    )

    def toolkit(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(vot_toolkit), *args, "--workspace", str(ws), "tosd"],
            capture_output=True,
            text=True,
            cwd=ws,
            timeout=600,
        )

    # vot-toolkit 0.7.4 runs the longterm experiment, then fails on redetection: the workspace
    # reads the stack file before it has a storage (vot/workspace/__init__.py: Stack.read, then
    # `experiment._storage = self._storage`), so the transformers were made with cache=None and
    # Redetection.__call__ asserts (votchallenge/toolkit issue 126)
    run = toolkit("evaluate")
    assert run.returncode != 0
    assert "Local cache is required for redetection transformer." in run.stdout + run.stderr
    assert (ws / "results/tosd/longterm/ball1/ball1_001.bin").is_file()
    # so the analysis runs on a stack of the longterm experiment only
    (ws / "stack.yaml").write_text(LONGTERM_ONLY_STACK)
    config = (ws / "config.yaml").read_text()
    (ws / "config.yaml").write_text(config.replace("vot2020/longterm", "stack.yaml"))
    for cmd in (("evaluate",), ("analysis", "--format", "json")):
        run = toolkit(*cmd)
        assert run.returncode == 0, run.stdout + run.stderr
    analysis = json.loads(Path(sorted(glob.glob(str(ws / "analysis/*.json")))[-1]).read_text())
    (prf,), ((pr, _),), ((fc, _),) = analysis["results"]["longterm"]["results"]
    where = ["--results", str(ws / "results"), "--data", str(ws / "sequences"), "--out", str(out)]
    scored = subprocess.run(
        [*cli, "score", "vot", "--stack", "vot2020/longterm", *where],
        capture_output=True,
        text=True,
    )
    assert scored.returncode == 0, scored.stderr
    ours = json.loads((out / "report.json").read_text())["trackers"]["tosd"]["longterm"]
    np.testing.assert_allclose([ours["precision"], ours["recall"], ours["f"]], prf, atol=1e-9)
    np.testing.assert_allclose(ours["pr_curve"], pr, atol=1e-9)
    f_curve = [np.nan if v is None else v for v in ours["f_curve"]]
    np.testing.assert_allclose(f_curve, np.asarray(fc, dtype=float), atol=1e-9)
    assert 0.5 < ours["f"] <= 1  # the tracker really tracked

    def our_run(seq: Sequence) -> tuple[np.ndarray, np.ndarray]:
        """Our tracker from ``init_box``: boxes and scores (NaN on frame 0)."""
        box = seq.init_box
        assert box is not None
        boxes, scores = [box], [np.nan]
        with closing(prefetch_frames(seq)) as frames:
            steps = run_frames(make_tracker("tosd:fusion"), frames, OnePassSchedule(box))
            for step in steps:
                if step.result is not None:
                    boxes.append(step.result.box)
                    scores.append(step.result.score)
        return np.array(boxes), np.array(scores)

    def check(got: tuple[RegionList, np.ndarray], boxes: np.ndarray, scores: np.ndarray) -> None:
        traj, conf = got
        assert traj.kinds[0] == SPECIAL and traj.codes[0] == 1 and conf[0] == 0  # no score
        assert (traj.kinds[1:] == RECTANGLE).all()
        np.testing.assert_allclose(traj.params[1:, :4], boxes[1:], atol=1e-3)  # float32
        # <seq>_001_confidence.value: the server's scores, as it sent them
        assert conf[1:].tolist() == scores[1:].tolist()

    seq = load_vot_sequence(ws / "sequences/ball1")
    # the toolkit's client sends the polygon; the server starts from its min-max box
    seq = replace(seq, init_box=init_box_at(seq, 0, "vot"))
    (got,) = read_longterm_runs(ws / "results/tosd", "ball1")
    check(got, *our_run(seq))

    # the redetection experiment with the cache it lacks runs, on the toolkit's 5 frames
    (ws / "config.yaml").write_text(config)
    (tmp_path / "redetection.py").write_text(REDETECTION_WITH_CACHE)
    run = subprocess.run(
        [str(vot_toolkit.with_name("python")), str(tmp_path / "redetection.py")],
        capture_output=True,
        text=True,
        cwd=ws,
        timeout=600,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    name = toolkit_cache_name("ball1")  # the toolkit names the made sequence by its cache hash
    (got,) = read_longterm_runs(ws / "results/tosd", name, "redetection")
    redet = make_redetection_sequence(seq, tmp_path / "redetection", mode="toolkit")
    assert len(redet) == len(got[0]) == 5
    boxes, scores = our_run(redet)
    traj, conf = got
    np.testing.assert_allclose(traj.params[1:, :4], boxes[1:], atol=1e-3)
    # its frames are JPEG (cv2.imwrite, quality 95), ours lossless PNG: the scores differ a little
    np.testing.assert_allclose(conf[1:], scores[1:], atol=0.01)
    jpeg = ws / "cache/transformer/vot.experiment.transformer.Redetection" / name / "color"
    on_jpeg = replace(redet, frames=[jpeg / "00000001.jpg"] * 5)
    check(got, *our_run(on_jpeg))  # on the toolkit's own frames: the same scores

"""``bench --executor ray`` on a local two-node Ray cluster (``ray.cluster_utils.Cluster``)
whose worker nodes die mid-run: a task on a dead node is retried on another, a cluster left
with no CPU stops the bench with one clear line, nothing finished is lost, and a rerun resumes
and gives the local pool's boxes."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tosd_track.execution.pool import NO_CPU_ENV

from .deadlines import wait_for
from .test_commands import EXE
from .test_safety import _alive, _slow_dataset

N_SEQ = 6
N_FRAMES = 80


def _tasks_on(node: object) -> list[int]:
    """Pids of the Ray workers of ``node`` running one of our tasks (a worker's process title
    names the task it runs; an idle one is ``ray::IDLE``)."""
    raylet = node.all_processes["raylet"][0].process.pid  # type: ignore[attr-defined]
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmd = (stat.parent / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == raylet and b"_run_task_single_thread" in cmd:
            pids.append(int(stat.parent.name))
    return pids


def _boxes(folder: Path) -> dict[str, np.ndarray]:
    return {p.name: np.loadtxt(p, delimiter=",") for p in sorted(folder.glob("*.txt"))}


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_bench_on_a_ray_cluster_whose_nodes_die(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("ray")
    from ray.cluster_utils import Cluster

    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    data = _slow_dataset(tmp_path / "ds", N_SEQ, N_FRAMES)
    out = tmp_path / "r"
    results = out / "results/tosd-fusion"
    # the head runs no task (no CPU): the work is on the two worker nodes, one CPU each
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    try:
        first, second = cluster.add_node(num_cpus=1), cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        args = [*EXE, "bench", "otb", str(data), "--trackers", "tosd:fusion", "--out", str(out)]
        args += ["--executor", "ray", "--ray-address", str(cluster.address)]
        env = {**os.environ, NO_CPU_ENV: "5"}  # stop 5 s after the last CPU is gone
        proc = subprocess.Popen(
            args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
        )
        # the first node dies in the middle of a task: Ray reruns it on the second
        wait_for(lambda: bool(_tasks_on(first)), "a task on the first node", proc=proc)
        victims = _tasks_on(first)
        cluster.remove_node(first)
        wait_for(lambda: not any(_alive(p) for p in victims), "the dead node's task to end", 120)
        # the second dies in the middle of a task once a run is finished: no CPU is left
        wait_for(
            lambda: any(results.glob("*.txt")) and bool(_tasks_on(second)),
            "a finished run and a task on the second node",
            proc=proc,
        )
        cluster.remove_node(second)
        _, err = proc.communicate(timeout=600)
        last = err.strip().splitlines()[-1]
        assert proc.returncode == 2 and "Traceback" not in err, err
        assert last.startswith(
            "tosd-track: error: the Ray cluster has had no CPU for 5 s (its nodes died or left): "
        ), err
        assert last.endswith("runs not done (finished ones are kept; run again to resume)")
        done = _boxes(results)
        assert 1 <= len(done) < N_SEQ, sorted(done)
        assert all(b.shape == (N_FRAMES, 4) for b in done.values())  # each finished run whole
        assert not list(results.glob(".*tmp"))
        # a fresh node, and the rerun resumes where the bench stopped
        cluster.add_node(num_cpus=2)
        cluster.wait_for_nodes()
        again = subprocess.run(args, capture_output=True, text=True, env=env, timeout=600)
        assert again.returncode == 0, again.stderr
        assert f"resuming: {len(done)} of {N_SEQ} runs already done" in again.stderr
    finally:
        cluster.shutdown()
    ray_boxes = _boxes(results)
    assert all(np.array_equal(ray_boxes[n], b) for n, b in done.items())  # kept as they were
    local = tmp_path / "l"
    local_args = ["--trackers", "tosd:fusion", "--out", str(local), "--workers", "2"]
    res = subprocess.run(
        [*EXE, "bench", "otb", str(data), *local_args],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    local_boxes = _boxes(local / "results/tosd-fusion")
    assert sorted(ray_boxes) == sorted(local_boxes) == [f"S{s:02d}.txt" for s in range(N_SEQ)]
    for name, boxes in local_boxes.items():  # the same boxes whichever executor ran them
        np.testing.assert_array_equal(ray_boxes[name], boxes, err_msg=name)


def test_a_task_ray_gives_up_on_is_lost_and_the_others_go_on(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    ray = pytest.importorskip("ray")
    from tosd_track.execution.pool import RAY_RETRIES, TaskLost, ray_map

    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")

    def die_on_odd(i: int) -> int:  # pickled by value: the workers need not import the tests
        if i % 2:
            os._exit(3)  # the worker dies, on every retry too
        return 10 * i

    ray.init(address="local", num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        got = dict(ray_map(die_on_odd, [0, 1, 2]))
    finally:
        ray.shutdown()
    assert RAY_RETRIES >= 1 and got[0] == 0 and got[2] == 20
    assert isinstance(got[1], TaskLost) and str(got[1]).startswith("lost on the Ray cluster: ")


@pytest.mark.parametrize("value", ["abc", "-1", "inf"])
def test_bad_no_cpu_seconds_is_one_line(tmp_path: Path, value: str) -> None:
    """Refused before Ray starts or anything runs."""
    pytest.importorskip("ray")
    data = _slow_dataset(tmp_path / "ds", 1, 3)
    env = {**os.environ, NO_CPU_ENV: value, "RAY_USAGE_STATS_ENABLED": "0"}
    out = tmp_path / "o"
    res = subprocess.run(
        [*EXE, "bench", "otb", str(data), "--executor", "ray", "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert res.stderr.strip().splitlines() == [
        f"tosd-track: error: {NO_CPU_ENV}={value!r}: expected a number of seconds > 0"
    ]
    assert not out.exists()

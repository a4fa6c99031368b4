"""Issue 16 for the VOT integrations, through the real commands in a subprocess: ``vot-workspace
--force`` deletes only what it made, a refused command writes nothing, bad values never reach
``trackers.ini``, and the TraX server ends every bad session with one line and a non-zero exit."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tosd_track.integrations.vot_workspace import MARKER

EXE = [sys.executable, "-m", "tosd_track.commands.cli"]


def cli(*args: str, prelude: str = "") -> subprocess.CompletedProcess[str]:
    """``tosd-track ARGS``; ``prelude`` is Python run first in that process (fault injection)."""
    code = f"import sys\n{prelude}\nfrom tosd_track.commands.cli import main\nsys.exit(main(sys.argv[1:]))"
    return subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=300
    )


def one_line_error(out: subprocess.CompletedProcess[str], needle: str, code: int = 2) -> None:
    assert out.returncode == code, (out.returncode, out.stderr)
    assert "Traceback" not in out.stderr, out.stderr
    lines = [line for line in out.stderr.strip().splitlines() if line]
    assert len(lines) == 1 and needle in lines[0], out.stderr


def snapshot(root: Path) -> dict[str, str]:
    """Every entry under ``root`` with its content or link target (what "untouched" means)."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        if p.is_symlink():
            out[rel] = "-> " + os.readlink(p)
        elif p.is_file():
            out[rel] = p.read_bytes().hex()[:64] + str(p.stat().st_size)
        else:
            out[rel] = "dir"
    return out


@pytest.fixture
def data(vot_root: Path, tmp_path: Path) -> Path:
    """A private copy of two real VOT sequences (the commands below may try to delete it)."""
    d = tmp_path / "v"
    d.mkdir()
    for name in ("ball1", "book"):
        shutil.copytree(vot_root / name, d / name)
    (d / "list.txt").write_text("ball1\nbook\n")
    return d


# ------------------------------------------------------------------------------ vot-workspace


@pytest.mark.parametrize("where", ["same", "inside", "parent", "linked sequence"])
def test_workspace_force_never_deletes_the_input(data: Path, where: str) -> None:
    inp, ws = data, {"same": data, "inside": data / "ws", "parent": data.parent}.get(where)
    if ws is None:  # a dataset whose sequence is a link to a folder elsewhere: that folder
        inp = data.parent / "linked"
        inp.mkdir()
        (inp / "list.txt").write_text("book\n")
        os.symlink(data / "book", inp / "book")
        ws = data / "book"
    before = snapshot(data.parent)
    out = cli("vot-workspace", str(inp), str(ws), "--force")
    one_line_error(out, "overlaps the input")
    assert snapshot(data.parent) == before  # nothing deleted, nothing written


def test_workspace_force_refuses_a_folder_it_did_not_make(data: Path, tmp_path: Path) -> None:
    ws = tmp_path / "thesis"
    ws.mkdir()
    (ws / "thesis.txt").write_text("four years of work")
    before = snapshot(tmp_path)
    one_line_error(cli("vot-workspace", str(data), str(ws), "--force"), f"no {MARKER}")
    one_line_error(cli("vot-workspace", str(data), str(ws)), "use --force")
    assert snapshot(tmp_path) == before
    # a forged or tampered list does not lead the removal elsewhere either
    for forged in (
        "not our header\nf thesis.txt\n",
        "# tosd-track vot-workspace made these entries; --force removes only them\nf ../v/list.txt\n",
    ):
        (ws / MARKER).write_text(forged)
        one_line_error(cli("vot-workspace", str(data), str(ws), "--force"), str(ws))
        assert (ws / "thesis.txt").is_file() and (data / "list.txt").is_file()


def test_workspace_force_removes_only_what_it_made(data: Path, tmp_path: Path) -> None:
    ws = tmp_path / "ws"
    out = cli("vot-workspace", str(data), str(ws))
    assert out.returncode == 0, out.stderr
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".ws.")]  # no scratch left
    assert (ws / MARKER).is_file() and (ws / "config.yaml").is_file()
    # what the toolkit and the user add to the workspace is theirs
    (ws / "results/tosd").mkdir(parents=True)
    (ws / "results/tosd/ball1_001.bin").write_text("run")
    (ws / "sequences/book/notes.txt").write_text("mine")
    (ws / "sequences/list.txt").write_text("ball1\n")  # ours, edited: kept, the run stops
    data_before = snapshot(data)
    (data / "list.txt").write_text("book\n")
    before = snapshot(ws)
    one_line_error(
        cli("vot-workspace", str(data), str(ws), "--force"),
        "sequences/list.txt: edited since tosd-track vot-workspace wrote it; kept",
    )
    assert snapshot(ws) == before and (ws / "sequences/list.txt").read_text() == "ball1\n"
    (ws / "sequences/list.txt").unlink()  # moved away: the rerun may write it again
    out = cli("vot-workspace", str(data), str(ws), "--force")
    assert out.returncode == 0, out.stderr
    assert (ws / "results/tosd/ball1_001.bin").read_text() == "run"
    assert (ws / "sequences/book/notes.txt").read_text() == "mine"
    assert (ws / "sequences/list.txt").read_text() == "book\n"
    assert not (ws / "sequences/ball1").exists()  # the earlier run's sequence is gone
    assert (ws / "sequences/book/color/00000001.jpg").resolve().is_file()
    (data / "list.txt").write_text("ball1\nbook\n")
    assert snapshot(data) == data_before
    # a file in the way that the command did not make is refused, before anything is removed
    (ws / "stack.yaml").unlink()
    (ws / "stack.yaml").mkdir()
    before = snapshot(ws)
    one_line_error(cli("vot-workspace", str(data), str(ws), "--force"), "stack.yaml")
    assert snapshot(ws) == before


def test_workspace_failure_midway_leaves_no_finished_looking_workspace(
    data: Path, tmp_path: Path
) -> None:
    ws = tmp_path / "ws"
    # the disk fills up at the 100th frame link
    fail = (
        "import errno, os\nreal, n = os.symlink, [0]\n"
        "def symlink(*a, **k):\n    n[0] += 1\n"
        "    if n[0] == 100: raise OSError(errno.ENOSPC, 'No space left on device')\n"
        "    return real(*a, **k)\nos.symlink = symlink"
    )
    one_line_error(cli("vot-workspace", str(data), str(ws), prelude=fail), "No space left")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v"]  # no half workspace, no scratch
    assert cli("vot-workspace", str(data), str(ws)).returncode == 0
    # a rerun that fails while moving the new workspace in: no config.yaml, and --force recovers
    fail = (
        "import os\nreal = os.rename\n"
        "def rename(a, b):\n    if str(b).endswith('config.yaml'): raise OSError(5, 'I/O error')\n"
        "    return real(a, b)\nos.rename = rename"
    )
    out = cli("vot-workspace", str(data), str(ws), "--force", prelude=fail)
    one_line_error(out, "I/O error")
    assert not (ws / "config.yaml").exists() and (ws / MARKER).is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v", "ws"]
    assert cli("vot-workspace", str(data), str(ws), "--force").returncode == 0
    assert (ws / "config.yaml").is_file() and (ws / "sequences/list.txt").is_file()


@pytest.mark.parametrize(
    ("config", "needle"),
    [
        ("x\npython = /bin/sh", "control character"),
        ("fusion\r", "control character"),
        ("nope", "unknown configuration 'nope'"),
        ("/nonexistent/tracker.toml", "configuration file not found"),
    ],
)
def test_workspace_refuses_a_bad_config_before_writing(
    data: Path, tmp_path: Path, config: str, needle: str
) -> None:
    ws = tmp_path / "ws"
    one_line_error(cli("vot-workspace", str(data), str(ws), "--config", config), needle)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v"]


def test_workspace_ini_holds_plain_values(data: Path, tmp_path: Path) -> None:
    toml = tmp_path / "my.toml"
    toml.write_text("w_motion = 0.2\n")
    # a relative TOML path is written as an absolute one: the toolkit starts us elsewhere
    out = subprocess.run(
        [*EXE, "vot-workspace", str(data), "ws", "--config", "my.toml"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    ini = (tmp_path / "ws/trackers.ini").read_text().splitlines()
    assert f"env_TOSD_TRACK_CONFIG = {toml.resolve()}" in ini
    assert f"python = {sys.executable}" in ini and len(ini) == 6
    # the python line is checked like the others (library call: the CLI has no option for it)
    prelude = (
        "from tosd_track.integrations import vot_workspace as v\n"
        "w, py = v.write_workspace, sys.argv.pop()\n"
        "v.write_workspace = lambda *a, **k: w(*a, **k, python=py)"
    )
    for python, needle in (
        ("/usr/bin/python\n[evil]", "control character"),
        ("/no/py", "not found"),
    ):
        out = cli("vot-workspace", str(data), str(tmp_path / "ws2"), python, prelude=prelude)
        one_line_error(out, needle)
    assert not (tmp_path / "ws2").exists()


# ------------------------------------------------------------------------------ TraX server

SERVERS = {
    "module": [sys.executable, "-m", "tosd_track.integrations.trax"],
    "cli": [*EXE, "trax"],
}


def start_server(
    how: str = "module", *extra: str, timeout: str | None = None
) -> subprocess.Popen[bytes]:
    env = dict(os.environ)
    env.pop("TOSD_TRACK_TRAX_TIMEOUT", None)
    if timeout is not None:
        env["TOSD_TRACK_TRAX_TIMEOUT"] = timeout
    return subprocess.Popen(
        [*SERVERS[how], *extra],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )


def ended(proc: subprocess.Popen[bytes], wait: float = 60) -> subprocess.CompletedProcess[str]:
    """The server's exit status and stderr once it has ended on its own (killed if it hangs)."""
    try:
        proc.wait(timeout=wait)
    finally:
        proc.kill()
        proc.wait()
    assert proc.stderr is not None
    return subprocess.CompletedProcess(proc.args, proc.returncode, "", proc.stderr.read().decode())


@pytest.mark.parametrize(
    ("case", "how"),
    [
        ("box outside the image", "module"),
        ("box outside the image", "cli"),
        ("missing first frame", "module"),
        ("missing later frame", "cli"),
        ("undecodable frame", "module"),
    ],
)
def test_trax_bad_frame_or_box_is_a_quit_and_one_line(
    vot_root: Path, tmp_path: Path, case: str, how: str
) -> None:
    pytest.importorskip("trax")
    from trax import TraxException
    from trax.client import Client
    from trax.image import FileImage
    from trax.region import Rectangle

    good = FileImage.create(str(vot_root / "ball1/00000001.jpg"))
    (tmp_path / "bad.jpg").write_bytes(b"not a jpeg")
    bad = {
        "missing first frame": tmp_path / "gone.jpg",
        "missing later frame": tmp_path / "gone.jpg",
        "undecodable frame": tmp_path / "bad.jpg",
    }.get(case)
    box = (5000, 5000, 10, 10) if case == "box outside the image" else (492, 417, 48, 47)
    needle = {
        "box outside the image": "lies outside the image",
        "undecodable frame": "cannot decode image",
    }.get(case, "image file not found")
    proc = start_server(how)
    assert proc.stdin is not None and proc.stdout is not None
    client = Client(
        stream=(proc.stdin.fileno(), proc.stdout.fileno()),
        timeout=60,
        log=str(tmp_path / "client.log"),
    )
    first = FileImage.create(str(bad)) if case != "missing later frame" and bad else good
    with pytest.raises(TraxException, match=needle):  # the client hears why
        client.initialize({"color": first}, [(Rectangle.create(*box), {})], {})
        client.frame({"color": FileImage.create(str(bad))}, {}, [])
    one_line_error(ended(proc), needle)


def test_trax_clean_session_exits_zero(vot_root: Path, tmp_path: Path) -> None:
    pytest.importorskip("trax")
    from trax.client import Client
    from trax.image import FileImage
    from trax.region import Polygon

    proc = start_server("cli", "--timeout", "30")
    assert proc.stdin is not None and proc.stdout is not None
    client = Client(
        stream=(proc.stdin.fileno(), proc.stdout.fileno()),
        timeout=60,
        log=str(tmp_path / "client.log"),
    )
    frame = FileImage.create(str(vot_root / "ball1/00000001.jpg"))
    poly = Polygon.create([(492, 417), (540, 417), (540, 464), (492, 464)])
    state, _ = client.initialize({"color": frame}, [(poly, {})], {})
    x, _, w, _ = state[0][0].bounds()
    assert abs(x - 492) < 1 and abs(w - 48) < 1
    client.quit()
    out = ended(proc)
    assert out.returncode == 0 and out.stderr == "", out.stderr


@pytest.mark.parametrize(
    ("case", "lines", "needle"),
    [
        ("garbage then end of input", b"hello\n@@TRAX:bogus x y\n", "without a quit message"),
        ("broken initialize", b'@@TRAX:initialize "1,2,3,4"\n@@TRAX:frame\n', "broke the protocol"),
        ("nothing after hello", b"", "without a quit message"),
    ],
)
def test_trax_garbage_from_the_client_ends_the_server(case: str, lines: bytes, needle: str) -> None:
    pytest.importorskip("trax")
    proc = start_server()
    assert proc.stdout is not None and proc.stdout.readline().startswith(b"@@TRAX:hello")
    try:
        out, err = proc.communicate(lines, timeout=60)  # then the input ends
    finally:
        proc.kill()
    assert out.startswith(b"@@TRAX:quit") and needle.encode() in out, out
    one_line_error(
        subprocess.CompletedProcess(proc.args, proc.returncode, "", err.decode()), needle
    )


@pytest.mark.parametrize("how", ["env", "cli"])
def test_trax_client_that_keeps_stdin_open_is_timed_out(how: str) -> None:
    """Garbage, then silence with the pipe held open: the server gives up after the timeout."""
    pytest.importorskip("trax")
    proc = (
        start_server(timeout="2")
        if how == "env"
        else start_server("cli", "--timeout", "2", timeout="1000")
    )
    assert proc.stdin is not None and proc.stdout is not None
    assert proc.stdout.readline().startswith(b"@@TRAX:hello")
    proc.stdin.write(b"garbage\n@@TRAX:initi")  # half a message, and the pipe stays open
    proc.stdin.flush()
    began = time.monotonic()
    out = ended(proc, wait=60)
    assert time.monotonic() - began < 30
    one_line_error(out, "TraX client silent for 2 s")


@pytest.mark.parametrize("value", ["abc", "0", "-1", "inf"])
def test_trax_bad_timeout_is_one_line(value: str) -> None:
    pytest.importorskip("trax")
    proc = start_server(timeout=value)
    assert proc.stdin is not None
    proc.stdin.close()
    one_line_error(ended(proc), "TOSD_TRACK_TRAX_TIMEOUT")
    out = cli("trax", "--timeout", value) if value != "abc" else None
    if out is not None:
        one_line_error(out, f"--timeout {float(value)!r}")

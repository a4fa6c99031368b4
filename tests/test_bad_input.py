"""Bad input through the real ``tosd-track`` command: exit status 2 and one line naming the fault,
or a ``warning:`` line where the input is usable (issue 16)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tosd_track.benchmark import BenchConfig
from tosd_track.config import TrackerConfig, load_config
from tosd_track.errors import ConfigError

EXE = [sys.executable, "-m", "tosd_track.cli"]


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*EXE, *args], capture_output=True, text=True, timeout=300, cwd=cwd)


def one_line_error(out: subprocess.CompletedProcess[str], needle: str) -> None:
    """Exit status 2, no traceback, and exactly one stderr line containing ``needle``."""
    assert out.returncode == 2, (out.returncode, out.stderr)
    assert "Traceback" not in out.stderr, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, out.stderr
    assert needle in lines[0], out.stderr


# -- 3. configuration values of the wrong type ---------------------------------------------------


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('use_topology = "false"', "use_topology must be a bool, got 'false'"),
        ("template_px = true", "template_px must be an int, got True"),
        ("n_candidates = 2.5", "n_candidates must be an int, got 2.5"),
        ('color_bins = "a"', "color_bins must be a list of 3 ints, got 'a'"),
        ("color_bins = [16, 8]", "color_bins must be a list of 3 ints, got [16, 8]"),
        ("color_bins = [16, 8, 4.5]", "color_bins must be a list of 3 ints, got [16, 8, 4.5]"),
        ("w_color = nan", "w_color must be a finite number, got nan"),
        ("w_color = true", "w_color must be a finite number, got True"),
        ("name = 3", "name must be a string, got 3"),
    ],
)
def test_tracker_config_exact_types(tmp_path: Path, line: str, message: str) -> None:
    path = tmp_path / "x.toml"
    path.write_text(line + "\n")
    with pytest.raises(ConfigError, match="^" + str(path).replace("\\", "\\\\") + ": ") as exc:
        load_config(path)
    assert str(exc.value) == f"{path}: {message}"


def test_tracker_config_accepts_ints_for_floats(tmp_path: Path) -> None:
    path = tmp_path / "x.toml"
    path.write_text("w_color = 1\ncolor_bins = [4, 4, 4]\nuse_topology = false\n")
    cfg = load_config(path)
    assert cfg.w_color == 1.0 and isinstance(cfg.w_color, float)
    assert cfg.color_bins == (4, 4, 4) and cfg.use_topology is False
    assert TrackerConfig.from_mapping({}, "fusion", "x") == TrackerConfig()


def test_tracker_config_type_error_through_the_command(tmp_path: Path) -> None:
    path = tmp_path / "x.toml"
    path.write_text('use_topology = "false"\n')
    out = cli("demo", "--config", str(path), "--out", str(tmp_path / "demo"))
    one_line_error(out, f"{path}: use_topology must be a bool, got 'false'")


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('force = "no"', "force must be a bool, got 'no'"),
        ('workers = "2"', "workers must be an int, got '2'"),
        ("interval = [300, 100]", "interval must be [low, high] with 0 <= low < high"),
        ("interval = [-5, 100]", "interval must be [low, high] with 0 <= low < high"),
        ("interval = [100]", "interval must be a list of 2 ints, got [100]"),
        ('trackers = ["tosd:fusion", 1]', "trackers must be a list of strings"),
        ('convention = "otb"', "convention must be one of 'vot', 'pysot', got 'otb'"),
        ("repetitions = 1.0", "repetitions must be an int, got 1.0"),
    ],
)
def test_bench_definition_exact_types(tmp_path: Path, line: str, message: str) -> None:
    path = tmp_path / "bench.toml"
    path.write_text(f'kind = "vot"\ndata = "{tmp_path.as_posix()}"\n{line}\n')
    with pytest.raises(ConfigError) as exc:
        BenchConfig.from_toml(path)
    assert str(exc.value).startswith(f"{path}: {message}"), exc.value


def test_bench_definition_good_types(tmp_path: Path) -> None:
    path = tmp_path / "bench.toml"
    path.write_text(
        f'kind = "vot"\ndata = "{tmp_path.as_posix()}"\nforce = true\nworkers = 2\n'
        'interval = [10, 20]\nsequences = ["a"]\n'
    )
    cfg = BenchConfig.from_toml(path, workers=3)
    assert cfg.force is True and cfg.workers == 3 and cfg.interval == (10, 20)
    assert cfg.data == tmp_path and cfg.sequences == ("a",)


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('force = "no"', "force must be a bool, got 'no'"),
        ('workers = "2"', "workers must be an int, got '2'"),
        ("interval = [300, 100]", "interval must be [low, high] with 0 <= low < high"),
    ],
)
def test_bench_definition_types_through_the_command(
    tmp_path: Path, line: str, message: str
) -> None:
    path = tmp_path / "bench.toml"
    path.write_text(f'kind = "vot"\ndata = "{tmp_path.as_posix()}"\n{line}\n')
    one_line_error(cli("bench", "--config", str(path)), f"{path}: {message}")

"""Every third-party package the code imports is declared in pyproject.toml, and nothing
declared is left unimported.

Walks every module of the package (``tosd_track/`` and ``trackers/``, installed as
``tosd_track.peers``) with :mod:`ast`, function-level and guarded imports included, maps each
imported top-level name to its distribution (:func:`importlib.metadata.packages_distributions`)
and checks it against the core dependencies, or the extra :data:`EXTRA_OF` gives the module.
"""

from __future__ import annotations

import ast
import importlib.metadata as md
import re
import sys
from collections import defaultdict

import pytest
from packaging.requirements import Requirement

from tosd_track.tracker.config import tomllib

from .conftest import REPO

#: module -> the extra its optional imports belong to (their own one-line error names it)
EXTRA_OF = {
    "tosd_track/execution/executors.py": "ray",  # RayExecutor: its error names the extra
    "tosd_track/execution/pool.py": "ray",  # ray_map, reached only through RayExecutor
    "tosd_track/integrations/trax.py": "vot",
    "tosd_track/integrations/got10k.py": "got10k",
}
#: declared, not imported by us, and why
NOT_IMPORTED = {"six": "got10k 0.1.3 imports six without declaring it (extra got10k)"}
#: the extras that only gather others (tests and tools)
GATHERING = {"dev"}


def _key(name: str) -> str:
    """A distribution name as PEP 503 normalises it."""
    return re.sub(r"[-_.]+", "-", name).lower()


def _declared() -> tuple[set[str], dict[str, set[str]]]:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    core = {_key(Requirement(r).name) for r in project["dependencies"]}
    extras = {
        e: {_key(Requirement(r).name) for r in reqs}
        for e, reqs in project["optional-dependencies"].items()
    }
    return core, extras


def _imports() -> dict[str, set[str]]:
    """Top-level name of each absolute import -> the modules (paths) that import it."""
    found: dict[str, set[str]] = defaultdict(set)
    for folder in ("tosd_track", "trackers"):
        for path in sorted((REPO / folder).rglob("*.py")):
            rel = path.relative_to(REPO).as_posix()
            for node in ast.walk(ast.parse(path.read_text(), rel)):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for n in names:
                    found[n.split(".")[0]].add(rel)
    return found


def _third_party() -> dict[str, set[str]]:
    """Distribution (normalised) -> the modules that import it; stdlib and our own left out."""
    dists = md.packages_distributions()
    ours = {"tosd_track", "trackers"}
    out: dict[str, set[str]] = defaultdict(set)
    for name, modules in _imports().items():
        if name in sys.stdlib_module_names or name in ours:
            continue
        # not installed here (tomli on Python >= 3.11): the import name is the distribution's
        for d in dists.get(name, [name]):
            out[_key(d)] |= modules
    return out


def test_every_import_is_declared() -> None:
    core, extras = _declared()
    missing = []
    for dist, modules in sorted(_third_party().items()):
        for m in sorted(modules):
            extra = EXTRA_OF.get(m)
            if dist in core or (extra is not None and dist in extras.get(extra, set())):
                continue
            where = f"extra {extra!r}" if extra else "the core dependencies"
            missing.append(f"{m} imports {dist}, not in {where}")
    assert not missing, "\n".join(missing)


def test_nothing_declared_is_unused() -> None:
    core, extras = _declared()
    imported = _third_party()
    unused = sorted(d for d in core if d not in imported and d not in NOT_IMPORTED)
    assert not unused, f"declared but imported by no module: {unused}"
    for extra, dists in extras.items():
        if extra in GATHERING:
            continue
        users = {m for m, e in EXTRA_OF.items() if e == extra}
        assert users, f"extra {extra!r}: no module is marked as needing it (EXTRA_OF)"
        for d in dists - set(NOT_IMPORTED):
            assert imported.get(d, set()) & users, (
                f"extra {extra!r}: {d} imported by none of {users}"
            )


def test_scipy_and_tomli_are_declared_as_imported() -> None:
    """The two that were missing: scipy (tracking/dcf.py) and tomli on Python < 3.11 only."""
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    reqs = {_key(Requirement(r).name): Requirement(r) for r in project["dependencies"]}
    assert "scipy" in reqs and "matplotlib" not in reqs
    tomli = reqs["tomli"].marker
    assert tomli is not None
    assert tomli.evaluate({"python_version": "3.10"}) and not tomli.evaluate(
        {"python_version": "3.11"}
    )


@pytest.mark.parametrize("extra", sorted(EXTRA_OF.values()))
def test_a_missing_extra_is_named(extra: str) -> None:
    """Each optional module's error names its extra (``pip install 'tosd-track[EXTRA]'``)."""
    modules = [m for m, e in EXTRA_OF.items() if e == extra]
    assert any(f"pip install 'tosd-track[{extra}]'" in (REPO / m).read_text() for m in modules)

"""Every shell command in README.md and docs/*.md runs as written (issue 26, item 6).

The commands are the lines of the fenced ``bash`` blocks (a trailing ``\\`` joins lines; ``#``
starts a comment). Each must be one simple command, a program and its arguments, with no shell
operators: the test splits it as the shell would (``shlex``) and runs it without a shell, from a
fresh copy of the repository root (every top-level entry linked, ``out/`` empty) that has
``../shared`` beside it, so that outputs never land in the checkout. ``tosd-track``, ``python``
and ``.venv/bin/...`` are this interpreter's. A block whose commands read ``../shared`` is
skipped, with the reason, when the shared data is absent.

A block may be marked on the line just before its fence:

* ``<!-- docs-test: append ARGS -->``: each command of the block runs with ARGS appended (a
  later option wins, so ``--sequences Crossing`` or ``--steps 2`` makes a long run short); the
  page shows the full command that made its figures, the test runs the same command smaller.
  ``append NAME: ARGS`` appends only to the commands whose program or script is NAME
  (its first two words: ``tosd-track``, ``bench``, ``make_vot2020_like.py``); items are
  separated by ``;``.
* ``<!-- docs-test: slow; append ARGS -->``: the same, and the block's test is marked ``slow``
  (still run by ``pytest -q`` and CI; ``-m "not slow"`` leaves it out): a shortened run that
  still takes half a minute or more.
* ``<!-- docs-test: ci -->``: the set-up and test commands, which ``.ci/run`` runs itself; the
  test checks that they are exactly the commands of ``.ci/run``.

What a test cannot run (another toolkit's environment, placeholders for data that is not
shipped, a server) goes in ``text`` or ``console`` blocks. ``python`` blocks are compiled (the
README's is run by tests/test_newcomer.py). Links between the pages must resolve, headings
included, and the README stays short.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from .conftest import REPO, SHARED

PAGES = (REPO / "README.md", *sorted((REPO / "docs").glob("*.md")))
FENCE = re.compile(r"^```(\S*)\s*$")
MARK = re.compile(r"^<!--\s*docs-test:\s*(.*?)\s*-->\s*$")
LANGUAGES = {"bash", "text", "console", "python", "toml", "json"}
#: what would need a shell (unquoted); the commands are run without one
SHELL_CHARS = set("();<>|&")
#: the README is the user's first page, not the manual (issue 26: at most ~200 lines)
README_MAX_LINES = 200
#: a generous bound for one shortened command on a busy 2-core machine (they take seconds)
TIMEOUT_S = 600


@dataclass(frozen=True)
class Block:
    """One fenced block: its page, the 1-based line of its opening fence, its language, the
    marker before it ("" when none) and its text."""

    page: Path
    line: int
    language: str
    mark: str
    text: str

    @property
    def options(self) -> dict[str, list[str]]:
        """The marker's items by verb (``append``, ``slow``, ``ci``), each verb's texts."""
        found: dict[str, list[str]] = {}
        for item in filter(None, (i.strip() for i in self.mark.split(";"))):
            verb, _, rest = item.partition(" ")
            assert verb in ("append", "slow", "ci"), f"{self.where}: unknown marker {item!r}"
            assert verb != "append" or rest.strip(), f"{self.where}: append what?"
            found.setdefault(verb, []).append(rest.strip())
        return found

    def appended(self, argv: list[str]) -> list[str]:
        """The arguments the marker appends to this command: ``append ARGS`` to every command,
        ``append NAME: ARGS`` to those whose program or script is NAME."""
        names = {Path(a).name for a in argv[:2]}
        extra: list[str] = []
        for text in self.options.get("append", []):
            name, colon, args = text.partition(": ")
            if not colon:
                extra += shlex.split(text)
            elif name in names:
                extra += shlex.split(args)
        return extra

    @property
    def name(self) -> str:
        """The page's path from the repository root."""
        return (
            str(self.page.relative_to(REPO)) if self.page.is_relative_to(REPO) else self.page.name
        )

    @property
    def where(self) -> str:
        return f"{self.name}:{self.line}"

    def commands(self) -> list[tuple[int, str]]:
        """(line, command) for each command, continuation lines joined, comments kept."""
        out: list[tuple[int, str]] = []
        pending, start = "", 0
        for i, raw in enumerate(self.text.splitlines(), self.line + 1):
            if not pending:
                start = i
            if raw.rstrip().endswith("\\"):
                pending += raw.rstrip()[:-1] + " "
                continue
            command, pending = (pending + raw).strip(), ""
            if command and not command.startswith("#"):
                out.append((start, command))
        return out


def read_blocks(page: Path) -> list[Block]:
    """The fenced blocks of a Markdown page; an unclosed fence or a marker that is not just
    before a ``bash`` fence is an error naming the line."""
    lines = page.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        opening = FENCE.match(lines[i])
        mark = MARK.match(lines[i])
        if mark:
            after = FENCE.match(lines[i + 1]) if i + 1 < len(lines) else None
            if after is None or after.group(1) != "bash":
                raise AssertionError(
                    f"{page.name}:{i + 1}: a docs-test marker must precede ```bash"
                )
        if opening is None:
            i += 1
            continue
        for j in range(i + 1, len(lines)):
            if lines[j].strip() == "```":
                break
        else:
            raise AssertionError(f"{page.name}:{i + 1}: fenced block never closed")
        before = MARK.match(lines[i - 1]) if i > 0 else None
        text = "\n".join(lines[i + 1 : j])
        blocks.append(Block(page, i + 1, opening.group(1), before.group(1) if before else "", text))
        i = j + 1
    return blocks


BLOCKS = [b for page in PAGES for b in read_blocks(page)]
RUN = [b for b in BLOCKS if b.language == "bash" and "ci" not in b.options]


def _argv(command: str, block: Block, where: str) -> list[str]:
    """The command as a program and arguments, with the block's appended arguments."""
    lexer = shlex.shlex(command, posix=True, punctuation_chars=True)
    operators = [token for token in lexer if set(token) <= SHELL_CHARS]
    assert not operators and "$" not in command and "`" not in command, (
        f"{where}: {command!r} needs a shell; write one simple command per line "
        "(or put it in a text block and say why it is not run)"
    )
    argv = shlex.split(command, comments=True)
    argv += block.appended(argv)
    bindir = Path(sys.executable).parent
    if argv[0] in ("tosd-track", "python"):
        argv[0] = str(bindir / argv[0])
    elif argv[0].startswith(".venv/bin/"):
        argv[0] = str(bindir / argv[0].removeprefix(".venv/bin/"))
    return argv


def _checkout_copy(tmp_path: Path) -> Path:
    """A folder that looks like the repository root (every top-level entry linked, no out/),
    with the shared data as ../shared."""
    root = tmp_path / "repo"
    root.mkdir()
    for entry in REPO.iterdir():
        if entry.name not in ("out", ".git"):
            (root / entry.name).symlink_to(entry)
    (tmp_path / "shared").symlink_to(SHARED.parent)
    return root


@pytest.mark.parametrize(
    "block",
    [pytest.param(b, marks=[pytest.mark.slow] if "slow" in b.options else []) for b in RUN],
    ids=[b.where for b in RUN],
)
def test_command_runs(block: Block, tmp_path: Path) -> None:
    commands = block.commands()
    assert commands, f"{block.where}: an empty bash block"
    if any("../shared" in c for _, c in commands) and not SHARED.is_dir():
        pytest.skip(f"{block.where} reads ../shared: {SHARED} is absent")
    cwd = _checkout_copy(tmp_path)
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    for line, command in commands:
        where = f"{block.name}:{line}"
        argv = _argv(command, block, where)
        try:
            out = subprocess.run(
                argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT_S
            )
        except subprocess.TimeoutExpired:
            pytest.fail(f"{where}: {shlex.join(argv)} ran over {TIMEOUT_S} s")
        assert out.returncode == 0, (
            f"{where}: {shlex.join(argv)} exited {out.returncode}\n{out.stderr[-3000:]}"
        )
        assert "Traceback" not in out.stderr, f"{where}: {out.stderr[-3000:]}"


def test_setup_commands_are_those_ci_runs() -> None:
    marked = [b for b in BLOCKS if "ci" in b.options]
    assert [b.page.name for b in marked] == ["README.md"], "one set-up block, in the README"
    ci = [
        shlex.split(line, comments=True)
        for line in (REPO / ".ci/run").read_text().splitlines()
        if line.strip() and not line.lstrip().startswith("#")
    ]
    readme = [shlex.split(c, comments=True) for _, c in marked[0].commands()]
    assert len(readme) == 2 and all(c in ci for c in readme), (readme, ci)
    assert ci[-2:] == readme, "the README's set-up and test commands are the last .ci/run runs"


def test_blocks_are_known_languages_and_python_compiles() -> None:
    for block in BLOCKS:
        assert block.language in LANGUAGES, f"{block.where}: fence language {block.language!r}"
        if block.language == "python":
            compile(block.text, block.where, "exec")


def _anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = re.sub(r"^```.*?^```", "", page.read_text(encoding="utf-8"), flags=re.M | re.S)
    return {_anchor(m.group(1)) for m in re.finditer(r"^#+ (.+)$", text, re.M)}


def test_links_between_pages_resolve() -> None:
    link = re.compile(r"\]\(([^)\s]+)\)")
    for page in PAGES:
        for target in link.findall(page.read_text(encoding="utf-8")):
            if re.match(r"[a-z]+:", target):
                continue  # a web address
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            assert dest.exists(), f"{page.name}: link to {target}: no such file"
            if anchor and dest.suffix == ".md":
                assert anchor in _anchors(dest), f"{page.name}: link to {target}: no such heading"


def test_readme_is_short_and_links_every_docs_page() -> None:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= README_MAX_LINES
    for page in PAGES[1:]:
        assert f"(docs/{page.name}" in text, f"the README does not link docs/{page.name}"


def test_the_reader_joins_lines_and_applies_markers(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text(
        "Text.\n\n"
        "<!-- docs-test: slow; append --steps 2; append bench: --sequences A B -->\n"
        "```bash\n"
        "# a comment line\n"
        "tosd-track bench otb DATA \\\n"
        "    --trackers cv:KCF   # a trailing comment\n"
        "python scripts/train.py --steps 800\n"
        "```\n\n"
        "```text\n"
        "not a command\n"
        "```\n"
    )
    bash, text = read_blocks(page)
    assert (bash.line, bash.language, text.language) == (4, "bash", "text")
    assert "slow" in bash.options and text.mark == ""
    (l1, c1), (l2, c2) = bash.commands()
    assert (l1, l2) == (6, 8)
    tail = ["--steps", "2", "--sequences", "A", "B"]
    assert _argv(c1, bash, "x")[1:] == ["bench", "otb", "DATA", "--trackers", "cv:KCF", *tail]
    assert _argv(c2, bash, "x")[1:] == ["scripts/train.py", "--steps", "800", "--steps", "2"]
    for shell in ("cd out && ls", "ls | head", "echo $HOME", "ls > x"):
        with pytest.raises(AssertionError, match="needs a shell"):
            _argv(shell, text, "x")
    assert _argv('python -c "import os; print(1)"', text, "x")[1:] == [
        "-c",
        "import os; print(1)",
    ]
    page.write_text("<!-- docs-test: append --x -->\n```text\nls\n```\n")
    with pytest.raises(AssertionError, match="must precede"):
        read_blocks(page)
    page.write_text("<!-- docs-test: fast -->\n```bash\nls\n```\n")
    with pytest.raises(AssertionError, match="unknown marker"):
        _ = read_blocks(page)[0].options

"""The code blocks of README.md and docs/, read and run as a reader would run them.

Why a collector of our own rather than sybil or pytest-examples: the pages hold four kinds of
blocks that must run together, in page order, in one scratch folder: Python (``python``, and
``pycon`` whose printed output is compared), shell sessions (``console``: ``$ command`` lines and
the output they print), files a session then uses (a C program or an arm file, named by a
``<!-- file: NAME -->`` comment before the block) and excerpts of real files (``<!-- excerpt:
PATH -->``: every line must be in that file, so a copied header never goes stale). Sybil would
need a custom parser and evaluator for three of them; this module is those, and nothing else.

Rules (a block breaking one fails the page's test):

- ``python``: executed in the page's namespace, in the page's scratch folder;
- ``pycon``: ``>>>`` examples run by doctest in that namespace (``...`` in output matches
  anything; whitespace is normalised);
- ``console``: each ``$ command`` runs in bash in the scratch folder with the test interpreter's
  ``bin`` first on PATH (``.venv/bin`` there points at it); the lines below it, if any, are its
  expected output (``...`` matches anything, trailing spaces ignored), and its exit status must be
  0 unless the output shown ends with ``[exit N]``;
- ``sh``: the set-up commands (``<!-- setup -->``): each is ``a && b && ...``; its last part runs
  like a console command unless it runs the tests themselves, and ``.ci/run`` must run the test
  command exactly as written; a ``console`` command that runs the tests (``pytest ...``, like
  the fast subset in docs/testing.md) is collected, not run, and must select some tests;
- ``yaml``: an arm file (written to the scratch folder when a ``file:`` comment names it, else
  parsed as it stands, relative to ``examples/``); ``c``: a file (``file:``) or an excerpt;
- ``text``: diagrams and prose, not run.

The scratch folder starts with ``examples`` (a link to the repository's), a copy of
``generated/`` and ``.venv`` linked to the running interpreter's prefix.
"""

from __future__ import annotations

import doctest
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from support.paths import EXAMPLES_DIR, GENERATED, ROOT

DIRECTIVE = re.compile(r"<!--\s*(file|excerpt|setup)\s*:?\s*(\S*)\s*-->")
FENCE = re.compile(r"^(\s*)```(\w*)[^\n]*$")
LANGUAGES = ("python", "pycon", "console", "sh", "yaml", "c", "text")


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  #: of the opening fence, 1-based
    language: str
    text: str
    directive: tuple[str, str] | None  #: (kind, argument) of the comment before the fence

    @property
    def where(self) -> str:
        page = self.page.relative_to(ROOT) if self.page.is_relative_to(ROOT) else self.page
        return f"{page}:{self.line}"


def pages() -> list[Path]:
    docs = sorted((ROOT / "docs").rglob("*.md"))
    return [ROOT / "README.md", *docs]


def blocks(page: Path) -> list[Block]:
    lines = page.read_text().splitlines()
    out = []
    i = 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if match is None:
            i += 1
            continue
        indent, language = match.group(1), match.group(2)
        start = i
        body = []
        i += 1
        while i < len(lines) and lines[i].strip() != "```":
            body.append(lines[i][len(indent) :] if lines[i].startswith(indent) else lines[i])
            i += 1
        before = lines[start - 1].strip() if start > 0 else ""
        found = DIRECTIVE.fullmatch(before)
        directive = (found.group(1), found.group(2)) if found else None
        out.append(Block(page, start + 1, language, "\n".join(body) + "\n", directive))
        i += 1
    return out


def scratch(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "examples").symlink_to(EXAMPLES_DIR)
    shutil.copytree(GENERATED, folder / "generated")
    (folder / ".venv").symlink_to(Path(sys.prefix))
    return folder


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONHASHSEED"] = "0"
    env.pop("PYTHONPATH", None)
    return env


def _matches(expected: str, actual: str) -> bool:
    want = [line.rstrip() for line in expected.strip("\n").splitlines()]
    got = "\n".join(line.rstrip() for line in actual.strip("\n").splitlines())
    pattern = "\n".join(".*?".join(re.escape(part) for part in line.split("...")) for line in want)
    return re.fullmatch(pattern, got, flags=re.DOTALL) is not None


def _bash(command: str, folder: Path) -> tuple[subprocess.CompletedProcess[str], str]:
    """Run ``command`` in bash in ``folder`` with the test interpreter first on PATH; the
    finished process and its stdout and stderr together."""
    done = subprocess.run(
        ["bash", "-c", command],
        cwd=folder,
        env=_environment(),
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    return done, done.stdout + done.stderr


def run_command(command: str, expected: str | None, folder: Path, where: str) -> None:
    status = 0
    if expected is not None:
        last = re.search(r"\[exit (\d+)\]\s*$", expected)
        if last:
            status = int(last.group(1))
            expected = expected[: last.start()]
    done, output = _bash(command, folder)
    if done.returncode != status:
        raise AssertionError(
            f"{where}: `{command}` exited {done.returncode}, expected {status}:\n{output}"
        )
    if expected is not None and expected.strip() and not _matches(expected, output):
        raise AssertionError(
            f"{where}: `{command}` printed\n{output}\nexpected (... matches anything)\n{expected}"
        )


def check_test_command(command: str, where: str) -> None:
    """A console command that runs (part of) this suite is not run from inside it: it is
    collected instead, in the repository, which checks its options and marker expression and
    that it selects some tests."""
    done, output = _bash(f"{command} --collect-only -q -p no:cacheprovider", ROOT)
    if done.returncode != 0 or not re.search(r"\b[1-9]\d*(/\d+)? tests? collected", output):
        raise AssertionError(f"{where}: `{command}` selects no tests:\n{output[-2000:]}")


def console(block: Block, folder: Path) -> None:
    command: str | None = None
    expected: list[str] = []
    for line in [*block.text.splitlines(), "$ "]:
        if line.startswith("$ "):
            if command is not None and TEST_COMMAND_MARK in command.split()[0]:
                if expected:
                    raise AssertionError(f"{block.where}: a test command shows no output")
                check_test_command(command, block.where)
            elif command is not None:
                run_command(command, "\n".join(expected) if expected else None, folder, block.where)
            command, expected = line[2:].strip() or None, []
        else:
            if command is None:
                raise AssertionError(f"{block.where}: output before any `$ command`")
            expected.append(line)


TEST_COMMAND_MARK = "pytest"


def setup(block: Block, folder: Path) -> list[str]:
    """Run the set-up block's final steps; returns its commands."""
    commands = [line.strip() for line in block.text.splitlines() if line.strip()]
    for command in commands:
        parts = [p.strip() for p in command.split("&&")]
        if not parts[0].startswith("python3 -m venv .venv"):
            raise AssertionError(f"{block.where}: a set-up command starts with the venv: {command}")
        if TEST_COMMAND_MARK not in parts[-1]:
            run_command(parts[-1], None, folder, block.where)
    return commands


def yaml_block(block: Block, folder: Path) -> None:
    from fpik_codegen.spec.loader import parse_arm_text  # noqa: PLC0415

    parse_arm_text(block.text, EXAMPLES_DIR)


def excerpt(block: Block) -> None:
    assert block.directive is not None
    path = ROOT / block.directive[1]
    text = " ".join(path.read_text().split())
    for line in block.text.splitlines():
        if line.strip() and " ".join(line.split()) not in text:
            raise AssertionError(f"{block.where}: not in {block.directive[1]}: {line.strip()!r}")


def pycon(block: Block, namespace: dict[str, object]) -> None:
    parser = doctest.DocTestParser()
    test = parser.get_doctest(block.text, namespace, block.where, str(block.page), block.line)
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    failures: list[str] = []

    class Collect(doctest.DocTestRunner):
        def report_failure(self, out, test, example, got):  # type: ignore[no-untyped-def]
            failures.append(f">>> {example.source.strip()}\nexpected:\n{example.want}got:\n{got}")

        def report_unexpected_exception(self, out, test, example, exc_info):  # type: ignore[no-untyped-def]
            failures.append(f">>> {example.source.strip()}\nraised {exc_info[1]!r}")

    runner = Collect(optionflags=flags, verbose=False)
    runner.run(test, clear_globs=False)
    namespace.update(test.globs)  # doctest ran on a copy: later blocks see its names
    if failures:
        raise AssertionError(f"{block.where}:\n" + "\n".join(failures))


def run_page(page: Path, folder: Path) -> list[Block]:
    """Run every block of ``page`` in order in ``folder``; returns the blocks."""
    found = blocks(page)
    namespace: dict[str, object] = {"__name__": "__snippet__"}
    previous = Path.cwd()
    os.chdir(folder)
    try:
        for block in found:
            kind = block.directive[0] if block.directive else None
            if block.language not in LANGUAGES:
                raise AssertionError(f"{block.where}: unknown block language {block.language!r}")
            if kind == "excerpt":
                excerpt(block)
            elif kind == "file":
                (folder / block.directive[1]).write_text(block.text)  # type: ignore[index]
            elif block.language == "python":
                code = compile(block.text, block.where, "exec")
                exec(code, namespace)  # noqa: S102 - the documentation's own code
            elif block.language == "pycon":
                pycon(block, namespace)
            elif block.language == "console":
                console(block, folder)
            elif block.language == "sh":
                if kind != "setup":
                    raise AssertionError(f"{block.where}: an sh block is a set-up block")
                setup(block, folder)
            elif block.language == "yaml":
                yaml_block(block, folder)
            elif block.language == "c":
                raise AssertionError(f"{block.where}: a C block is a file: or an excerpt:")
    finally:
        os.chdir(previous)
    return found

"""Every code block of README.md and docs/ runs as written (tests/support/snippets.py says how
each kind of block is run), and the pages keep the promises made about them."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from support.paths import ROOT
from support.snippets import blocks, pages, run_page, scratch

README = ROOT / "README.md"


pytestmark = [pytest.mark.compiler, pytest.mark.slow]


@pytest.mark.parametrize("page", pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_code_block_of_the_page_runs_as_written(page: Path, tmp_path: Path) -> None:
    run_page(page, scratch(tmp_path))


def test_the_readme_fits_on_a_screen_and_links_into_the_docs() -> None:
    text = README.read_text()
    assert len(text.splitlines()) <= 250
    for link in re.findall(r"\]\((docs/[^)#]+)", text):
        assert (ROOT / link).is_file(), link


def test_ci_runs_exactly_the_readmes_test_command() -> None:
    setups = [b for b in blocks(README) if b.directive == ("setup", "")]
    commands = [line.strip() for b in setups for line in b.text.splitlines() if line.strip()]
    assert len(commands) == 2
    test_command = next(c for c in commands if "pytest" in c)
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert test_command in ci
    main_job = next(c for c in commands if "pytest" not in c)
    assert main_job.endswith("fpik-gen examples/paper_arm.yaml")


#: words that speak of the software's history or of places outside the repository
BANNED = ("PAPER-NOTES", "../shared", "this round", "last round", "the issue's")


@pytest.mark.parametrize("page", pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_the_page_speaks_of_the_software_not_of_its_history(page: Path) -> None:
    text = page.read_text()
    for word in BANNED:
        assert word not in text, word


@pytest.mark.parametrize(
    ("page", "problem"),
    [
        ("```pycon\n>>> 1 + 1\n3\n```\n", "expected:\n3"),
        ("```console\n$ echo hello\ngoodbye\n```\n", "printed\nhello"),
        ("```console\n$ false\n```\n", "exited 1, expected 0"),
        ("<!-- excerpt: LICENSE -->\n```c\nint not_in_the_licence;\n```\n", "not in LICENSE"),
        ("```python\nraise RuntimeError('boom')\n```\n", "boom"),
        ("```yaml\nname: arm\n```\n", "convention"),
        ("```rust\nfn main() {}\n```\n", "unknown block language 'rust'"),
    ],
)
def test_the_runner_fails_a_block_that_does_not_do_what_the_page_says(
    page: str, problem: str, tmp_path: Path
) -> None:
    path = tmp_path / "page.md"
    path.write_text(page)
    with pytest.raises(Exception, match=re.escape(problem)):
        run_page(path, scratch(tmp_path / "scratch"))


def test_the_runner_passes_output_with_ellipses_and_a_shown_exit_status(tmp_path: Path) -> None:
    path = tmp_path / "page.md"
    path.write_text(
        "<!-- file: a.txt -->\n```text\nhello world\n```\n"
        "```console\n$ echo one two three\none ... three\n$ exit 3\n[exit 3]\n```\n"
        "```python\nx = 41\n```\n```pycon\n>>> x + 1\n42\n```\n"
    )
    folder = scratch(tmp_path / "scratch")
    run_page(path, folder)
    assert (folder / "a.txt").read_text() == "hello world\n"

"""Every code block of README.md and docs/ runs as written (tests/support/snippets.py says how
each kind of block is run), and the pages keep the promises made about them."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from support.paths import ROOT
from support.snippets import blocks, pages, run_page, scratch

README = ROOT / "README.md"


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

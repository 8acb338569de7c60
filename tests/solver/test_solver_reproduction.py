"""examples/paper_reproduction.py runs end to end on a short scan; fails clearly with no arm."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "examples" / "paper_reproduction.py"
ARM_DIR = ROOT / "generated" / "paper_arm"


pytestmark = [pytest.mark.slow]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=False,
    )


def test_reproduction_writes_the_figures_and_the_table(tmp_path: Path) -> None:
    if not ARM_DIR.is_dir():
        pytest.skip(f"{ARM_DIR} not generated yet")
    done = run("--out", str(tmp_path), "--rate", "200", "--duration", "0.5", "--iterations", "2")
    assert done.returncode == 0, done.stderr
    for label in ("plain", "transposed", "extended", "pseudoinverse", "dls"):
        assert f"\n{label} " in done.stdout
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(names) == 15
    assert "fig6_eigenvalues_extended.png" in names and "fig2_path_transposed.png" in names
    assert "fig_joints_transposed.png" in names and "fig_singular_values_extended.png" in names


def test_reproduction_without_the_arm_folder_says_how_to_make_it(tmp_path: Path) -> None:
    done = run("--out", str(tmp_path), "--arm-dir", str(tmp_path / "missing"))
    assert done.returncode != 0
    assert "no manifest.json" in done.stderr and "fpik-gen examples/paper_arm.yaml" in done.stderr

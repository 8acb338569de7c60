"""Bad arm files: one short line on stderr naming file, field path and problem; exit status 2;
no traceback; an existing output folder stays byte-for-byte as it was; nothing runs code."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from support.bad_arm_files import BASE, CASES
from support.generated_outputs import generate_good
from support.paths import EXAMPLES_DIR

from fpik_codegen.codegen.cli import main

GOOD = (EXAMPLES_DIR / "paper_arm.yaml").read_text()


@pytest.fixture(scope="module")
def good_output(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return generate_good(tmp_path_factory, "good.yaml", GOOD)


@pytest.mark.parametrize(("text", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_arm_file_exits_2_with_one_line_and_leaves_output_alone(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    good_output: Path,
    text: str,
    expected: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    arm = tmp_path / "arm.yaml"
    arm.write_text(text)
    (tmp_path / "good.yaml").write_text(GOOD)
    out = tmp_path / "out"
    shutil.copytree(good_output, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    capsys.readouterr()

    assert main([str(arm), "-o", str(out)]) == 2

    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"{arm}: "), lines[0]
    assert expected in lines[0], lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert not (tmp_path / "pwned.txt").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.yaml", "good.yaml", "out"]


def test_missing_file_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(tmp_path / "nope.yaml")]) == 2
    assert capsys.readouterr().err.strip() == f"{tmp_path / 'nope.yaml'}: file not found"


def test_directory_instead_of_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_binary_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    arm = tmp_path / "arm.yaml"
    arm.write_bytes(b"\xff\xfe\x00garbage")
    assert main([str(arm)]) == 2
    assert "not a UTF-8 text file" in capsys.readouterr().err


def test_unknown_flag_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--frobnicate", "arm.yaml"])
    assert exc.value.code == 2


def test_refuses_to_replace_a_folder_it_did_not_write(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "precious"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main([str(EXAMPLES_DIR / "paper_arm.yaml"), "-o", str(out)]) == 2
    assert "was not written by fpik-gen" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_installed_command_prints_no_traceback(tmp_path: Path) -> None:
    arm = tmp_path / "arm.yaml"
    arm.write_text(BASE.replace("a: L2, alpha: 0}", "a: L2, alhpa: 0}"))
    result = subprocess.run(
        [sys.executable, "-m", "fpik_codegen", str(arm), "-o", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2
    assert result.stderr == f"{arm}: joints[1].alhpa: unknown key (did you mean 'alpha'?)\n"
    assert not (tmp_path / "out").exists()

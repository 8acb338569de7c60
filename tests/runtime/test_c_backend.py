"""``load(OUT, backend="c")``: the generated C, compiled into a cached shared library and called
through ctypes, behind the same Kinematics object as the NumPy backend; and the C API's shape.

Tolerances: double C equals NumPy to 1e-12 absolute (all outputs are O(1) m or rad, so this is
~1e-12 relative too: only the operation order differs). Float C equals NumPy at the float-rounded
q to a relative 1e-5 in the infinity norm per output array and configuration,
||c - ref||_inf <= 1e-5 ||ref||_inf (float32 has eps 6e-8; a few dozen operations stay far below).
"""

from __future__ import annotations

import json
import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any, cast

import numpy as np
import pytest
from support.c_harness import have, output_sizes
from support.generated_outputs import (
    as_tuple,
    call,
    float_output,
    numpy_kinematics,
    output_folder,
    sample_configs,
)
from support.paths import BACKEND_EXAMPLE_NAMES, GENERATED

import fpik_codegen
from fpik_codegen.codegen.emitters.c_kinematics import operation_count
from fpik_codegen.codegen.pipeline import arm_context
from fpik_codegen.runtime import cbuild as cbuild
from fpik_codegen.runtime.c_backend import CBackend
from fpik_codegen.spec.loader import load_arm

pytestmark = [
    pytest.mark.compiler,
    pytest.mark.slow,
    pytest.mark.skipif(
        not (have("cc") or have("gcc") or have("clang")), reason="no C compiler installed"
    ),
]


@pytest.fixture(scope="module", autouse=True)
def cache_dir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Build into a private cache, never the user's."""
    path = tmp_path_factory.mktemp("fpik-cache")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("FPIK_CACHE_DIR", str(path))
        yield path


@pytest.fixture(scope="module", params=[*BACKEND_EXAMPLE_NAMES, "edge_arm"])
def arm(request: pytest.FixtureRequest, cache_dir: Path) -> tuple[str, fpik_codegen.Kinematics]:
    return request.param, fpik_codegen.load(output_folder(request.param), backend="c")


def _manifest(folder: Path) -> dict[str, Any]:
    return cast(dict[str, Any], json.loads((folder / "manifest.json").read_text()))


def test_every_function_equals_numpy_to_1e_12(arm: tuple[str, fpik_codegen.Kinematics]) -> None:
    name, kin = arm
    manifest = _manifest(output_folder(name))
    q = sample_configs(manifest, 40, seed=11).reshape(4, 10, -1)
    for function in manifest["functions"]:
        got = as_tuple(call(kin, function, q))
        expected = as_tuple(call(numpy_kinematics(name), function, q))
        for g, e in zip(got, expected, strict=True):
            assert g.shape == e.shape and g.dtype == np.float64
            np.testing.assert_allclose(g, e, rtol=0, atol=1e-12, err_msg=function)


def test_parameters_override_the_defaults(arm: tuple[str, fpik_codegen.Kinematics]) -> None:
    name, kin = arm
    if not kin.parameters:
        pytest.skip(f"{name} has no parameters")
    params = {p: 1.25 * v + 0.1 for p, v in kin.parameters.items()}
    q = sample_configs(_manifest(output_folder(name)), 7, seed=2)
    for got, expected in zip(
        kin.position_jacobian(q, params=params),
        numpy_kinematics(name).position_jacobian(q, params=params),
        strict=True,
    ):
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    assert not np.allclose(kin.position(q, params=params), kin.position(q))


def test_batch_shapes_follow_q(arm: tuple[str, fpik_codegen.Kinematics]) -> None:
    _, kin = arm
    n = kin.n_joints
    assert kin.position(np.zeros(n)).shape == (3,)
    assert kin.jacobian(np.zeros((2, 3, n))).shape == (2, 3, 3, n)
    assert kin.pose(np.zeros((0, n))).shape == (0, 4, 4)
    assert kin.geometric_jacobian(np.zeros((5, n))).shape == (5, 6, n)
    q = np.asfortranarray(np.linspace(-1, 1, 6 * n).reshape(6, n))[::2]  # not contiguous
    np.testing.assert_array_equal(kin.position(q), kin.position(np.ascontiguousarray(q)))


@pytest.mark.parametrize("name", BACKEND_EXAMPLE_NAMES)
def test_float_build_equals_numpy_to_relative_1e_5(name: str) -> None:
    folder = float_output(name)
    manifest = _manifest(folder)
    assert manifest["precision"] == "float"
    kin = fpik_codegen.load(folder, backend="c")
    q = sample_configs(manifest, 50, seed=4).astype(np.float32).astype(np.float64)
    for function in manifest["functions"]:
        got = as_tuple(call(kin, function, q))
        expected = as_tuple(call(numpy_kinematics(name), function, q))
        for g, e in zip(got, expected, strict=True):
            assert g.dtype == np.float64
            g, e = g.reshape(len(q), -1), e.reshape(len(q), -1)
            scale = np.max(np.abs(e), axis=1)
            assert np.all(np.max(np.abs(g - e), axis=1) <= 1e-5 * scale), function


def _library_path(kin: fpik_codegen.Kinematics) -> Path:
    backend = kin.implementation
    assert isinstance(backend, CBackend)
    return backend.library_path


def test_library_is_cached_by_content(tmp_path: Path, cache_dir: Path) -> None:
    out = tmp_path / "arm"
    shutil.copytree(GENERATED / "paper_arm", out)
    first = _library_path(fpik_codegen.load(out, backend="c"))
    stamp = first.stat().st_mtime_ns
    again = _library_path(fpik_codegen.load(out, backend="c"))
    assert again == first and first.stat().st_mtime_ns == stamp  # reused, not rebuilt
    assert first.is_relative_to(cache_dir)
    source = out / "paper_arm_kinematics.c"
    source.write_text(source.read_text().replace("pos[2] = L1 - x", "pos[2] = 1.0 + L1 - x"))
    with pytest.raises(fpik_codegen.GeneratedOutputError, match="differ from the sha256"):
        fpik_codegen.load(out, backend="c")  # an edited folder is refused, not compiled


def test_cache_key_is_the_source_content(tmp_path: Path, cache_dir: Path) -> None:
    a = cbuild.build_shared_library("k", {"k.c": b"int f(void) { return 1; }\n"}, ["k.c"])
    b = cbuild.build_shared_library("k", {"k.c": b"int f(void) { return 2; }\n"}, ["k.c"])
    again = cbuild.build_shared_library("k", {"k.c": b"int f(void) { return 1; }\n"}, ["k.c"])
    assert a != b and again == a


def test_cache_location_follows_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FPIK_CACHE_DIR", "/x/fpik")
    assert cbuild.cache_dir() == Path("/x/fpik")
    monkeypatch.delenv("FPIK_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", "/x/cache")
    assert cbuild.cache_dir() == Path("/x/cache/fpik-codegen")
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cbuild.cache_dir() == Path.home() / ".cache" / "fpik-codegen"


def test_missing_compiler_is_a_clear_error(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("FPIK_CACHE_DIR", str(tmp_path))  # empty cache: must compile
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(cbuild.CompilerNotFoundError, match="no C compiler found") as info:
        fpik_codegen.load(GENERATED / "paper_arm", backend="c")
    assert isinstance(info.value, RuntimeError)
    monkeypatch.setenv("CC", "no-such-cc")
    with pytest.raises(cbuild.CompilerNotFoundError, match="no-such-cc"):
        fpik_codegen.load(GENERATED / "paper_arm", backend="c")


def test_compile_errors_carry_the_compiler_output(tmp_path: Path) -> None:
    with pytest.raises(cbuild.CompileError, match="broken.c"):
        cbuild.build_shared_library(
            "broken", {"broken.c": b"int f(void) { return }\n"}, ["broken.c"]
        )


def test_missing_source_is_a_clear_error(tmp_path: Path) -> None:
    out = tmp_path / "arm"
    shutil.copytree(GENERATED / "panda", out)
    (out / "panda_kinematics.c").unlink()
    with pytest.raises(fpik_codegen.GeneratedOutputError, match="panda_kinematics.c: missing"):
        fpik_codegen.load(out, backend="c")


# -- the C API as written ------------------------------------------------------------------------


def _header(name: str) -> str:
    return (GENERATED / name / f"{name}_kinematics.h").read_text()


def _source(name: str) -> str:
    return (GENERATED / name / f"{name}_kinematics.c").read_text()


@pytest.mark.parametrize("name", BACKEND_EXAMPLE_NAMES)
def test_includes_only_math_and_stddef(name: str) -> None:
    includes = re.findall(r"#include\s+(\S+)", _header(name) + _source(name))
    assert sorted(includes) == sorted(["<stddef.h>", f'"{name}_kinematics.h"', "<math.h>"])
    code = re.sub(r"/\*.*?\*/", "", _source(name), flags=re.S)
    for word in ("malloc", "free", "printf", "static"):
        assert not re.search(rf"\b{word}\b", code), word


def _one_line(text: str) -> str:
    """C text with each line break and the indentation after it read as one space, so that a
    prototype wrapped at 100 columns compares as written on one line."""
    return re.sub(r"\n\s*", " ", text)


def test_paper_arm_api() -> None:
    header = _header("paper_arm")
    assert "typedef double paper_arm_real;" in header
    assert "#define PAPER_ARM_N_JOINTS 3" in header
    assert re.search(
        r"typedef struct \{\s*paper_arm_real L1;[^\n]*\s*paper_arm_real L2;[^\n]*\s*"
        r"paper_arm_real L3;[^\n]*\s*\} paper_arm_params;",
        header,
    )
    assert "#define PAPER_ARM_PARAMS_DEFAULT {1.5, 0.8, 0.5}" in header
    assert "extern const paper_arm_params paper_arm_params_default;" in header
    real, params = "const paper_arm_real", "const paper_arm_params *p"
    flat = _one_line(header)
    for point in ("tool", "elbow"):
        for prototype in (
            f"void paper_arm_position_{point}({real} q[3], {params}, paper_arm_real pos[3]);",
            f"void paper_arm_jacobian_{point}({real} q[3], {params}, paper_arm_real jac[9]);",
            f"void paper_arm_position_jacobian_{point}({real} q[3], {params}, "
            "paper_arm_real pos[3], paper_arm_real jac[9]);",
            f"void paper_arm_position_jacobian_{point}_batch(size_t count, {real} *q, {params}, "
            "paper_arm_real *pos, paper_arm_real *jac);",
        ):
            assert prototype in flat
    assert f"void paper_arm_pose({real} q[3], {params}, paper_arm_real T[16]);" in flat
    assert f"void paper_arm_geometric_jacobian({real} q[3], {params}, paper_arm_real J[18]);" in (
        flat
    )
    assert '#ifdef __cplusplus\nextern "C" {' in header
    assert header.count("#ifndef PAPER_ARM_KINEMATICS_H") == 1


def test_arm_without_parameters_has_no_struct_and_no_p() -> None:
    header = _header("panda")
    assert "panda_params" not in header and "PANDA_PARAMS_DEFAULT" not in header
    assert "void panda_pose(const panda_real q[7], panda_real T[16]);" in _one_line(header)


def test_float_header_uses_float_and_f_literals() -> None:
    folder = float_output("paper_arm")
    header = (folder / "paper_arm_kinematics.h").read_text()
    source = (folder / "paper_arm_kinematics.c").read_text()
    assert "typedef float paper_arm_real;" in header
    assert "#define PAPER_ARM_PARAMS_DEFAULT {1.5f, 0.8f, 0.5f}" in header
    assert "sinf(q1)" in source and not re.search(r"\b(sin|cos)\(", source)
    code = re.sub(r"/\*.*?\*/", "", source, flags=re.S)
    literals = re.findall(r"(?<![\w.])\d+\.\d*(?:e[-+]?\d+)?f?", code)
    assert literals and all(lit.endswith("f") for lit in literals), literals


@pytest.mark.parametrize("name", BACKEND_EXAMPLE_NAMES)
def test_every_function_documents_its_operation_count(name: str) -> None:
    context = arm_context(load_arm(GENERATED.parent / "examples" / f"{name}.yaml"))
    header, source = _header(name), _source(name)
    for f in context.functions:
        cost = str(operation_count(f))
        assert re.search(rf"Cost: {re.escape(cost)} ", header), f.name
        assert f"/* {cost} */\nvoid {name}_{f.name}(" in source
    sizes = output_sizes(_manifest(GENERATED / name))
    assert [f.name for f in context.functions] == list(sizes)


def test_paper_arm_operation_counts() -> None:
    """The figures quoted in the README; a change here is a change in generated speed."""
    context = arm_context(load_arm(GENERATED.parent / "examples" / "paper_arm.yaml"))
    counts = {f.name: str(operation_count(f)) for f in context.functions}
    assert counts["position_tool"] == "6 mul, 4 add, 6 trig"
    assert counts["position_jacobian_tool"] == "10 mul, 4 add, 4 neg, 6 trig"


def test_large_batches_split_across_threads_give_the_same_numbers(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A batch of 3 x 32768 + 5 configurations runs as several C calls on threads; every chunk's
    offsets must be right, so the result equals the NumPy module everywhere."""
    from fpik_codegen.runtime import c_backend as c_kinematics

    monkeypatch.setenv("FPIK_THREADS", "3")
    count = 3 * c_kinematics.PARALLEL_MIN + 5
    assert len(c_kinematics.batch_chunks(count)) == 3
    q = np.random.default_rng(7).uniform(-np.pi, np.pi, size=(count, 3))
    c = fpik_codegen.load(GENERATED / "paper_arm", backend="c")
    reference = fpik_codegen.load(GENERATED / "paper_arm")
    pos, jac = c.position_jacobian(q, "elbow")
    ref_pos, ref_jac = reference.position_jacobian(q, "elbow")
    np.testing.assert_allclose(pos, ref_pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(jac, ref_jac, rtol=0, atol=1e-12)
    np.testing.assert_allclose(c.pose(q), reference.pose(q), rtol=0, atol=1e-12)

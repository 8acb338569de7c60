"""The CasADi backend: ``<name>.casadi`` behind ``load(OUT, backend="casadi")``, CasADi's own C,
and two independent derivations of every Jacobian.

The sympy Jacobians (built in local frames, see fpik_codegen.model) are checked against CasADi's
algorithmic differentiation of the translated *positions*: ``casadi.jacobian(pos(q), q)``; the
geometric Jacobian's angular rows against ``vee(dR/dq_i R^T)`` of the translated pose. Tolerance
1e-12 absolute everywhere (outputs are O(1) m or rad; only the operation order differs).
"""

from __future__ import annotations

import ctypes
import json
from pathlib import Path
from typing import Any, cast

import casadi
import numpy as np
import pytest
from support.c_harness import have
from support.generated_outputs import (
    arm_file,
    as_tuple,
    call,
    numpy_kinematics,
    output_folder,
    sample_configs,
)
from support.paths import BACKEND_EXAMPLE_NAMES, GENERATED

import fpik_codegen
from fpik_codegen.codegen.emitters.casadi_functions import function_outputs, symbolic_inputs
from fpik_codegen.codegen.pipeline import arm_context
from fpik_codegen.runtime import casadi_backend as casadi_kinematics
from fpik_codegen.runtime import cbuild as cbuild
from fpik_codegen.spec.loader import load_arm

ARMS = [*BACKEND_EXAMPLE_NAMES, "edge_arm"]


def _manifest(name: str) -> dict[str, Any]:
    return cast(dict[str, Any], json.loads((output_folder(name) / "manifest.json").read_text()))


@pytest.fixture(scope="module", params=ARMS)
def arm(request: pytest.FixtureRequest) -> tuple[str, fpik_codegen.Kinematics]:
    return request.param, fpik_codegen.load(output_folder(request.param), backend="casadi")


def test_every_function_equals_numpy_to_1e_12(arm: tuple[str, fpik_codegen.Kinematics]) -> None:
    name, kin = arm
    manifest = _manifest(name)
    q = sample_configs(manifest, 30, seed=21).reshape(3, 10, -1)
    for function in manifest["functions"]:
        got = as_tuple(call(kin, function, q))
        expected = as_tuple(call(numpy_kinematics(name), function, q))
        for g, e in zip(got, expected, strict=True):
            assert g.shape == e.shape, function
            np.testing.assert_allclose(g, e, rtol=0, atol=1e-12, err_msg=function)
    single = kin.position_jacobian(q[0, 0])
    assert single[0].shape == (3,) and single[1].shape == (3, kin.n_joints)
    assert kin.pose(np.zeros((0, kin.n_joints))).shape == (0, 4, 4)


def test_parameters_are_the_second_input_in_file_order(
    arm: tuple[str, fpik_codegen.Kinematics],
) -> None:
    name, kin = arm
    functions = casadi.FileDeserializer(str(output_folder(name) / f"{name}.casadi")).unpack()
    assert [f.name() for f in functions] == _manifest(name)["functions"]
    for f in functions:
        assert f.name_in() == ["q", "p"]
        assert (f.size1_in(0), f.size1_in(1)) == (kin.n_joints, len(kin.parameters))
    if not kin.parameters:
        return
    params = {p: 0.9 * v - 0.05 for p, v in kin.parameters.items()}
    q = sample_configs(_manifest(name), 5, seed=1)
    np.testing.assert_allclose(
        kin.jacobian(q, params=params),
        numpy_kinematics(name).jacobian(q, params=params),
        rtol=0,
        atol=1e-12,
    )
    direct = functions[0](q[0], list(params.values()))  # position_<first point>
    np.testing.assert_allclose(
        np.asarray(direct).ravel(), kin.position(q[0], kin.points[0], params), atol=1e-12
    )


@pytest.mark.slow
@pytest.mark.parametrize("name", ARMS)
def test_sympy_jacobians_equal_casadi_algorithmic_differentiation(name: str) -> None:
    context = arm_context(load_arm(arm_file(name)))
    q, p, binding = symbolic_inputs(context)
    by_name = {f.name: f for f in context.functions}
    configs = sample_configs(_manifest(name), 10, seed=8)
    defaults = [par.default for par in context.spec.parameters]
    kin = numpy_kinematics(name)
    for point in kin.points:
        (pos,) = function_outputs(by_name[f"position_{point}"], binding)
        ad = casadi.Function("ad", [q, p], [casadi.jacobian(pos, q)])
        for config in configs:
            expected = np.asarray(ad(config, defaults))
            np.testing.assert_allclose(kin.jacobian(config, point), expected, atol=1e-12)
    (pose,) = function_outputs(by_name["pose"], binding)
    rotation, origin = pose[:3, :3], pose[:3, 3]
    linear = casadi.Function("linear", [q, p], [casadi.jacobian(origin, q)])
    columns = []
    for i in range(context.n):
        skew = casadi.jacobian(casadi.vec(rotation), q[i]).reshape((3, 3)) @ rotation.T
        columns.append(casadi.vertcat(skew[2, 1], skew[0, 2], skew[1, 0]))
    angular = casadi.Function("angular", [q, p], [casadi.horzcat(*columns)])
    for config in configs:
        geometric = kin.geometric_jacobian(config)
        np.testing.assert_allclose(geometric[:3], np.asarray(linear(config, defaults)), atol=1e-12)
        np.testing.assert_allclose(geometric[3:], np.asarray(angular(config, defaults)), atol=1e-12)


@pytest.mark.compiler
@pytest.mark.skipif(not (have("cc") or have("gcc") or have("clang")), reason="no C compiler")
def test_casadi_generated_c_computes_the_same(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """paper_arm_casadi.c, compiled and called through CasADi's C API (arg/res pointer arrays)."""
    monkeypatch.setenv("FPIK_CACHE_DIR", str(tmp_path))
    folder = GENERATED / "paper_arm"
    sources = {f: (folder / f).read_bytes() for f in ("paper_arm_casadi.c", "paper_arm_casadi.h")}
    library = ctypes.CDLL(
        str(cbuild.build_shared_library("paper_arm_casadi", sources, ["paper_arm_casadi.c"]))
    )
    function = library.paper_arm_casadi_position_jacobian_tool
    double_p = ctypes.POINTER(ctypes.c_double)
    function.argtypes = [ctypes.POINTER(double_p), ctypes.POINTER(double_p)] + [ctypes.c_void_p] * 2
    function.argtypes.append(ctypes.c_int)
    kin = numpy_kinematics("paper_arm")
    params = (ctypes.c_double * 3)(*kin.parameters.values())
    for config in sample_configs(_manifest("paper_arm"), 10, seed=9):
        q = (ctypes.c_double * 3)(*config)
        pos, jac = (ctypes.c_double * 3)(), (ctypes.c_double * 9)()
        args = (double_p * 2)(ctypes.cast(q, double_p), ctypes.cast(params, double_p))
        res = (double_p * 2)(ctypes.cast(pos, double_p), ctypes.cast(jac, double_p))
        assert function(args, res, None, None, 0) == 0
        expected_pos, expected_jac = kin.position_jacobian(config)
        np.testing.assert_allclose(list(pos), expected_pos, rtol=0, atol=1e-12)
        column_major = np.array(list(jac)).reshape(3, 3).T
        np.testing.assert_allclose(column_major, expected_jac, rtol=0, atol=1e-12)


def test_casadi_c_symbols_are_prefixed() -> None:
    header = (GENERATED / "paper_arm" / "paper_arm_casadi.h").read_text()
    assert "int paper_arm_casadi_position_jacobian_tool(const casadi_real** arg" in header
    assert "Generated by fpik-codegen" in header.splitlines()[0]


def test_missing_casadi_file_is_a_clear_error(tmp_path: Path) -> None:
    out = tmp_path / "arm"
    out.mkdir()
    (out / "manifest.json").write_bytes((GENERATED / "paper_arm" / "manifest.json").read_bytes())
    with pytest.raises(fpik_codegen.GeneratedOutputError, match=r"paper_arm\.casadi: missing"):
        fpik_codegen.load(out, backend="casadi")


def test_batches_are_evaluated_in_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(casadi_kinematics, "CHUNK", 7)
    kin = fpik_codegen.load(GENERATED / "ur5", backend="casadi")
    q = sample_configs(_manifest("ur5"), 23, seed=3).reshape(23, 1, -1)  # 3 full chunks + 2
    np.testing.assert_allclose(
        kin.jacobian(q), numpy_kinematics("ur5").jacobian(q), rtol=0, atol=1e-12
    )

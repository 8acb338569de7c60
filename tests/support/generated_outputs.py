"""Shared by the C and CasADi tests: float builds of the example arms (generated once per test
session into the session's temporary folder, see conftest.py), random configurations and the NumPy
reference values."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

import fpik_codegen
from fpik_codegen.codegen.cli import main as fpik_gen
from support.c_harness import output_sizes
from support.paths import EXAMPLES_DIR, GENERATED

FloatArray = NDArray[np.float64]
#: what a Kinematics method returns: one array, or a tuple of them (position_jacobian)
Result = FloatArray | tuple[FloatArray, ...]

_SCRATCH: list[Path] = []


def use_scratch(folder: Path) -> None:
    """Set the session's scratch folder (conftest passes one from ``tmp_path_factory``, which
    pytest cleans up like every other temporary folder)."""
    _SCRATCH[:] = [folder]


def _scratch() -> Path:
    if not _SCRATCH:
        raise RuntimeError("support.generated_outputs used outside pytest (no scratch folder)")
    return _SCRATCH[0]


@cache
def float_output(name: str) -> Path:
    """The example arm generated with --precision float (once per session)."""
    out = _scratch() / f"{name}-float"
    status = fpik_gen(
        [str(EXAMPLES_DIR / f"{name}.yaml"), "-o", str(out), "-q", "--precision", "float"]
    )
    assert status == 0
    return out


@cache
def numpy_kinematics(name: str, folder: Path | None = None) -> fpik_codegen.Kinematics:
    """The NumPy backend of ``folder`` (default: the checked-in generated/<name>)."""
    return fpik_codegen.load(folder or output_folder(name), backend="numpy")


EDGE_ARM = """
# Exercises what the example arms do not: modified DH with a prismatic joint whose offset and
# link length are parameter expressions, sqrt, a rotated base, a tool rotation, a point on the
# base frame (no joint moves it) and a parameter no function reads.
name: edge_arm
convention: modified
parameters: {h: 0.4, kk: 2.0, unused: 3.0}
base: {xyz: [0.1, -0.2, h], rpy: [0.1, 0.2, 0.3]}
joints:
  - {name: a1, type: revolute, d: sqrt(kk)/4, a: 0.1, alpha: pi/3, offset: 0.25}
  - {name: s2, type: prismatic, theta: pi/7, a: h**2, alpha: -pi/2, offset: h/kk}
  - {name: a3, type: revolute, d: 0, a: 0.3, alpha: 0}
tool: {xyz: [0.01, 0.02, 0.03], rpy: [0, pi/2, 0]}
points:
  tool: {frame: tool}
  base_pt: {frame: 0, offset: [0.1, 0.2, 0.3]}
  mid: {frame: 1, offset: [0, 0, kk]}
"""


def arm_file(name: str) -> Path:
    """The arm file of an example, or of EDGE_ARM (written on first use)."""
    if name != "edge_arm":
        return EXAMPLES_DIR / f"{name}.yaml"
    path = _scratch() / "edge_arm.yaml"
    if not path.is_file():
        path.write_text(EDGE_ARM)
    return path


@cache
def edge_output(precision: str = "double") -> Path:
    """EDGE_ARM generated with ``precision`` (once per session)."""
    out = _scratch() / f"edge_arm-{precision}"
    assert (
        fpik_gen([str(arm_file("edge_arm")), "-o", str(out), "-q", "--precision", precision]) == 0
    )
    return out


def output_folder(name: str) -> Path:
    """Where the double-precision output of an example (checked in) or EDGE_ARM is."""
    return edge_output() if name == "edge_arm" else GENERATED / name


def sample_configs(manifest: dict[str, Any], count: int, seed: int) -> FloatArray:
    """``count`` random joint vectors inside the joint limits ([-pi, pi] where unlimited)."""
    rng = np.random.default_rng(seed)
    limits = np.array([[float(v) for v in j["limits"]] for j in manifest["joints"]])
    limits = np.where(np.isfinite(limits), limits, np.array([-np.pi, np.pi]))
    return rng.uniform(limits[:, 0], limits[:, 1], size=(count, len(limits)))


def call(kin: fpik_codegen.Kinematics, function: str, q: FloatArray, **kw: Any) -> Result:
    """Call generated ``function`` (a manifest name) through the public Kinematics API."""
    if function == "pose":
        return kin.pose(q, **kw)
    if function == "geometric_jacobian":
        return kin.geometric_jacobian(q, **kw)
    for prefix, method in (
        ("position_jacobian_", kin.position_jacobian),
        ("jacobian_", kin.jacobian),
        ("position_", kin.position),
    ):
        if function.startswith(prefix):
            return method(q, function[len(prefix) :], **kw)
    raise ValueError(function)


def as_tuple(result: Result) -> tuple[FloatArray, ...]:
    """The outputs of a :func:`call` result as a tuple (a single array is one output)."""
    return result if isinstance(result, tuple) else (result,)


def reference(
    manifest: dict[str, Any], q: FloatArray, folder: Path | None = None
) -> dict[str, FloatArray]:
    """``"<function>.<output>"`` -> (count, size) NumPy results, outputs flattened row-major."""
    kin = numpy_kinematics(manifest["name"], folder)
    values: dict[str, FloatArray] = {}
    for function, outputs in output_sizes(manifest).items():
        results = as_tuple(call(kin, function, q))
        for (out, size), array in zip(outputs, results, strict=True):
            values[f"{function}.{out}"] = array.reshape(len(q), size)
    return values


def generate_good(tmp_path_factory: pytest.TempPathFactory, file_name: str, text: str) -> Path:
    """A good input file ``file_name`` (an arm file or a URDF) generated into a fresh temporary
    folder: the output folder a refused run must leave byte for byte as it was."""
    folder = tmp_path_factory.mktemp("good")
    (folder / file_name).write_text(text)
    assert fpik_gen([str(folder / file_name), "-o", str(folder / "out"), "-q"]) == 0
    return folder / "out"

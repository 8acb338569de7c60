"""Shared by the C and CasADi tests: float builds of the example arms (generated once per test
session into a temporary folder), random configurations and the NumPy reference values."""

from __future__ import annotations

import atexit
import shutil
import tempfile
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from c_harness import output_sizes
from conftest import EXAMPLES_DIR, GENERATED

import fpik_codegen
from fpik_codegen.cli import main as fpik_gen


@cache
def _scratch() -> Path:
    path = Path(tempfile.mkdtemp(prefix="fpik-test-outputs-"))
    atexit.register(shutil.rmtree, path, ignore_errors=True)
    return path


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
def numpy_kinematics(name: str) -> fpik_codegen.Kinematics:
    return fpik_codegen.load(GENERATED / name, backend="numpy")


def sample_configs(manifest: dict[str, Any], count: int, seed: int) -> np.ndarray:
    """``count`` random joint vectors inside the joint limits ([-pi, pi] where unlimited)."""
    rng = np.random.default_rng(seed)
    limits = np.array([[float(v) for v in j["limits"]] for j in manifest["joints"]])
    limits = np.where(np.isfinite(limits), limits, np.array([-np.pi, np.pi]))
    return rng.uniform(limits[:, 0], limits[:, 1], size=(count, len(limits)))


def call(kin: fpik_codegen.Kinematics, function: str, q: np.ndarray, **kw: Any) -> Any:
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


def reference(manifest: dict[str, Any], q: np.ndarray) -> dict[str, np.ndarray]:
    """``"<function>.<output>"`` -> (count, size) NumPy results, outputs flattened row-major."""
    kin = numpy_kinematics(manifest["name"])
    values: dict[str, np.ndarray] = {}
    for function, outputs in output_sizes(manifest).items():
        result = call(kin, function, q)
        results = result if isinstance(result, tuple) else (result,)
        for (out, size), array in zip(outputs, results, strict=True):
            values[f"{function}.{out}"] = array.reshape(len(q), size)
    return values

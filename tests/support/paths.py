"""Repository paths and the example arms, for tests and their support modules."""

from __future__ import annotations

from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent
ROOT = TESTS.parent
EXAMPLES_DIR = ROOT / "examples"
GENERATED = ROOT / "generated"

EXAMPLE_NAMES = sorted(p.stem for p in EXAMPLES_DIR.glob("*.yaml"))
#: the examples whose chain is a URDF (``urdf:`` in the arm file; oracle: tests/spec/test_urdf.py)
URDF_EXAMPLE_NAMES = sorted(
    p.stem
    for p in EXAMPLES_DIR.glob("*.yaml")
    if any(line.startswith("urdf:") for line in p.read_text().splitlines())
)
#: the examples given by a DH table (their oracle: support/example_arms.py and dh_reference.py)
DH_EXAMPLE_NAMES = sorted(set(EXAMPLE_NAMES) - set(URDF_EXAMPLE_NAMES))
#: the examples the backend tests (C and CasADi against NumPy, strict and sanitized C builds, the
#: Cortex-M4 build) run over: every DH example and two URDF ones, iiwa7 (general constants from
#: rpy angles as written) and pr2_right_arm (prismatic, continuous = unlimited, fixed joints).
#: panda_urdf is the same kind of chain as iiwa7; tests/spec/test_urdf.py checks all of them.
BACKEND_EXAMPLE_NAMES = sorted([*DH_EXAMPLE_NAMES, "iiwa7", "pr2_right_arm"])

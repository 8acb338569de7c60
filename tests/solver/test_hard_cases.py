"""The hard-case benchmark's trajectories (benchmarks/hard_cases.py) are what they claim: every
crossing goes through a rank-deficient pose Jacobian and back out, every nominal stays inside the
joint limits, the long 7-joint runs come close to a limit, and everything is seeded.

The rank is checked on a finite-difference Jacobian of the generated pose (position and rotation
vector), not on the generated Jacobian the benchmark uses; on the 6-joint arms the determinant
changes sign across each crossing (a crossing, not a touch). No timing here.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
import hard_cases  # noqa: E402
import our_solvers  # noqa: E402

from fpik_codegen.spec.loader import load_arm, parse_arm_text  # noqa: E402

FloatArray = NDArray[np.float64]


def _rotation_vector(r: FloatArray) -> FloatArray:
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    s = np.linalg.norm(vee) / 2.0
    angle = np.arctan2(s, (np.trace(r) - 1.0) / 2.0)
    return np.zeros(3) if s < 1e-15 else vee / (2.0 * s) * angle


def _fd_jacobian(kin: Any, q: FloatArray, h: float = 1e-6) -> FloatArray:
    """6 x n by central differences: d(position)/dq over the world-frame turn
    R(q + h) R(q - h)^T as a rotation vector, / 2h."""
    columns = []
    for j in range(len(q)):
        step = np.zeros(len(q))
        step[j] = h
        plus, minus = kin.pose((q + step)[None])[0], kin.pose((q - step)[None])[0]
        linear = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
        turn = _rotation_vector(plus[:3, :3] @ minus[:3, :3].T) / (2 * h)
        columns.append(np.concatenate([linear, turn]))
    jacobian: FloatArray = np.array(columns).T
    return jacobian


@pytest.mark.parametrize("arm", hard_cases.ARMS)
def test_crossings_are_singular_and_inside_the_limits(arm: str) -> None:
    kin = hard_cases.kinematics(arm)
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    cases = hard_cases.crossings(arm, seconds=4.0)
    assert [c.name.split()[0] for c in cases] == ["wrist", "elbow", "shoulder"]
    for case in cases:
        q = case.q
        assert q.shape == (4000, kin.n_joints)
        assert np.all(q >= lower + hard_cases.MARGIN) and np.all(q <= upper - hard_cases.MARGIN)
        assert case.crossings == (1000, 3000)
        for c in case.crossings:
            at = np.linalg.svd(_fd_jacobian(kin, q[c]), compute_uv=False)
            assert at[-1] <= 1e-6 * at[0], (arm, case.name, at)
            assert at[-2] >= 1e-2, (arm, case.name, at)  # one singularity at a time
            for away in (c - 300, c + 300):  # 0.3 s before and after: clearly regular
                s = np.linalg.svd(_fd_jacobian(kin, q[away]), compute_uv=False)
                assert s[-1] >= 1e-3, (arm, case.name, away, s)
            if kin.n_joints == 6:  # the determinant changes sign: the path crosses
                before, after = (np.linalg.det(_fd_jacobian(kin, q[k])) for k in (c - 50, c + 50))
                assert before * after < 0.0, (arm, case.name, before, after)
        # the benchmark's sigma_min (generated Jacobian) agrees with the finite differences
        s_gen = hard_cases.sigma_min(kin, q[[500, *case.crossings]])
        s_fd = [np.linalg.svd(_fd_jacobian(kin, q[k]), compute_uv=False)[-1] for k in (500,)]
        assert s_gen[0] == pytest.approx(s_fd[0], rel=1e-5)
        assert np.all(s_gen[1:] <= 1e-9)


@pytest.mark.parametrize("arm", ["panda", "iiwa7"])
def test_long_runs_stay_inside_and_come_close(arm: str) -> None:
    kin = hard_cases.kinematics(arm)
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    runs = hard_cases.long_runs(arm, count=10, seconds=2.0)
    for run in runs:
        gap = np.minimum(run.q - lower, upper - run.q)
        assert gap.min() >= hard_cases.MARGIN
        assert gap.min() <= hard_cases.MARGIN + 0.15 + 0.05  # near a limit (some joint)
    # seeded: the same runs again, different runs for different seeds
    again = hard_cases.long_run(arm, 3, seconds=2.0)
    assert np.array_equal(again.q, runs[3].q)
    assert not np.allclose(runs[0].q, runs[1].q)


@pytest.mark.parametrize("arm", hard_cases.ARMS)
def test_cold_problems_are_reachable_and_seeded(arm: str) -> None:
    kin = hard_cases.kinematics(arm)
    lower, upper = kin.joint_limits[:, 0], kin.joint_limits[:, 1]
    problems = hard_cases.cold_problems(arm, count=200)
    for q in (problems.q_target, problems.q0):
        assert q.shape == (200, kin.n_joints)
        assert np.all((q >= lower) & (q <= upper))
    # the targets are the poses of the target joints: reachable by construction
    assert np.allclose(problems.targets, kin.pose(problems.q_target), atol=0.0, rtol=0.0)
    assert np.array_equal(hard_cases.cold_problems(arm, count=200).q0, problems.q0)


@pytest.mark.parametrize("arm", hard_cases.ARMS)
def test_arm_text_replaces_only_the_solvers(arm: str) -> None:
    entry = {"pose": "tool", "length": 0.3, "predictor": "linear"}
    text = our_solvers.arm_text(arm, {"pose": entry})
    spec = parse_arm_text(text, our_solvers.EXAMPLES)
    original = load_arm(our_solvers.EXAMPLES / f"{arm}.yaml")
    assert [s.name for s in spec.solvers] == ["pose"]
    assert spec.solvers[0].predictor.value == "linear"
    assert spec.joints == original.joints
    # the arm's own points and the pose task's; the example's other pose solver (ik) is gone
    assert spec.points == tuple(p for p in original.points if not p.name.startswith("ik_"))
    assert (spec.base, spec.tool) == (original.base, original.tool)

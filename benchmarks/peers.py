"""The peers of the hard-case benchmark, built from the same chain as the generated code.

* roboticstoolbox-python's C++ ETS solvers ``ik_LM``, ``ik_NR`` and ``ik_GN`` on the ETS of
  :func:`bench_real_arms.rtb_chain`;
* a damped-least-squares CLIK in pinocchio's canonical form (the loop of pinocchio's
  "inverse kinematics (clik)" example: error log6(oMf^-1 oMdes), the frame Jacobian in the local
  frame premultiplied by -Jlog6, v = -J^T (J J^T + damp I)^-1 err, q <- integrate(q, v DT)) on a
  pinocchio Model built here joint by joint from the same chain (:func:`pinocchio_model`).

Tracking runs warm-start every step from the previous step's solution; an rtb solve that fails
returns a random configuration, so the previous solution is held then.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from bench_real_arms import z_joint
from numpy.typing import NDArray

from fpik_codegen.codegen.gain_bound import NumericChain

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PinocchioArm:
    model: Any
    data: Any
    frame: int  #: the tool frame's index
    lower: FloatArray
    upper: FloatArray

    def pose(self, q: FloatArray) -> FloatArray:
        import pinocchio as pin

        out = np.empty((len(q), 4, 4))
        for k, qk in enumerate(q):
            pin.framesForwardKinematics(self.model, self.data, qk)
            out[k] = self.data.oMf[self.frame].homogeneous
        return out


def pinocchio_model(spec: Any) -> PinocchioArm:
    """The arm's chain as a pinocchio Model: one revolute-z joint (JointModelRZ) per joint, the
    constant transforms between them as joint placements, the tool as an operational frame."""
    import pinocchio as pin

    chain = NumericChain(spec)
    if not all(chain.revolute):
        raise ValueError(f"{spec.name}: only revolute joints are modelled for pinocchio")
    model = pin.Model()
    model.name = spec.name
    parent, carry = 0, chain.base
    lower = np.array([j.limits[0] if j.limits else -np.inf for j in spec.joints])
    upper = np.array([j.limits[1] if j.limits else np.inf for j in spec.joints])
    for i in range(chain.n):
        c, offset = z_joint(chain, i)
        placement = pin.SE3(carry @ chain.before[i] @ c @ offset)
        big = np.array([1e3])
        parent = model.addJoint(
            parent,
            pin.JointModelRZ(),
            placement,
            f"joint{i + 1}",
            big,
            big,
            np.array([lower[i]]),
            np.array([upper[i]]),
        )
        carry = c.T @ chain.after[i]
    frame = model.addFrame(
        pin.Frame("tool", parent, 0, pin.SE3(carry @ chain.tool), pin.FrameType.OP_FRAME)
    )
    return PinocchioArm(model, model.createData(), frame, lower, upper)


def clik_step(
    arm: PinocchioArm, q: FloatArray, target: Any, dt: float, damp: float
) -> tuple[FloatArray, float]:
    """One iteration of the canonical CLIK loop towards pose ``target`` (pin.SE3); the new q
    (clipped to the limits) and ||err|| before the step."""
    import pinocchio as pin

    model, data = arm.model, arm.data
    pin.computeJointJacobians(model, data, q)  # forward kinematics and the joint Jacobians
    pin.updateFramePlacement(model, data, arm.frame)
    i_m_d = data.oMf[arm.frame].actInv(target)
    err = pin.log6(i_m_d).vector
    jac = -pin.Jlog6(i_m_d.inverse()) @ pin.getFrameJacobian(model, data, arm.frame, pin.LOCAL)
    v = -jac.T @ np.linalg.solve(jac @ jac.T + damp * np.eye(6), err)
    q_new = np.clip(pin.integrate(model, q, v * dt), arm.lower, arm.upper)
    return q_new, float(np.linalg.norm(err))


def clik_track(
    arm: PinocchioArm, targets: FloatArray, q0: FloatArray, iterations: int, dt: float, damp: float
) -> tuple[FloatArray, int]:
    """``iterations`` CLIK iterations per step; the joints and 0 (no step is refused)."""
    import pinocchio as pin

    q = np.empty((len(targets), len(q0)))
    current = np.array(q0, dtype=float)
    for k, t in enumerate(targets):
        goal = pin.SE3(t)
        for _ in range(iterations):
            current, _ = clik_step(arm, current, goal, dt, damp)
        q[k] = current
    return q, 0


def clik_solve(
    arm: PinocchioArm,
    target: FloatArray,
    q0: FloatArray,
    eps: float,
    it_max: int,
    dt: float,
    damp: float,
) -> FloatArray:
    """The canonical loop to ||err|| < eps or it_max iterations, from q0."""
    import pinocchio as pin

    goal, q = pin.SE3(target), np.array(q0, dtype=float)
    for _ in range(it_max):
        q_new, err = clik_step(arm, q, goal, dt, damp)
        if err < eps:
            return q
        q = q_new
    return q


def rtb_track(
    ets: Any, method: str, targets: FloatArray, q0: FloatArray, options: dict[str, Any]
) -> tuple[FloatArray, int]:
    """ets.<method> per step from the previous solution; a failed step holds the previous one.
    The joints and the number of failed steps."""
    solve: Callable[..., Any] = getattr(ets, method)
    q = np.empty((len(targets), len(q0)))
    previous = np.array(q0, dtype=float)
    failures = 0
    for k in range(len(targets)):
        solution = solve(targets[k], q0=previous, **options)
        if solution.success:
            previous = solution.q
        else:
            failures += 1
        q[k] = previous
    return q, failures


def rtb_solve(
    ets: Any, method: str, target: FloatArray, q0: FloatArray, options: dict[str, Any]
) -> FloatArray:
    solution = getattr(ets, method)(target, q0=q0, **options)
    return np.asarray(solution.q, dtype=float)

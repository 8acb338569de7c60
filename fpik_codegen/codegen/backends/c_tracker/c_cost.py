"""What the header states of one solver: its default configuration and the operations of an
iteration and of a track step."""

from __future__ import annotations

from dataclasses import replace

from fpik_codegen.codegen.backends.c_tracker.c_parts import PartsWriter
from fpik_codegen.codegen.backends.c_tracker.c_turn import (
    COS_TAYLOR,
    REFRESH,
    SIN_TAYLOR,
    SMALL_COS_TAYLOR,
    SMALL_SIN_TAYLOR,
    turn_operations,
)
from fpik_codegen.codegen.emitters.c_kinematics import operation_count
from fpik_codegen.settings import (
    GN_DAMPING,
    GN_MAX_STEP,
    Limits,
    Predictor,
)


class CostWriter(PartsWriter):
    """One solver's default configuration and operation counts, as the header states them."""

    def config_default(self) -> str:
        s = self.solver
        newton = self.newton is not None
        a_value = 0.0 if newton else s.resolved_a(self.bound)
        d_value = 0.0 if newton else s.D
        predictor = 1 if s.predictor is Predictor.LINEAR else 0
        clamp = 1 if s.limits is Limits.CLAMP else 0
        fields = [self.lit(a_value), self.lit(d_value), self.lit(0.0), str(s.iterations)]
        fields += [str(predictor), str(clamp)]
        if newton:
            fields += [self.lit(s.damping), self.lit(s.max_step), self.lit(s.limit_avoidance)]
        else:
            fields += [self.lit(GN_DAMPING), self.lit(GN_MAX_STEP), self.lit(0.0)]
        return "{" + ", ".join(fields) + "}"

    def cost(self) -> str:
        costs = {f.name: operation_count(f) for f in self.context.functions}
        kind = "position" if self.plain else "position_jacobian"
        calls = " + ".join(f"{kind}_{p} ({costs[f'{kind}_{p}']})" for p in self.solver.points)
        if self.task is not None:
            calls = f"{self.prefix}_task, all points at once ({operation_count(self.task)})"
        if self.turning is not None:
            plan = self.turning.plan
            ops = replace(operation_count(plan.function), trig=0)
            angles = len(plan.angles)
            small_mul, small_add = turn_operations(SMALL_SIN_TAYLOR, SMALL_COS_TAYLOR)
            mul, add = turn_operations(SIN_TAYLOR, COS_TAYLOR)
            calls = (
                f"{self.prefix}_task ({ops}, sin/cos read from sc) after turning its {angles}"
                f" angle{'s' if angles > 1 else ''} ({small_mul} mul, {small_add} add and the"
                f" change each for a change below 2^-9, else {mul} mul, {add} add; every"
                f" {REFRESH}th update and a change of TURN_MAX or more: sin + cos)"
            )
        n, dim = self.n, self.dim
        if self.newton is not None:
            # the step, q0 + dq (n add), the residual (dim sub, dim squares, dim - 1 add, sqrt)
            mul, add, div, sqrt = self.newton.operations()
            total = (
                f"about {mul + dim} mul, {add + n + 2 * dim - 1} add, {div} div, {sqrt + 1} sqrt"
            )
            return f"{calls}; then {total} ({self.newton.cost()})"
        weighted = sum(1 for i in range(len(self.solver.points)) if self.weight(i))
        mul, add = dim + n, (dim - 1) + dim + n
        if self.plain:
            mul += weighted * 3
        else:
            mul += weighted * (3 + 3 * n) + dim * n
            add += dim * (n - 1) + (dim // 3 - 1) * n
        return f"{calls}; then {mul} mul, {add} add, 1 sqrt"

    def step_cost(self) -> str:
        """What a track step costs besides its iterations: its start (the residual at the last
        result, the predictor) and the written result."""
        n, dim = self.n, self.dim
        residual = f"{dim} mul, {2 * dim - 1} add, 1 sqrt"
        if self.newton is not None:
            null = self.newton.plan.null_space
            predictor = f"{n} mul, {3 * n} add" if null else f"{n} add"
            moved = "its damping target"
        else:
            predictor = f"{n} mul, {n} add"
            moved = "the start" + (", then the turn of the angles" if self.turning else "")
        s = self.solver
        return (
            f"the residual at its start ({residual}; with the linear predictor also {predictor}"
            f" for {moved}), then up to cfg->max_iter iterations ({s.iterations} by default),"
            " each costing the operations above; a rejected candidate costs one evaluation"
            " of the task's kinematics at the next start"
        )

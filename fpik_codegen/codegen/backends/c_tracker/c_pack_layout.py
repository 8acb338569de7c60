"""The lane layout of a vector pack (:mod:`.c_pack`): its names and widths from the frozen plan,
the ``<prefix>_pack`` struct, and the lane-by-lane loops and selections every pack function uses."""

from __future__ import annotations

from fpik_codegen.codegen.backends.c_tracker.c_plan import TrackerPlan
from fpik_codegen.codegen.backends.c_tracker.c_turn import TurnWriter
from fpik_codegen.codegen.printers import CPrinter


class PackLayout:
    """One turned solver's pack: names, widths and the struct, read from its plan and turn."""

    def __init__(self, plan: TrackerPlan, turning: TurnWriter, printer: CPrinter) -> None:
        self.p = plan
        self.turning = turning
        self.functions_of = printer.functions
        self.arm, self.prefix, self.real = plan.arm, plan.prefix, plan.real
        self.macro = plan.macro
        self.vec = f"{plan.arm}_fp_vec"
        self.mask = f"{plan.arm}_fp_mask"
        self.width = f"{self.macro}_FP_PACK"
        self.pack = f"{plan.prefix}_pack"
        self.n, self.dim, self.size = plan.n, plan.dim, turning.plan.size
        self.d_size = plan.dim if plan.plain else plan.n

    @property
    def guard(self) -> str:
        return f"{self.macro}_FP_SIMD"

    def _lanes(self, body: list[str]) -> list[str]:
        return [f"for (l = 0; l < {self.width}; ++l) {{", *("    " + b for b in body), "}"]

    def _select(self, target: str, count: int, mask: str, source: str) -> list[str]:
        """``target[i] = mask ? target[i] : source[i]`` lane by lane, for every i."""
        return [
            f"{target}[{i}] = {self.arm}_fp_blend({mask}, {target}[{i}], {source}[{i}]);"
            for i in range(count)
        ]

    def struct(self) -> list[str]:
        vec, mask, w = self.vec, self.mask, self.width
        lines = [
            f"/* {w} trajectories of track_batch, trajectory l in element l of every vector (a",
            " * mask's lanes: -1 set, 0 clear). */",
            "typedef struct {",
            f"    {vec} q[{self.n}];",
            f"    {vec} sc[{self.size}];",
            f"    {vec} pos[{self.dim}];",
        ]
        if not self.p.plain:
            lines.append(f"    {vec} jac[{self.dim * self.n}];")
        lines += [
            f"    {vec} r[{self.dim}];",
            f"    {vec} err;",
            f"    {vec} limit;",
            f"    {vec} turns; /* turns of sc since its last evaluation (a whole number) */",
            f"    {mask} live; /* iterating this step */",
            f"    {mask} valid; /* a trajectory, opened */",
            f"    int k[{w}]; /* iterations of this target, at its stop */",
            f"    {self.p.status} status[{w}]; /* its stop */",
            "    int it; /* iterations of this step so far: every live lane's k */",
            "    int stale; /* 1: some lane's pos, jac and r are not its q's */",
            f"}} {self.pack};",
        ]
        return lines

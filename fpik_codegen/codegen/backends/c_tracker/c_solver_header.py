"""The header blocks of one C tracker (``<name>_solver.h``): its description with the operations
of an iteration and of a track step, its macros (gain bound, defaults, the pose target) and the
declarations of its public functions, from its plan and what the scalar writer computed."""

from __future__ import annotations

from dataclasses import dataclass

from fpik_codegen.catalogue import solver_batch_file as solver_batch
from fpik_codegen.catalogue import solver_source_file as solver_source
from fpik_codegen.codegen.backends.c_tracker.c_plan import LANES, TrackerPlan
from fpik_codegen.codegen.backends.c_tracker.c_simd import PACKS
from fpik_codegen.codegen.target import Target
from fpik_codegen.codegen.wrap import signature, wrap_words
from fpik_codegen.settings import STABILITY_FACTOR, Task
from fpik_codegen.spec.arm import SolverSpec


@dataclass(frozen=True)
class HeaderWriter:
    """One solver's header blocks."""

    plan: TrackerPlan
    solver: SolverSpec
    units: str  #: the joints' units, for the docs
    iteration_cost: str  #: the operations of one iteration
    step_cost: str  #: the operations of a track step besides its iterations
    config_default: str  #: the ``<SOLVER>_CONFIG_DEFAULT`` initialiser
    null_space: bool | None  #: a Gauss-Newton solver's null space, None for eq. 1
    vectors: bool  #: track_batch has vector packs (the batch source)
    batch_args: tuple[list[str], list[str]]  #: track_batch's arguments, without and with reports
    limits_args: list[str]

    @property
    def prefix(self) -> str:
        return self.plan.prefix

    @property
    def macro(self) -> str:
        return self.plan.prefix.upper()

    @property
    def arm(self) -> str:
        return self.plan.arm

    @property
    def real(self) -> str:
        return self.plan.real

    @property
    def n(self) -> int:
        return self.plan.n

    @property
    def dim(self) -> int:
        return self.plan.dim

    @property
    def weights(self) -> tuple[float, ...]:
        return self.plan.weights

    @property
    def status(self) -> str:
        return self.plan.status

    @property
    def config(self) -> str:
        return self.plan.config

    @property
    def report(self) -> str:
        return self.plan.report

    def blocks(self) -> list[list[str]]:
        """The header's blocks for this solver: description, macros, declarations."""
        return [self._intro(), *self._macros(), *self._declarations()]

    def _intro(self) -> list[str]:
        s, dim = self.solver, self.dim
        where = ", ".join(
            f"{p} (rows {3 * i}-{3 * i + 2}, weight {w:g})"
            for i, (p, w) in enumerate(zip(s.points, self.weights, strict=True))
        )
        intro = ["/*"]
        method = (
            f"{s.variant.value} variant"
            if self.null_space is None
            else (
                "Gauss-Newton method" + (" (the task has a null space)" if self.null_space else "")
            )
        )
        intro += wrap_words(
            f"Solver '{s.name}': {method}, points {where}.".split(),
            " * ",
            " * ",
            " ",
            "",
        )
        if s.task is Task.POSE:
            intro += wrap_words(
                (
                    f"A pose task on frame {s.frame}: its origin and the points at "
                    f"{s.length:g} m along its x and y axes; {self.prefix}_target turns a "
                    "pose into x."
                ).split(),
                " * ",
                " * ",
                " ",
                "",
            )
        intro += [f" * Task dimension {dim}: x = stacked world positions [m]."]
        intro += wrap_words(f"One iteration: {self.iteration_cost}.".split(), " * ", " * ", " ", "")
        intro += wrap_words(f"One track step: {self.step_cost}.".split(), " * ", " * ", " ", "")
        intro += [" */", f"#define {self.macro}_DIM {dim}"]
        return intro

    def _macros(self) -> list[list[str]]:
        s, real = self.solver, self.real
        blocks = []
        if self.plan.bound is not None:
            a_max = STABILITY_FACTOR / self.plan.bound
            blocks.append(
                [
                    "/* S >= sigma_max(J_w(q))^2 over the joint-limit box (m^2/rad^2; how S is",
                    " * found: fpik_codegen/codegen/gain_bound.py) and 4/S: every 0 < -A < 4/S is",
                    " * locally stable in the whole box. The default A is -2/S unless the file",
                    " * sets A. */",
                    f"#define {self.macro}_SIGMA2_BOUND {self.plan.literal(self.plan.bound)}",
                    f"#define {self.macro}_A_MAX {self.plan.literal(a_max)}",
                ]
            )
        a_text = (
            "the file's A"
            if s.A is not None
            else ("A = -2/S" if self.plan.bound is not None else "the paper's A")
        )
        first = f"/* This solver's defaults ({a_text}, D, tol 0, iterations, predictor, clamp);"
        if self.null_space is not None:
            first = "/* This solver's defaults (A, D unused, tol 0, iterations, predictor, clamp,"
        blocks.append(
            [
                first,
                " * Gauss-Newton damping, max_step, avoid); cfg == NULL means these. */"
                if self.null_space is not None
                else " * cfg == NULL means these. */",
                f"#define {self.macro}_CONFIG_DEFAULT {self.config_default}",
            ]
        )
        if s.task is Task.POSE:
            blocks.append(
                [
                    "/* The stacked target of a pose: T is the frame's row-major 4 x 4 transform in"
                    " the world",
                    " * frame (translation in m); x = origin, origin + L x-axis, origin + L"
                    " y-axis. */",
                    *signature(
                        [f"const {real} T[16]", f"{real} x[{self.macro}_DIM]"],
                        f"void {self.prefix}_target",
                        ";",
                    ),
                ]
            )
        return blocks

    def _declarations(self) -> list[list[str]]:
        real, n, dim = self.real, self.n, self.dim
        blocks = []
        params = (
            "p: parameters or NULL for the defaults; " if (self.plan.params is not None) else ""
        )
        blocks.append(
            [
                "/*",
                " * Solve f(q) = x_target from q (in: start, out: result, unchanged on BAD_INPUT)",
                f" * [{self.units}].",
                f" * {params}cfg: NULL for {self.macro}_CONFIG_DEFAULT;",
                " * rep may be NULL.",
                " */",
                *signature(
                    self.plan.args(
                        f"const {real} x_target[{dim}]",
                        f"{real} q[{n}]",
                        "P",
                        f"const {self.config} *cfg",
                        f"{self.report} *rep",
                    ),
                    f"{self.status} {self.prefix}_solve",
                    ";",
                ),
            ]
        )
        blocks.append(
            [
                *self._doc(
                    f"{self.prefix}_solve from q, then, until one converges, from up to "
                    "`restarts` seeds (seed i = 1, 2, ...: point i of the Halton sequence in "
                    "bases 2, 3, 5, ... over the joint limits, [-pi, pi] where a joint has "
                    "none). q: the first converged attempt's result, else the one with the "
                    "smallest error; rep: its error and status with the iterations of every "
                    "attempt; *used (may be NULL): the seeds tried. The work is at most "
                    "(1 + restarts) * cfg->max_iter iterations."
                ),
                *signature(
                    self.plan.args(
                        f"const {real} x_target[{dim}]",
                        f"{real} q[{n}]",
                        "int restarts",
                        "P",
                        f"const {self.config} *cfg",
                        f"{self.report} *rep",
                        "int *used",
                    ),
                    f"{self.status} {self.prefix}_solve_restarts",
                    ";",
                ),
            ]
        )
        blocks.append(
            [
                "/*",
                f" * Track steps targets x_traj[steps x {dim}] from q0[{n}]: step k starts from"
                " step k-1's",
                " * result (step 0 from q0; with cfg->predictor, step k >= 2 from 2 q[k-1] -"
                " q[k-2], then",
                " * clamped) and runs up to cfg->max_iter iterations. Writes q_traj[steps x"
                f" {n}] and, when",
                " * err is not NULL, err[steps] = ||f(q_k) - x_k|| [m]. Returns the most severe"
                " status over",
                " * the steps (CONVERGED for steps == 0); writes nothing on BAD_INPUT.",
                " */",
                *signature(
                    self.plan.args(
                        "size_t steps",
                        f"const {real} *x_traj",
                        f"const {real} q0[{n}]",
                        f"{real} *q_traj",
                        f"{real} *err",
                        "P",
                        f"const {self.config} *cfg",
                    ),
                    f"{self.status} {self.prefix}_track",
                    ";",
                ),
                "",
                f"/* {self.prefix}_track, also writing one report per step into reports[steps]"
                " (may be NULL). */",
                *signature(
                    self.plan.args(
                        "size_t steps",
                        f"const {real} *x_traj",
                        f"const {real} q0[{n}]",
                        f"{real} *q_traj",
                        f"{real} *err",
                        "P",
                        f"const {self.config} *cfg",
                        f"{self.report} *reports",
                    ),
                    f"{self.status} {self.prefix}_track_report",
                    ";",
                ),
                "",
                *self._doc(
                    f"count independent trajectories: x_trajs[count x steps x {dim}],"
                    f" q0s[count x {n}] -> q_trajs[count x steps x {n}], err[count x steps]"
                    " (may be NULL). Each gets exactly what"
                    f" {self.prefix}_track gives it (a trajectory with bad input gets"
                    " BAD_INPUT and nothing written). Returns the most severe status."
                    + self._batch_doc()
                ),
                *signature(
                    self.plan.args(*self.batch_args[0]),
                    f"{self.status} {self.prefix}_track_batch",
                    ";",
                ),
                "",
                f"/* {self.prefix}_track_batch with reports[count x steps] (may be NULL). */",
                *signature(
                    self.plan.args(*self.batch_args[1]),
                    f"{self.status} {self.prefix}_track_batch_report",
                    ";",
                ),
                "",
                *self._doc(
                    "The divergence limit each of count trajectories gets from"
                    f" {self.prefix}_track_batch (and _track): limits[count] [m], 0 for a"
                    " trajectory with bad input. Returns BAD_INPUT if any has bad input."
                ),
                *signature(
                    self.plan.args(*self.limits_args), f"{self.status} {self.prefix}_limits", ";"
                ),
            ]
        )
        return blocks

    def _batch_doc(self) -> str:
        """How track_batch runs: one trajectory at a time, or (the batch file) interleaved."""
        batch = solver_batch(self.arm)
        if self.plan.target is Target.EMBEDDED:
            return " The trajectories run one at a time."
        vectors = (
            f" With gcc or clang on an AVX target they run in packs on vectors"
            f" ({self.plan.macro}_FP_PACKS, default {PACKS}, packs of"
            f" {self.plan.macro}_FP_PACK: 4 doubles or 8 floats;"
            f" {self.plan.macro}_FP_SIMD=0: scalar lanes), else"
            if self.vectors
            else ""
        )
        return (
            f" Built from {batch} (which includes {solver_source(self.arm)}: compile one of"
            f" the two):{vectors} {self.plan.macro}_FP_LANES (default {LANES}, set when"
            " compiling it) at a time run interleaved; built from"
            f" {solver_source(self.arm)} alone, one at a time."
        )

    @staticmethod
    def _doc(text: str) -> list[str]:
        """A header comment block of ``text``, wrapped."""
        return ["/*", *wrap_words(text.split(), " * ", " * ", " ", ""), " */"]

    # -- source --------------------------------------------------------------------------------

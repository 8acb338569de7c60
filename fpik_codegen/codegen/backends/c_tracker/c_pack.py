"""``track_batch`` on vectors: packs of trajectories, one per element of every vector.

A tracker's iterations are throughput-bound once a few trajectories are interleaved, so more
trajectories per core come only from fewer instructions: ``<prefix>_pack_run`` runs
``<NAME>_FP_PACKS`` packs of ``<NAME>_FP_PACK`` trajectories (4 doubles or 8 floats in AVX's 32
bytes; 2 or 4 in 16 bytes) in lock step through one copy of the iteration written on GCC/clang
vector types (``<arm>_fp_vec``). Lane ``l`` of a pack is element ``l`` of every vector of its
state.

Every lane gets the operations :mod:`.c_solver`'s ``<prefix>_iterate`` gives one trajectory, in
the same order, so each result is bit for bit ``track``'s (IEEE arithmetic is lane-wise, and
nothing may be contracted into fused multiply-adds: gcc does not under ``-std=c99``, the source
turns it off for clang, and :data:`fpik_codegen.runtime.cbuild.NATIVE_FLAGS` says what else
gcc needs):

- branches become selections: a lane's clamp, polynomial tier, acceptance and stop are masks
  (``<arm>_fp_blend``), and a lane that has stopped computes along with the others and keeps
  its state;
- what is per lane stays scalar, and runs only where a lane needs it: ``sin``/``cos`` of an angle
  changed by ``TURN_MAX`` or more, the exact refresh of a lane's ``sc`` at its ``REFRESH``-th
  update (``<prefix>_trig`` on that lane), the stops and their iteration counts, the reports; the
  convergence and iteration-limit tests are masks too (every live lane has done the pack's
  ``it`` iterations of the step), and the residual's square root is the vector one (correctly
  rounded, as ``sqrt``);
- a rejected or stopped lane's kinematics are overwritten by the candidate's; the pack is then
  marked stale and the next step's start recomputes every lane's kinematics from its accepted
  joints and sin/cos, bit for bit what they were (as the scalar tracker does for a dropped
  candidate).

The pack path is compiled where ``<NAME>_FP_SIMD`` is 1: by default with gcc or clang on an AVX
target, unless ``<NAME>_FP_LITERAL_F`` is defined (16-byte vectors, SSE2, were slower than the
scalar lanes: forced with ``-D<NAME>_FP_SIMD=1`` they work, and are tested); elsewhere
``track_batch`` runs the scalar lanes. Only turned solvers (:mod:`.c_turn`) have a pack: the
vector kinematics are printed from the same CSE'd function as the scalar ones.
"""

from __future__ import annotations

from fpik_codegen.codegen.backends.c_tracker.c_pack_kernels import PackKernels
from fpik_codegen.codegen.backends.c_tracker.c_pack_layout import PackLayout
from fpik_codegen.codegen.backends.c_tracker.c_pack_steps import PackSteps
from fpik_codegen.codegen.backends.c_tracker.c_plan import TrackerPlan
from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.backends.c_tracker.c_turn import TurnWriter
from fpik_codegen.codegen.printers import CPrinter


class PackWriter(PackLayout):
    """The vector functions of one turned solver and its ``<prefix>_pack`` state: the vector
    kernels (:mod:`.c_pack_kernels`) and the pack's steps (:mod:`.c_pack_steps`), each written
    from the same frozen plan and turn."""

    def __init__(self, plan: TrackerPlan, turning: TurnWriter, printer: CPrinter) -> None:
        super().__init__(plan, turning, printer)
        self.kernels = PackKernels(plan, turning, printer)
        self.steps = PackSteps(plan, turning, printer)

    def functions(self) -> list[CFunctionText]:
        out = [
            self.kernels.task(),
            self.kernels.turn(),
            self.kernels.residual(),
            self.kernels.direction(),
        ]
        if self.p.limits:
            out.append(self.kernels.clamp())
        steps = self.steps
        out += [steps.stop(), steps.iterate(), steps.load(), steps.start(), steps.run()]
        first, last = out[0], out[-1]
        out[0] = CFunctionText(
            first.comment,
            first.signature,
            first.body,
            (f"#if {self.guard}", *self.struct(), ""),
        )
        out[-1] = CFunctionText(last.comment, last.signature, last.body, (), ("#endif",))
        return out

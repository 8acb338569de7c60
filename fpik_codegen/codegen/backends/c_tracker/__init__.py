"""The C tracker backend: one arm's ``<name>_solver.h``/``.c`` (and ``_solver_batch.c``), written
from a frozen :class:`~.c_plan.TrackerPlan` per solver by the scalar, vector, batch and header
writers; :func:`~.c_solver.render_c_solvers` is its entry point."""

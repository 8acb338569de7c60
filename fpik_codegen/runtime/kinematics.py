"""``load(OUT)``: the generated kinematics of an arm behind one object, whatever the backend.

The :class:`Kinematics` object reads the output folder's manifest for the arm's description and
delegates the numbers to a backend (a generated NumPy module, the generated C library or the
serialized CasADi functions). Solvers depend only on its ``position`` and ``jacobian`` methods.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from types import ModuleType
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpik_codegen.catalogue import BACKEND_NAMES, catalogue, numpy_module_file
from fpik_codegen.manifest import Manifest, read_manifest, read_verified
from fpik_codegen.settings import Precision
from fpik_codegen.solver.checks import FLOAT_MAX, parameter_values, real_array

FloatArray = NDArray[np.float64]


class KinematicsBackend(Protocol):
    """What a backend provides: each call takes q (..., n) and a full parameter mapping."""

    def call(self, function: str, q: FloatArray, params: Mapping[str, float]) -> Any: ...


class NumpyBackend:
    """Calls the functions of a generated ``<name>_kinematics.py`` module."""

    def __init__(self, module: ModuleType) -> None:
        self.module = module

    def call(self, function: str, q: FloatArray, params: Mapping[str, float]) -> Any:
        return getattr(self.module, function)(q, **params)


def _import_module(folder: Path, manifest: Manifest) -> ModuleType:
    """Import the generated NumPy module from the bytes checked against the manifest."""
    file_name = numpy_module_file(manifest.name)
    path = folder / file_name
    source = read_verified(folder, manifest, file_name)
    digest = manifest.file_hash(file_name) or ""
    unique = f"_fpik_generated_{manifest.name}_{digest[:16]}"
    module = sys.modules.get(unique)
    if module is not None:
        return module
    module = ModuleType(unique)
    module.__file__ = str(path)
    code = compile(source, str(path), "exec")
    exec(code, module.__dict__)  # noqa: S102 - the generator's own output, sha256-verified
    sys.modules[unique] = module
    return module


class Kinematics:
    """Forward kinematics and Jacobians of one generated arm.

    Attributes: ``name``, ``n_joints``, ``joint_names``, ``points`` (task point names),
    ``parameters`` (name -> default), ``joint_limits`` (n x 2 array, +-inf where none), ``backend``.
    Every method takes ``q`` of shape (n,) or (..., n) and ``params``: None for the defaults, or a
    mapping overriding some of them.
    """

    def __init__(self, manifest: Manifest, backend: KinematicsBackend, kind: str) -> None:
        self.manifest = manifest
        self.name: str = manifest.name
        self.n_joints: int = manifest.n_joints
        self.joint_names: tuple[str, ...] = tuple(j.name for j in manifest.joints)
        self.joint_types: tuple[str, ...] = tuple(j.type for j in manifest.joints)
        self.points: tuple[str, ...] = tuple(p.name for p in manifest.points)
        self.parameters: dict[str, float] = dict(manifest.parameters)
        self.joint_limits: FloatArray = np.array(
            [j.limits for j in manifest.joints], dtype=np.float64
        ).reshape(-1, 2)
        self.solvers: tuple[dict[str, Any], ...] = tuple(s.as_dict() for s in manifest.solvers)
        self.backend = kind
        self._impl = backend
        float_c = kind == "c" and manifest.precision is Precision.FLOAT
        self._largest: float | None = FLOAT_MAX if float_c else None

    def __repr__(self) -> str:
        return (
            f"<Kinematics {self.name!r}: {self.n_joints} joints, points {self.points}, "
            f"backend {self.backend!r}>"
        )

    @property
    def implementation(self) -> KinematicsBackend:
        """The backend object that runs the generated code (NumpyBackend: its ``module``;
        CBackend: its ``library_path``; CasadiBackend), for inspection."""
        return self._impl

    # -- argument checks ---------------------------------------------------------------------------
    def _q(self, q: ArrayLike) -> FloatArray:
        array = real_array(q, "q")  # real numbers only: complex q is refused, not truncated
        if array.ndim == 0 or array.shape[-1] != self.n_joints:
            raise ValueError(
                f"q must have shape ({self.n_joints},) or (..., {self.n_joints}) for arm "
                f"{self.name!r}, got {array.shape}"
            )
        return array

    def _params(self, params: Mapping[str, float] | None) -> dict[str, float]:
        """Defaults overridden by ``params``: known names, finite real numbers (that fit the C
        build's float, for a float build on the C backend)."""
        return parameter_values(params, self.parameters, f"arm {self.name!r}", self._largest)

    def _point(self, point: str) -> str:
        if point not in self.points:
            raise ValueError(
                f"unknown point {point!r} for arm {self.name!r} (points: {', '.join(self.points)})"
            )
        return point

    # -- kinematics --------------------------------------------------------------------------------
    def position(
        self, q: ArrayLike, point: str = "tool", params: Mapping[str, float] | None = None
    ) -> FloatArray:
        """World position of ``point`` [m], shape (..., 3)."""
        name = f"position_{self._point(point)}"
        return np.asarray(self._impl.call(name, self._q(q), self._params(params)))

    def jacobian(
        self, q: ArrayLike, point: str = "tool", params: Mapping[str, float] | None = None
    ) -> FloatArray:
        """d position / d q of ``point``, shape (..., 3, n)."""
        name = f"jacobian_{self._point(point)}"
        return np.asarray(self._impl.call(name, self._q(q), self._params(params)))

    def position_jacobian(
        self, q: ArrayLike, point: str = "tool", params: Mapping[str, float] | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Position (..., 3) and Jacobian (..., 3, n) of ``point`` in one call."""
        name = f"position_jacobian_{self._point(point)}"
        pos, jac = self._impl.call(name, self._q(q), self._params(params))
        return np.asarray(pos), np.asarray(jac)

    def unchecked(self, function: str) -> Callable[[FloatArray], Any]:
        """The generated function ``function`` (e.g. ``"position_jacobian_tool"``) with the
        arm's default parameters, without the argument checks of the methods above: for a hot
        loop that checked its joints once, such as the solver's iteration. The callable takes a
        float64 array q of shape (n,) or (..., n) and returns the function's outputs as the
        backend writes them (NumPy: the generated module's function itself). ValueError for a
        name the arm's catalogue does not have."""
        names = {entry.name for entry in catalogue(self.points, self.n_joints)}
        if function not in names:
            raise ValueError(f"arm {self.name!r} has no generated function {function!r}")
        if isinstance(self._impl, NumpyBackend):  # the module's keyword defaults are the arm's
            found: Callable[[FloatArray], Any] = getattr(self._impl.module, function)
            return found
        impl, defaults = self._impl, self._params(None)
        return lambda q: impl.call(function, q, defaults)

    def pose(self, q: ArrayLike, params: Mapping[str, float] | None = None) -> FloatArray:
        """Homogeneous transform of the tool frame in the world frame, shape (..., 4, 4)."""
        return np.asarray(self._impl.call("pose", self._q(q), self._params(params)))

    def geometric_jacobian(
        self, q: ArrayLike, params: Mapping[str, float] | None = None
    ) -> FloatArray:
        """Tool geometric Jacobian (..., 6, n): linear over angular velocity, world frame."""
        return np.asarray(self._impl.call("geometric_jacobian", self._q(q), self._params(params)))


def load(out: str | Path, backend: str = "numpy") -> Kinematics:
    """Load the generated kinematics in folder ``out`` (written by ``fpik-gen``).

    ``backend``: ``"numpy"`` imports the generated module; ``"c"`` compiles the generated C into a
    cached shared library (CompilerNotFoundError, a RuntimeError, if there is no C compiler) and
    evaluates each batch in one C call; ``"casadi"`` reads the serialized CasADi functions.
    A backend that was not emitted into the folder (``fpik-gen --emit``) is a ValueError naming
    it and the ``--emit`` that writes it.
    """
    folder = Path(out)
    if backend not in BACKEND_NAMES:
        raise ValueError(f"unknown backend {backend!r} (available: {', '.join(BACKEND_NAMES)})")
    manifest = read_manifest(folder)
    manifest.require(backend, folder)
    if backend == "numpy":
        return Kinematics(manifest, NumpyBackend(_import_module(folder, manifest)), backend)
    if backend == "c":  # compiled with the system compiler, cached (see fpik_codegen.cbuild)
        from fpik_codegen.runtime.c_backend import c_backend

        return Kinematics(manifest, c_backend(folder, manifest), backend)
    if backend == "casadi":
        from fpik_codegen.runtime.casadi_backend import casadi_backend

        return Kinematics(manifest, casadi_backend(folder, manifest), backend)
    raise ValueError(f"unknown backend {backend!r} (available: {', '.join(BACKEND_NAMES)})")

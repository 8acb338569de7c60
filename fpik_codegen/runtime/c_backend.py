"""The C backend of :func:`fpik_codegen.load`: the generated C compiled and called through ctypes.

``<name>_kinematics.c`` is compiled once into a cached shared library (:mod:`.cbuild`); each call
passes the whole batch to the generated ``<name>_<function>_batch`` loop, so there is one C call per
batch and no Python loop per configuration. Batches of at least 2 x 32768 configurations are
split into contiguous chunks, one C call per thread (ctypes releases the GIL), as many threads as
cores available (``FPIK_THREADS`` overrides). A float build (``fpik-gen --precision float``) takes
float32 inputs and its results are returned as float64 arrays like every other backend's.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fpik_codegen.catalogue import batch_name, catalogue
from fpik_codegen.catalogue import c_header_file as header_file
from fpik_codegen.catalogue import c_source_file as source_file
from fpik_codegen.errors import GeneratedOutputError
from fpik_codegen.manifest import Manifest, read_verified
from fpik_codegen.runtime.cbuild import build_shared_library
from fpik_codegen.runtime.threads import thread_pool, worker_count
from fpik_codegen.settings import Precision

Shapes = tuple[tuple[int, ...], ...]


def output_shapes(points: tuple[str, ...], n: int) -> dict[str, Shapes]:
    """Function name -> shapes of its outputs (without the batch dimensions)."""
    return {f.name: tuple(o.shape for o in f.outputs) for f in catalogue(points, n)}


class CBackend:
    """Calls the batched functions of a compiled ``<name>_kinematics.c``."""

    def __init__(self, library: Path, manifest: Manifest) -> None:
        self.library_path = library
        self.name: str = manifest.name
        self.n = manifest.n_joints
        self.precision = manifest.precision
        single = self.precision is Precision.FLOAT
        real: Any = ctypes.c_float if single else ctypes.c_double
        self.dtype = np.float32 if single else np.float64
        self.parameter_names = tuple(manifest.parameters)
        self._lib = ctypes.CDLL(str(library))
        self._params_type: Any = None
        if self.parameter_names:
            self._params_type = type(
                f"{self.name}_params",
                (ctypes.Structure,),
                {"_fields_": [(p, real) for p in self.parameter_names]},
            )
        points = tuple(p.name for p in manifest.points)
        self._shapes = output_shapes(points, self.n)
        self._functions: dict[str, Any] = {}
        for function in self._shapes:
            symbol = f"{self.name}_{batch_name(function)}"
            try:
                c_function = getattr(self._lib, symbol)
            except AttributeError:
                raise GeneratedOutputError(
                    f"{library}: no symbol {symbol}; regenerate with fpik-gen"
                ) from None
            argtypes: list[Any] = [ctypes.c_size_t, ctypes.c_void_p]
            if self._params_type is not None:
                argtypes.append(ctypes.POINTER(self._params_type))
            argtypes += [ctypes.c_void_p] * len(self._shapes[function])
            c_function.argtypes = argtypes
            c_function.restype = None
            self._functions[function] = c_function

    def call(self, function: str, q: np.ndarray, params: Mapping[str, float]) -> Any:
        c_function = self._functions[function]
        batch = q.shape[:-1]
        flat = np.ascontiguousarray(q.reshape(-1, self.n), dtype=self.dtype)
        count = flat.shape[0]
        shapes = self._shapes[function]
        outputs = [np.empty((count, *shape), dtype=self.dtype) for shape in shapes]
        params_arg: list[Any] = []
        if self._params_type is not None:
            values = self._params_type(*(params[p] for p in self.parameter_names))
            params_arg.append(ctypes.byref(values))
        q_stride = self.n * flat.itemsize
        out_strides = [out[0].nbytes if count else 0 for out in outputs]

        def run(start: int, stop: int) -> None:
            c_function(
                stop - start,
                flat.ctypes.data + start * q_stride,
                *params_arg,
                *(
                    out.ctypes.data + start * stride
                    for out, stride in zip(outputs, out_strides, strict=True)
                ),
            )

        chunks = batch_chunks(count)
        if len(chunks) == 1:
            run(0, count)
        else:  # ctypes releases the GIL: the chunks run on the cores at once
            list(thread_pool().map(lambda bounds: run(*bounds), chunks))
        results = tuple(
            out.reshape(batch + shape).astype(np.float64, copy=False)
            for out, shape in zip(outputs, shapes, strict=True)
        )
        return results if len(results) > 1 else results[0]


#: Batches of at least this many configurations per thread are split across threads.
PARALLEL_MIN = 1 << 15


def batch_chunks(count: int) -> list[tuple[int, int]]:
    """Contiguous ranges covering 0..count, one per thread, each >= PARALLEL_MIN (or just one)."""
    parts = max(1, min(worker_count(), count // PARALLEL_MIN))
    bounds = [count * i // parts for i in range(parts + 1)]
    return list(zip(bounds[:-1], bounds[1:], strict=True))


def c_backend(folder: Path, manifest: Manifest) -> CBackend:
    """Compile (or reuse the cached build of) the C in ``folder`` and bind its functions."""
    name = manifest.name
    sources = {}
    for file_name in (header_file(name), source_file(name)):
        sources[file_name] = read_verified(folder, manifest, file_name)
    library = build_shared_library(f"{name}_kinematics", sources, [source_file(name)])
    return CBackend(library, manifest)

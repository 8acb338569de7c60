"""The CasADi backend of :func:`fpik_codegen.load`: the serialized functions of ``<name>.casadi``.

A batch is evaluated by ``Function.map`` over chunks of up to ``CHUNK`` configurations (building
a map for a million configurations would take seconds; mapped functions are cached per function
and chunk size). CasADi's column-major, horizontally concatenated results are reshaped to the same
(..., rows, cols) arrays the NumPy backend returns.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import casadi
import numpy as np
from numpy.typing import NDArray

from fpik_codegen.catalogue import casadi_codegen_base as codegen_base
from fpik_codegen.catalogue import casadi_serialized_file as serialized_file
from fpik_codegen.errors import GeneratedOutputError
from fpik_codegen.manifest import Manifest, read_verified

#: configurations per call of a mapped function
CHUNK = 8192
#: how many mapped functions (function, chunk size) to keep
MAP_CACHE_SIZE = 16
FloatArray = NDArray[np.float64]


class CasadiBackend:
    """Evaluates the ``casadi.Function`` objects of an arm; inputs (q, p), dense outputs."""

    def __init__(self, functions: Mapping[str, casadi.Function], manifest: Manifest):
        self.functions = dict(functions)
        self.n = manifest.n_joints
        self.parameter_names = tuple(manifest.parameters)
        missing = [f for f in manifest.functions if f not in self.functions]
        if missing:
            raise GeneratedOutputError(
                f"{manifest.name}.casadi lacks {', '.join(missing)}; regenerate with fpik-gen"
            )
        self._maps: OrderedDict[tuple[str, int], casadi.Function] = OrderedDict()

    def _mapped(self, function: str, count: int) -> casadi.Function:
        key = (function, count)
        mapped = self._maps.get(key)
        if mapped is None:
            mapped = self.functions[function].map(count)
            self._maps[key] = mapped
            if len(self._maps) > MAP_CACHE_SIZE:
                self._maps.popitem(last=False)
        else:
            self._maps.move_to_end(key)
        return mapped

    def call(self, function: str, q: FloatArray, params: Mapping[str, float]) -> Any:
        f = self.functions[function]
        batch = q.shape[:-1]
        flat = q.reshape(-1, self.n)
        count = flat.shape[0]
        p = np.array([params[name] for name in self.parameter_names], dtype=np.float64)
        shapes = [(f.size1_out(i), f.size2_out(i)) for i in range(f.n_out())]
        raw = [np.empty((count, rows, cols)) for rows, cols in shapes]
        for start in range(0, count, CHUNK):
            size = min(CHUNK, count - start)
            values = self._mapped(function, size)(flat[start : start + size].T, p)
            if not isinstance(values, (list, tuple)):
                values = [values]
            for out, v, (rows, cols) in zip(raw, values, shapes, strict=True):
                out[start : start + size] = (
                    np.asarray(v.full(), dtype=np.float64)
                    .reshape(rows, size, cols)
                    .transpose(1, 0, 2)
                )
        results = tuple(
            r.reshape(batch + (rows,)) if cols == 1 else r.reshape(batch + (rows, cols))
            for r, (rows, cols) in zip(raw, shapes, strict=True)
        )
        return results if len(results) > 1 else results[0]


def casadi_backend(folder: Path, manifest: Manifest) -> CasadiBackend:
    """Read ``<name>.casadi`` in ``folder`` (checked against the manifest's sha256 first; the
    serialization has no header, so ``<name>_casadi.h`` is read too, to check the manifest's
    content against the hash its header records)."""
    name = serialized_file(manifest.name)
    path = folder / name
    content = read_verified(folder, manifest, name)
    read_verified(folder, manifest, f"{codegen_base(manifest.name)}.h")
    try:
        loaded = casadi.StringDeserializer(content.decode("ascii")).unpack()
    except (RuntimeError, UnicodeDecodeError) as exc:
        raise GeneratedOutputError(f"{path}: not a CasADi serialization ({exc})") from None
    functions = loaded if isinstance(loaded, list) else [loaded]
    n, m = manifest.n_joints, len(manifest.parameters)
    for f in functions:
        sizes = [(f.size1_in(i), f.size2_in(i)) for i in range(f.n_in())]
        if sizes[:1] != [(n, 1)] or (len(sizes) > 1 and sizes[1][0] * sizes[1][1] != m):
            raise GeneratedOutputError(
                f"{path}: function {f.name()} takes inputs of sizes {sizes}, the manifest "
                f"describes {n} joints and {m} parameters; regenerate with fpik-gen"
            )
    return CasadiBackend({f.name(): f for f in functions}, manifest)

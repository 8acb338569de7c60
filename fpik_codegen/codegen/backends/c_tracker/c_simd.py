"""The arm's SIMD vocabulary for the vector packs (:mod:`.c_pack`): the ``<NAME>_FP_SIMD``
switch, the vector and mask types, and the splat, blend, any, sqrt and vector-turn helpers. The C
is static, in ``templates/c/simd.c.jinja`` (pasted once per arm into the batch source); this
module gives it the arm's names, the precision's spellings and the lines that are wrapped to
fit."""

from __future__ import annotations

from dataclasses import dataclass

from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.printers import CPrinter
from fpik_codegen.codegen.wrap import WIDTH, signature

#: Packs track_batch interleaves per thread (``<NAME>_FP_PACKS``).
PACKS = 2


@dataclass(frozen=True)
class SimdNames:
    """What ``templates/c/simd.c.jinja`` fills in: one arm's vector names and its precision's
    spellings (from the printer)."""

    arm: str
    macro: str
    real: str
    vec: str  #: the vector type
    mask: str  #: the mask type (a lane: the signed integer of a real's width)
    inline: str  #: the helpers' storage
    packs: int  #: packs per thread by default
    packed: str  #: the x86 intrinsics' suffix (pd, ps)
    vector: str  #: the x86 vector type's suffix (d, none)
    sqrt: str  #: the scalar square root
    typedefs: tuple[str, ...]  #: the vector and mask types' typedefs, wrapped to fit
    blend: tuple[str, ...]  #: the blend's signature, wrapped to fit
    vturn: CFunctionText  #: the vector turn (:func:`~.c_turn.vector_turn_helper`)


def simd_names(
    arm: str, macro: str, real: str, printer: CPrinter, vturn: CFunctionText
) -> SimdNames:
    """The names and spellings of the arm's SIMD helpers and types."""
    vec, mask = f"{arm}_fp_vec", f"{arm}_fp_mask"
    attribute = f"__attribute__((vector_size({macro}_FP_VEC_BYTES)))"
    spelling = printer.spelling
    return SimdNames(
        arm=arm,
        macro=macro,
        real=real,
        vec=vec,
        mask=mask,
        inline=f"{macro}_FP_INLINE",
        packs=PACKS,
        packed=spelling.packed,
        vector=spelling.vector,
        sqrt=printer.function("sqrt"),
        typedefs=(*_typedef(real, vec, attribute), *_typedef(spelling.lane_int, mask, attribute)),
        blend=tuple(
            signature(
                [f"{mask} m", f"{vec} a", f"{vec} b"], f"{macro}_FP_INLINE {vec} {arm}_fp_blend"
            )
        ),
        vturn=vturn,
    )


def _typedef(base: str, name: str, attribute: str) -> list[str]:
    """``typedef base name attribute;`` on one line, or two where it is wider than WIDTH."""
    one = f"typedef {base} {name} {attribute};"
    return [one] if len(one) <= WIDTH else [f"typedef {base} {name}", f"    {attribute};"]

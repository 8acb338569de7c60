"""The arm's SIMD vocabulary for the vector packs (:mod:`.c_pack`): the ``<NAME>_FP_SIMD``
switch, the vector and mask types, and the splat, blend, any, sqrt and vector-turn helpers."""

from __future__ import annotations

from fpik_codegen.codegen.backends.c_tracker.c_text import CFunctionText
from fpik_codegen.codegen.printers import CPrinter
from fpik_codegen.codegen.wrap import WIDTH, signature

#: Packs track_batch interleaves per thread (``<NAME>_FP_PACKS``).
PACKS = 2


def simd_defines(arm: str, macro: str, real: str, printer: CPrinter) -> list[str]:
    """The arm's ``<NAME>_FP_SIMD`` switch, vector width, vector and mask types (a mask lane is
    the signed integer of a real's width, as comparisons of vectors give)."""
    m = macro
    lane_int = printer.spelling.lane_int
    return [
        "/* track_batch on vectors (GCC/clang vector extensions): <NAME>_FP_PACK trajectories per",
        " * vector, each bit for bit as track; 0 runs the scalar lanes. */",
        f"#ifndef {m}_FP_SIMD",
        "#if defined(__GNUC__) && defined(__AVX__)",
        f"#define {m}_FP_SIMD 1",
        "#else",
        f"#define {m}_FP_SIMD 0",
        "#endif",
        "#endif",
        f"#ifdef {m}_FP_LITERAL_F",
        f"#undef {m}_FP_SIMD",
        f"#define {m}_FP_SIMD 0",
        "#endif",
        f"#if {m}_FP_SIMD",
        "#if defined(__AVX__)",
        f"#define {m}_FP_VEC_BYTES 32",
        "#else",
        f"#define {m}_FP_VEC_BYTES 16",
        "#endif",
        f"#define {m}_FP_PACK ((int)({m}_FP_VEC_BYTES / sizeof({real})))",
        "/* Packs track_batch runs interleaved in one thread. */",
        f"#ifndef {m}_FP_PACKS",
        f"#define {m}_FP_PACKS {PACKS}",
        "#endif",
        "#if defined(__SSE2__)",
        "#include <immintrin.h>",
        "#endif",
        *_typedef(real, f"{arm}_fp_vec", f"__attribute__((vector_size({m}_FP_VEC_BYTES)))"),
        *_typedef(lane_int, f"{arm}_fp_mask", f"__attribute__((vector_size({m}_FP_VEC_BYTES)))"),
        "#endif",
    ]


def _typedef(base: str, name: str, attribute: str) -> list[str]:
    """``typedef base name attribute;`` on one line, or two where it is wider than WIDTH."""
    one = f"typedef {base} {name} {attribute};"
    return [one] if len(one) <= WIDTH else [f"typedef {base} {name}", f"    {attribute};"]


def simd_helpers(
    arm: str, macro: str, real: str, printer: CPrinter, vturn: CFunctionText
) -> list[CFunctionText]:
    """``<arm>_fp_splat``, ``_blend``, ``_any``, ``_sqrt`` and the vector turn, inside
    ``#if <NAME>_FP_SIMD`` (x86 intrinsics where they are one instruction, else lane by lane)."""
    vec, mask, inline = f"{arm}_fp_vec", f"{arm}_fp_mask", f"{macro}_FP_INLINE"
    suffix, x86 = printer.spelling.packed, printer.spelling.vector
    sqrt = printer.function("sqrt")
    splat = CFunctionText(
        ("/* c in every lane (c - 0 is c, -0 included). */",),
        (f"{inline} {vec} {arm}_fp_splat({real} c)",),
        (f"return c - ({vec}){{0}};",),
        before=(f"#if {macro}_FP_SIMD",),
    )
    blend = CFunctionText(
        ("/* Lane by lane: a where m is set, else b. */",),
        tuple(signature([f"{mask} m", f"{vec} a", f"{vec} b"], f"{inline} {vec} {arm}_fp_blend")),
        (f"return ({vec})((m & ({mask})a) | (~m & ({mask})b));",),
    )
    any_lane = CFunctionText(
        ("/* 1 if a lane of m is set. */",),
        (f"{inline} int {arm}_fp_any({mask} m)",),
        (
            f"#if {macro}_FP_VEC_BYTES == 32",
            f"return _mm256_movemask_{suffix}((__m256{x86})m) != 0;",
            "#elif defined(__SSE2__)",
            f"return _mm_movemask_{suffix}((__m128{x86})m) != 0;",
            "#else",
            "int l;",
            f"for (l = 0; l < {macro}_FP_PACK; ++l) {{",
            "    if (m[l]) {",
            "        return 1;",
            "    }",
            "}",
            "return 0;",
            "#endif",
        ),
    )
    root = CFunctionText(
        ("/* The square root of every lane (correctly rounded, as the scalar sqrt). */",),
        (f"{inline} {vec} {arm}_fp_sqrt({vec} v)",),
        (
            f"#if {macro}_FP_VEC_BYTES == 32",
            f"return ({vec})_mm256_sqrt_{suffix}((__m256{x86})v);",
            "#elif defined(__SSE2__)",
            f"return ({vec})_mm_sqrt_{suffix}((__m128{x86})v);",
            "#else",
            f"{vec} out = v;",
            "int l;",
            f"for (l = 0; l < {macro}_FP_PACK; ++l) {{",
            f"    out[l] = {sqrt}(v[l]);",
            "}",
            "return out;",
            "#endif",
        ),
    )
    last = CFunctionText(
        vturn.comment, vturn.signature, vturn.body, vturn.before, (*vturn.after, "#endif")
    )
    return [splat, blend, any_lane, root, last]

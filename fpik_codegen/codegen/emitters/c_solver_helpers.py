"""The arm-level static helpers of the C solver source, shared by every solver of the arm file:
the finiteness and input checks, the report writer, the divergence limit and e_ref."""

from __future__ import annotations

from fpik_codegen.codegen.emitters.c_kinematics import CNames
from fpik_codegen.codegen.emitters.c_text import BODY, CFunctionText, signature, wrap_words
from fpik_codegen.settings import DIVERGENCE_FLOOR, DIVERGENCE_RATIO


def arm_helpers(names: CNames, lit: object, params: str, checks: list[str]) -> list[CFunctionText]:
    """The arm-level static helpers shared by every solver of the file."""
    literal = lit  # a CPrinter.literal
    assert callable(literal)
    arm, real = names.arm, names.real
    sqrt = "sqrtf" if literal(1.0).endswith("f") else "sqrt"
    ok = [
        "isfinite(cfg->A)",
        "isfinite(cfg->D)",
        "isfinite(cfg->tol)",
        f"cfg->tol >= {literal(0.0)}",
        "cfg->max_iter >= 0",
        "(cfg->predictor == 0 || cfg->predictor == 1)",
        "(cfg->clamp == 0 || cfg->clamp == 1)",
    ]
    inputs = []
    if checks:
        inputs += ["if (p != NULL) {"]
        inputs += wrap_words(checks, "    if (!(", "        && ", " && ", ")) {", BODY)
        inputs += ["        return 0;", "    }", "}"]
    inputs += wrap_words(ok, "return ", "    && ", " && ", ";", BODY)
    return [
        CFunctionText(
            (),
            tuple(signature(f"static int {arm}_fp_finite", [f"const {real} *v", "size_t count"])),
            (
                "size_t i;",
                "for (i = 0; i < count; ++i) {",
                "    if (!isfinite(v[i])) {",
                "        return 0;",
                "    }",
                "}",
                "return 1;",
            ),
        ),
        CFunctionText(
            (),
            tuple(
                signature(
                    f"static int {arm}_fp_inputs_ok",
                    [f"const {arm}_fp_config *cfg", *([params.lstrip(", ")] if params else [])],
                )
            ),
            tuple(inputs),
        ),
        CFunctionText(
            ("/* Write report k of reports (if not NULL). */",),
            tuple(
                signature(
                    f"static void {arm}_fp_set_report",
                    [
                        f"{arm}_fp_report *reports",
                        "size_t k",
                        "int iterations",
                        f"{real} error",
                        f"{arm}_fp_status status",
                        "int limited",
                    ],
                )
            ),
            (
                "if (reports != NULL) {",
                "    reports[k].iterations = iterations;",
                "    reports[k].error = error;",
                "    reports[k].status = status;",
                "    reports[k].limited = limited;",
                "}",
            ),
        ),
        CFunctionText(
            (
                "/* Entry `index` of the van der Corput sequence in `base` (a Halton coordinate",
                " * of the restart seeds), in [0, 1). */",
            ),
            tuple(signature(f"static {real} {arm}_fp_halton", ["int gn_index", "int gn_base"])),
            (
                f"{real} gn_value = {literal(0.0)};",
                f"{real} scale = {literal(1.0)} / ({real})gn_base;",
                "while (gn_index > 0) {",
                "    const int gn_digit = gn_index % gn_base;",
                "    gn_index /= gn_base;",
                f"    gn_value += ({real})gn_digit * scale;",
                f"    scale /= ({real})gn_base;",
                "}",
                "return gn_value;",
            ),
        ),
        CFunctionText(
            (
                f"/* The divergence limit {DIVERGENCE_RATIO:g} * max(e_ref, "
                f"{DIVERGENCE_FLOOR:g} m). */",
            ),
            tuple(signature(f"static {real} {arm}_fp_limit", [f"{real} e_ref"])),
            (
                f"return {literal(DIVERGENCE_RATIO)} * (e_ref > {literal(DIVERGENCE_FLOOR)} ? e_ref"
                f" : {literal(DIVERGENCE_FLOOR)});",
            ),
        ),
        CFunctionText(
            (
                "/* e_ref of a trajectory: the larger of the error at q0 (e0) and the largest jump",
                " * between consecutive targets of dim rows (the root of the largest squared jump:",
                " * sqrt is correctly rounded, so monotonic, and this is the largest root). */",
            ),
            tuple(
                signature(
                    f"static {real} {arm}_fp_e_ref",
                    ["size_t steps", f"const {real} *x", "size_t dim", f"{real} e0"],
                )
            ),
            (
                f"{real} largest = {literal(0.0)};",
                f"{real} size;",
                "size_t k;",
                "for (k = 1; k < steps; ++k) {",
                f"    {real} sum = {literal(0.0)};",
                "    size_t i;",
                "    for (i = 0; i < dim; ++i) {",
                f"        const {real} jump = x[k * dim + i] - x[(k - 1) * dim + i];",
                "        sum += jump * jump;",
                "    }",
                "    if (sum > largest) {",
                "        largest = sum;",
                "    }",
                "}",
                f"size = {sqrt}(largest);",
                "return size > e0 ? size : e0;",
            ),
        ),
    ]

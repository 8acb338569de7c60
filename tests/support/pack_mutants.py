"""Mutants of the vector pack: a copy of generated/ur5 with one line of the pack path changed must
fail tests/codegen/test_c_pack.py's lane check, one mutant per decision the pack takes lane by lane.

    python tests/support/pack_mutants.py

Needs a CPU with AVX (the pack path is compiled there). A script, not a test: each mutant is a
fresh build (about 5 s). Prints each mutant and whether the check caught it; exit status 1 if one
was not caught.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import tempfile
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
# a script, not a test: support/ and the pack test are not on its path otherwise
sys.path[:0] = [str(TESTS), str(TESTS / "codegen")]

from test_c_pack import check_every_lane, native_has_avx  # noqa: E402

from support.paths import GENERATED  # noqa: E402

#: (what the mutant breaks, the line as generated, the mutant's line), in ur5_pose's pack
MUTANTS = (
    (
        "a lane stopped early leaves its kinematics stale",
        "        pk->stale = 1;\n    }\n    return ur5_fp_any(accepted);",
        "    }\n    return ur5_fp_any(accepted);",
    ),
    (
        "the refresh counter counts twice",
        "pk->turns\n            + 1.0), pk->turns);\n    pk->live",
        "pk->turns\n            + 2.0), pk->turns);\n    pk->live",
    ),
    ("a large change of the first angle is turned", "        if (e0[l]) {", "        if (0) {"),
    ("a diverged candidate is accepted", "accepted = go & (err <= pk->limit);", "accepted = go;"),
    (
        "one iteration too many",
        "if (pk->it >= cfg->max_iter) {",
        "if (pk->it > cfg->max_iter) {",
    ),
    ("no exact refresh", "    if (refresh[l]) {", "    if (0) {"),
)


def mutant(root: Path, original: str, changed: str) -> None:
    """generated/ copied to root with ur5_solver_batch.c's pack changed and its manifest hash
    updated."""
    shutil.copytree(GENERATED, root)
    source = root / "ur5" / "ur5_solver_batch.c"
    text = source.read_text()
    start = text.index("ur5_pose_pack")
    at = text.index(original, start)
    source.write_text(text[:at] + changed + text[at + len(original) :])
    manifest_path = root / "ur5" / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    for entry in manifest["files"]:
        if entry["name"] == source.name:
            entry["sha256"] = hashlib.sha256(source.read_bytes()).hexdigest()
    manifest_path.write_text(json.dumps(manifest))


def main() -> int:
    if not native_has_avx():
        print("this CPU has no AVX: the pack path is not compiled here")
        return 1
    missed = 0
    for what, original, changed in MUTANTS:
        with tempfile.TemporaryDirectory(prefix="fpik-mutant-") as folder:
            root = Path(folder) / "generated"
            mutant(root, original, changed)
            try:
                check_every_lane("ur5", root)
            except AssertionError:
                print(f"caught: {what}")
            else:
                print(f"NOT CAUGHT: {what}")
                missed += 1
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())

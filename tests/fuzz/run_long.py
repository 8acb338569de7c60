"""The long fuzz run: thousands of hostile arm files and URDFs through ``fpik-gen``, each in its
own forked worker under a memory limit and a time limit, then the API fuzzer at a larger scale.
Prints, per class, how many cases were tried, how many ended cleanly (generated a working folder
or were rejected with one line) and how many failed, with the first failures' details.

    python tests/fuzz/run_long.py [--cases 2200] [--seed 0] [--workers 2] [--compile-every 25]

Exit status 0 if nothing failed. The classes and the oracle are in tests/support/fuzz.py.
"""

from __future__ import annotations

import argparse
import collections
import multiprocessing
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(TESTS))  # a script, not a test: support/ is not on its path otherwise

from support import fuzz  # noqa: E402

MEMORY_MB = 3072


def _init() -> None:
    fuzz.limit_memory(MEMORY_MB)


def run_one(job: tuple[int, str, int, bool, float]) -> fuzz.Outcome:
    index, kind, seed, compile_c, limit = job
    case = fuzz.make_case(kind, random.Random(f"{seed}-{kind}-{index}"))
    with tempfile.TemporaryDirectory(prefix="fpik-fuzz-") as tmp:
        folder = Path(tmp)
        outcome = fuzz.run_cli(case, folder, limit=limit)
        return fuzz.judge(outcome, folder, compile_c=compile_c)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=2200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--compile-every", type=int, default=25, help="compile every k-th output")
    parser.add_argument("--timeout", type=float, default=90.0, help="seconds per case")
    parser.add_argument("--api-scale", type=int, default=10, help="API examples x this")
    parser.add_argument("--skip-api", action="store_true")
    args = parser.parse_args()

    classes = fuzz.CLASSES
    every = args.compile_every
    jobs = [
        (i, classes[i % len(classes)], args.seed, i % every == 0, args.timeout)
        for i in range(args.cases)
    ]
    tried: collections.Counter[str] = collections.Counter()
    outcomes: dict[str, collections.Counter[str]] = collections.defaultdict(collections.Counter)
    failures: list[fuzz.Outcome] = []
    slowest: dict[str, float] = collections.defaultdict(float)
    started = time.perf_counter()
    context = multiprocessing.get_context("fork")
    with context.Pool(args.workers, initializer=_init, maxtasksperchild=40) as pool:
        pending = [(job, pool.apply_async(run_one, (job,))) for job in jobs]
        for done, (job, result) in enumerate(pending, 1):
            kind = job[1]
            tried[kind] += 1
            try:
                outcome = result.get(timeout=args.timeout + 60)
            except multiprocessing.TimeoutError:
                case = fuzz.make_case(kind, random.Random(f"{args.seed}-{kind}-{job[0]}"))
                outcome = fuzz.Outcome(case, "FAIL", "hang (worker did not return)")
            except Exception as exc:  # noqa: BLE001 - a worker killed by the memory limit
                case = fuzz.make_case(kind, random.Random(f"{args.seed}-{kind}-{job[0]}"))
                outcome = fuzz.Outcome(case, "FAIL", f"worker died: {type(exc).__name__}: {exc}")
            outcomes[kind][outcome.status] += 1
            slowest[f"{kind}/{outcome.status}"] = max(
                slowest[f"{kind}/{outcome.status}"], outcome.seconds
            )
            if not outcome.clean:
                failures.append(outcome)
            if done % 200 == 0:
                print(
                    f"  {done}/{len(jobs)} cases, {len(failures)} failed, "
                    f"{time.perf_counter() - started:.0f} s",
                    flush=True,
                )

    print(f"\nfpik-gen: {sum(tried.values())} cases in {time.perf_counter() - started:.0f} s")
    print(
        f"{'class':<14}{'tried':>7}{'clean':>7}{'generated':>11}{'rejected':>10}{'failed':>8}"
        f"{'slowest reject [s]':>20}"
    )
    for kind in fuzz.CLASSES:
        row = outcomes[kind]
        clean = row["generated"] + row["rejected"]
        print(
            f"{kind:<14}{tried[kind]:>7}{clean:>7}{row['generated']:>11}{row['rejected']:>10}"
            f"{row['FAIL']:>8}{slowest[kind + '/rejected']:>20.2f}"
        )
    for outcome in failures[:20]:
        print(
            f"\nFAIL {outcome.case.kind}: {outcome.detail}\n  note: {outcome.case.note}\n"
            f"  {outcome.case.text[:400]!r}"
        )

    api_failed = 0
    if not args.skip_api:
        env = {**os.environ, "FPIK_FUZZ_SCALE": str(args.api_scale)}
        test = str(Path(__file__).with_name("test_fuzz_api.py"))
        api_run = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", test],
            env=env,
            capture_output=True,
            text=True,
            check=False,
            cwd=TESTS.parent,
        )
        summary = api_run.stdout.strip().splitlines()[-1] if api_run.stdout.strip() else ""
        print(f"\nAPI fuzzer (test_fuzz_api.py, examples x{args.api_scale}): {summary}")
        if api_run.returncode != 0:
            api_failed = 1
            print(api_run.stdout[-4000:])
    return 1 if failures or api_failed else 0


if __name__ == "__main__":
    sys.exit(main())

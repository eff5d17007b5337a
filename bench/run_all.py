"""Run every benchmark of ``bench/`` in turn, each in its own process, and print one summary table.

    make bench                                   # all of them (tens of minutes on 2 cores)
    .venv/bin/python bench/run_all.py --quick    # every benchmark's --quick variant (where it has one)
    .venv/bin/python bench/run_all.py --only bench_msf,bench_simulate

Each benchmark prints its own tables and ratios against baselines measured in the same run; this script
only sequences them (never two at once: they would share the 2 cores and skew each other's ratios) and
reports each one's exit status and wall time. ``reproduce_paper.py`` is not a benchmark and is not run.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def benchmarks() -> list[Path]:
    return sorted(HERE.glob("bench_*.py"))


def _has_quick(script: Path) -> bool:
    return "--quick" in script.read_text()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="pass --quick to the benchmarks that take it")
    ap.add_argument("--only", default=None, help="comma-separated script stems (default: every bench_*.py)")
    args = ap.parse_args(argv)
    scripts = benchmarks()
    if args.only:
        wanted = {s.strip() for s in args.only.split(",") if s.strip()}
        unknown = wanted - {s.stem for s in scripts}
        if unknown:
            ap.error(f"unknown benchmark(s): {', '.join(sorted(unknown))}; have {', '.join(s.stem for s in scripts)}")
        scripts = [s for s in scripts if s.stem in wanted]
    rows = []
    for script in scripts:
        cmd = [sys.executable, str(script)] + (["--quick"] if args.quick and _has_quick(script) else [])
        print(f"\n===== {script.name}: {' '.join(cmd[1:])}", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call(cmd, cwd=HERE.parent)
        rows.append((script.name, rc, time.perf_counter() - t0))
    print("\n| benchmark | exit | wall (s) |\n|---|---|---|")
    for name, rc, wall in rows:
        print(f"| {name} | {rc} | {wall:.1f} |")
    return max((rc for _, rc, _ in rows), default=0)


if __name__ == "__main__":
    sys.exit(main())

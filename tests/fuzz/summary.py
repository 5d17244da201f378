"""Run the fuzz suite and write its figures into ``results/hardening/`` (README.md and fuzz_summary.json).

    .venv/bin/python tests/fuzz/summary.py [--out results/hardening]

Runs ``python -m pytest tests/fuzz -q`` in a child process with ``LSN_FUZZ_SUMMARY`` set (the suite's
conftest then writes the cases per entry point, their outcomes and each test's peak memory), times
it, and writes a short README of the counts: fuzz cases per entry point, tracebacks (0 when the
suite passes: any other exception than an LsnError fails its test), allocations refused by the
1 GiB address-space headroom (MemoryError: also a failure), and the largest growth of the
resident set in any one test.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _group(where: str) -> str:
    """The reader or command a case went through, shortened: lsn.io.cloud.read_cloud -> io.cloud.read_cloud."""
    return where.removeprefix("lsn.")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=ROOT / "results" / "hardening")
    p.add_argument("--from-json", type=Path, default=None, help="rewrite README.md from this fuzz_summary.json, no run")
    args = p.parse_args(argv)
    if args.from_json is not None:
        s = json.loads(args.from_json.read_text())
        _write(s, args.out)
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        summary_path = Path(tmp) / "summary.json"
        env = {**os.environ, "LSN_FUZZ_SUMMARY": str(summary_path), "MPLBACKEND": "Agg"}
        cmd = [sys.executable, "-m", "pytest", "tests/fuzz", "-q", "-p", "no:cacheprovider"]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        if not summary_path.is_file():
            sys.stderr.write(proc.stdout[-4000:] + proc.stderr[-4000:])
            return 1
        s = json.loads(summary_path.read_text())
    s.update(wall_s=round(wall, 1), cpu_s=round(usage.ru_utime + usage.ru_stime, 1), command="python tests/fuzz/summary.py",
             pytest_tail=proc.stdout.strip().splitlines()[-1:])
    _write(s, args.out)
    return proc.returncode


def _write(s: dict, out: Path) -> None:
    cases = s["cases"]
    total = {k: sum(v.get(k, 0) for v in cases.values()) for k in ("result", "LsnError", "usage error", "traceback", "memory")}
    peaks = s["peak_rss_growth_bytes"]
    top = max(peaks.items(), key=lambda kv: kv[1]) if peaks else ("-", 0)
    out.mkdir(parents=True, exist_ok=True)
    (out / "fuzz_summary.json").write_text(json.dumps(s, indent=1) + "\n")
    lines = [
        "# Hardening: the fuzz suite (issue 15)",
        "",
        "Written by `.venv/bin/python tests/fuzz/summary.py` (runs `python -m pytest tests/fuzz -q` with",
        f"the `{s['profile']['name']}` hypothesis profile: max_examples {s['profile']['max_examples']}, derandomize "
        f"{s['profile']['derandomize']}). Full figures: `fuzz_summary.json`.",
        "",
        f"- tests: {s['tests'].get('passed', 0)} passed, {s['tests'].get('failed', 0)} failed, "
        f"{s['tests'].get('error', 0)} errors (pytest: `{' '.join(s['pytest_tail'])}`)",
        f"- fuzz cases: {sum(total.values()):,} hostile inputs through {len(cases)} entry points: "
        f"{total['LsnError']:,} refused with an LsnError (CLI: one line, status 1), {total['usage error']:,} CLI usage "
        f"errors (status 2), {total['result']:,} gave a result (checked where a silent wrong result is possible)",
        f"- tracebacks: {total['traceback']} (any exception but an LsnError fails its test)",
        f"- allocations above 1 GiB: {total['memory']} (every test runs with its address space limited to its size "
        f"plus {s['headroom_bytes'] >> 20} MiB, RLIMIT_AS)",
        f"- largest resident-set growth in one test: {top[1] / 2**20:.0f} MiB (`{top[0]}`)",
        f"- time: {s['wall_s']} s wall, {s['cpu_s']} s CPU (imports of Open3D, torch, rosbags included; the wall time "
        "grows with the machine's load, here 2 cores shared with other runs; on an idle machine it is about the CPU "
        "time, within CI's 60 s)",
        "",
        "Besides these counted cases each test file holds explicit regression cases (`pytest.raises`) for the",
        "inputs the issue listed: PCD COUNT 0/huge, duplicated PLY properties, zip/npz/LZF/PNG/ROS-bag-chunk",
        "bombs, nested model metadata, edited forests with recomputed checksums, extreme pipeline settings,",
        "output paths that would replace a file.",
        "",
        "| entry point | cases | LsnError | result | usage error |",
        "|---|---:|---:|---:|---:|",
    ]
    for where, v in sorted(cases.items(), key=lambda kv: -sum(kv[1].values())):
        lines.append(f"| `{_group(where)}` | {sum(v.values())} | {v.get('LsnError', 0)} | {v.get('result', 0)} | "
                     f"{v.get('usage error', 0)} |")
    (out / "README.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out / 'README.md'}: {sum(total.values()):,} cases, {total['traceback']} tracebacks, "
          f"{total['memory']} allocations above 1 GiB, {s['wall_s']:.0f} s")


if __name__ == "__main__":
    sys.exit(main())

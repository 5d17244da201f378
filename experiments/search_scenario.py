"""The search scenario (the LSN paper's Objective 3, Table 2), in a simulated apartment.

Ten runs; each draws a flat (lsn.sim.rooms.make_apartment: living room, kitchen, hall, bedroom,
study) with five people at random positions, three standing and two sitting (a blocked
position moves next to it), and a random order of the rooms. A robot carries the Kinect at
1.15 m along lsn.sim.rooms.apartment_route through the rooms' viewpoints at 0.5 m/s, sweeping
60 degrees left and right at each viewpoint (lsn.sim.motion.SensorPath); a frame every
``--frame-step`` s is detected with the shipped model. Detections are fused in the world
frame (within 0.5 m); a fused detection seen in at least ``--min-hits`` frames is a found
person; found people are matched to the five by Hungarian assignment within 0.6 m. A person
found more than once counts once (the extra fused detections near a person are counted as
duplicates, not false positives).

Writes results/search_scenario/ (or --out): table2.csv (per run, plus the totals), paper_table2.csv,
summary.json, config.json, table2.png.

    lsn experiment search_scenario [--jobs 2] [--quick]
    lsn plot results/search_scenario
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from lsn.studies import rgbd
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_json, write_run_config
from lsn.studies.runner import StudyRunner, add_arguments

COLUMNS = ("tp_standing", "tp_sitting", "fn_standing", "fn_sitting", "fp")


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="lsn experiment search_scenario", description=__doc__.splitlines()[0])
    add_arguments(p)
    p.add_argument("--runs", type=int, default=None, help="runs (full 10, quick 1)")
    p.add_argument("--frame-step", type=float, default=None, help="seconds between frames (full 1.5, quick 6)")
    p.add_argument("--min-hits", type=int, default=2, help="frames a fused detection needs to count as a person")
    p.add_argument("--camera-height", type=float, default=1.15, help="sensor height on the robot (m)")
    p.add_argument("--model", type=str, default="", help="model file (default: the shipped model)")
    p.add_argument("--sensor", choices=tuple(rgbd.SENSORS), default="kinect_v1",
                   help="simulated depth sensor: the Kinect v1 model or the realistic one (literature noise, "
                        "projector shadows)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    runs = args.runs or (1 if args.quick else 10)
    step = args.frame_step or (6.0 if args.quick else 1.5)
    min_hits = 1 if args.quick else args.min_hits
    out = Path(args.out) if args.out else results_root() / "search_scenario"
    t0 = time.perf_counter()
    with StudyRunner.from_args(args) as runner:
        rows = runner.map(rgbd.search_run, [(r, args.seed, step, min_hits, 0.6, args.camera_height, args.model,
                                                           args.sensor)
                                            for r in range(runs)], desc="runs")
    elapsed = time.perf_counter() - t0
    for r in rows:
        r["run"] += 1
    total = {"run": "total", **{k: sum(r[k] for r in rows) for k in (*COLUMNS, "duplicates", "frames", "raw_detections",
                                                                       "n_standing", "n_sitting")}}
    write_csv(out / "table2.csv", [{k: r[k] for k in ("run", *COLUMNS, "duplicates", "frames", "raw_detections",
                                                       "n_standing", "n_sitting")} for r in rows] + [total])
    paper = [dict(zip(("run", *COLUMNS), (i + 1, *v))) for i, v in enumerate(rgbd.PAPER_TABLE2)]
    write_csv(out / "paper_table2.csv", paper)
    write_json(out / "summary.json", {
        "ours": {k: total[k] for k in COLUMNS}, "paper": {k: sum(p[k] for p in paper) for k in COLUMNS},
        "ours_standing_found_pct": 100.0 * total["tp_standing"] / max(total["n_standing"], 1),
        "ours_sitting_found_pct": 100.0 * total["tp_sitting"] / max(total["n_sitting"], 1),
        "paper_standing_found_pct": 100.0 * sum(p["tp_standing"] for p in paper) / 30,
        "paper_sitting_found_pct": 100.0 * sum(p["tp_sitting"] for p in paper) / 20,
        "runs_finding_at_least_two_standing": int(sum(r["tp_standing"] >= 2 for r in rows)),
        "fp_per_run": total["fp"] / max(runs, 1), "seconds": round(elapsed, 1)})
    write_run_config(out, {"study": "search_scenario", "quick": args.quick, "runs": runs, "frame_step_s": step,
                           "min_hits": min_hits, "match_radius_m": 0.6, "fuse_radius_m": 0.5,
                           "camera_height_m": args.camera_height, "sweep_deg": 60, "speed_m_s": 0.5,
                           "seed": args.seed, "model": args.model or "lsn/models/rgbd_default.npz",
                           "sensor": args.sensor,
                           "jobs": args.jobs, "backend": args.backend})
    plot(out)
    return 0


def plot(results_dir: Path) -> list[Path]:
    """Redraw table2.png (per-run TP/FN/FP, ours beside the paper's) from the CSVs."""
    plt = pyplot()

    results_dir = Path(results_dir)
    ours = [r for r in read_csv(results_dir / "table2.csv") if r["run"] != "total"]
    paper = read_csv(results_dir / "paper_table2.csv")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, rows, title in ((axes[0], ours, "lsn (simulated apartment)"), (axes[1], paper, "paper (Care-O-bot 3)")):
        x = np.arange(len(rows))
        bottom = np.zeros(len(rows))
        for k, colour in zip(COLUMNS, ("tab:green", "tab:olive", "tab:red", "tab:orange", "tab:gray")):
            v = np.array([float(r[k]) for r in rows])
            ax.bar(x, v, bottom=bottom, color=colour, label=k.replace("_", " ").upper().replace("STANDING", "standing")
                   .replace("SITTING", "sitting"))
            bottom += v
        ax.set_xticks(x, [r["run"] for r in rows])
        ax.set_xlabel("run")
        ax.set_title(title)
    axes[0].set_ylabel("people / false positives")
    axes[1].legend(fontsize=7)
    path = save_figure(fig, results_dir / "table2.png")
    return [path]


if __name__ == "__main__":
    raise SystemExit(main())

"""People tracking (issue 14): CLEAR-MOT of the tracks of the three detectors, simulated and on the benchmark bag.

* ``person_following_outdoor_1.bag.zip`` (leg_tracker_benchmarks): the shipped laser detector
  alone, and its people tracked (lsn.tracking) with the static rule off (the bag has no
  odometry and the robot follows the person: nothing stands still in the laser frame) and,
  for comparison, on; scored in the annotated scans, CLEAR-MOT at 0.75 m.
* simulated sequences (lsn.studies.tracking): laser, fixed RGB-D camera and four-sensor voxel
  rig, people walking / crossing / standing, a coat stand and a chair in view all the time.
* the six positive leg_tracker bags (the walkers' legs labelled, a still scanner): tracks of the people the
  tracker reads by default (person score >= 0.1) and of the detector's own (>= 0.5), per bag and pooled
  (the laser model was trained on these bags: the detector's part is optimistic).
* the people-free ``negative_2.bag`` (a robot driving through a lab, three scanners): false tracks a scan,
  as ``lsn track laser`` runs a bag without odometry and with the static map on.
* speed: the tracker alone for 10 people, and ``lsn track laser`` end to end on the bag.

Writes results/tracking/ (or --out): benchmark_bag.csv, positive_bags.csv, negative_bag.csv, sim_sequences.csv,
sim_summary.csv, speed.json, config.json, mota.png; with --scanners only scanners.csv, scanners_summary.csv.

    python experiments/tracking.py            # the default preset (1, 4, 8 people per scenario)
    python experiments/tracking.py --quick    # one short sequence per sensor, 600 scans of the bag (the test)
    python experiments/tracking.py --scanners # only the laser sequences, once per scanner preset
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import time
from pathlib import Path

from lsn.config import to_dict
from lsn.laser.data import LEG_TRACKER_DIR, POSITIVE_BAGS
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_json, write_run_config
from lsn.studies.tracking import (
    TrackingStudyConfig,
    benchmark_bag,
    detect_sequence,
    detectors,
    evaluate,
    negative_bag,
    positive_bags,
    run_sequence,
    summarise,
)
from lsn.tracking.people import PeopleTrackingConfig
from lsn.tracking.recording import laser_tracking_config, laser_tracking_detector

logger = logging.getLogger("tracking")

PRESETS = {
    "default": TrackingStudyConfig(n_people=(1, 4, 8)),
    "quick": TrackingStudyConfig(scenarios=("crossing",), n_people=(2,), laser_seconds=6.0, rgbd_seconds=1.5,
                                 voxel_seconds=1.6),
}


def run(out: Path, preset: str) -> dict:
    from lsn.cli.bench_track import laser_scans_per_s, tracker_ms
    from lsn.data import data_dir

    cfg = PRESETS[preset]
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    # The benchmark bag.
    bag_rows = []
    bag = data_dir().joinpath("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")
    if bag.exists():
        configs = {"tracker, static rule off (no odometry)": laser_tracking_config(True),
                   "tracker, static rule on in the laser frame": PeopleTrackingConfig()}
        bag_rows = benchmark_bag(configs, max_scans=600 if preset == "quick" else None)
        write_csv(out / "benchmark_bag.csv", bag_rows)
    else:
        logger.warning("%s not found: the benchmark bag is skipped", bag)
    # The positive leg_tracker bags (a still scanner: the static map on), the people the tracker reads by default
    # and the detector's own people alone.
    if data_dir().joinpath(*LEG_TRACKER_DIR).is_dir():
        shipped = detectors("laser")[0]
        laser = PeopleTrackingConfig.for_sensor("laser")
        runs = {"tracker (lsn track laser --static-sensor)": (laser_tracking_detector(shipped), laser),
                "tracker, people of person score >= 0.5 only": (laser_tracking_detector(shipped, 0.5), laser)}
        pos_rows = positive_bags(runs, bags=POSITIVE_BAGS[:2] if preset == "quick" else POSITIVE_BAGS)
        write_csv(out / "positive_bags.csv", pos_rows)
        # The people-free bag: a driving robot without odometry (the tracker as `lsn track laser` runs such a
        # bag) and, for comparison, with the static map on as for a still scanner.
        reader = laser_tracking_detector(shipped)
        neg = {"tracker (lsn track laser, no odometry)": (reader, laser_tracking_config(True, laser)),
               "tracker, static map on": (reader, laser)}
        write_csv(out / "negative_bag.csv", negative_bag(neg, max_scans=150 if preset == "quick" else None))
    # Simulated sequences.
    rows = simulate(cfg)
    write_csv(out / "sim_sequences.csv", rows)
    summary = [{"sensor": s, **summarise([r for r in rows if r["sensor"] == s])} for s in cfg.sensors]
    write_csv(out / "sim_summary.csv", summary)
    # Speed.
    speed = {"tracker": tracker_ms(10, 500 if preset == "quick" else 2000)}
    if bag.exists():
        speed["track_laser"] = laser_scans_per_s(bag, "/scan_base2")
    write_json(out / "speed.json", speed)
    write_run_config(out, {"preset": preset, "study": to_dict(dataclasses.replace(cfg)),
                           "tracking": {s: to_dict(cfg.tracking_for(s)) for s in cfg.sensors},
                           "seconds": time.perf_counter() - t0})
    plot(out)
    return {"bag": bag_rows, "sequences": rows, "summary": summary, "speed": speed}


def simulate(cfg: TrackingStudyConfig) -> list[dict]:
    """One row per simulated sequence of ``cfg`` (seeds from ``cfg.seed + 1`` on, in sensor, scenario, people order)."""
    rows = []
    seed = cfg.seed
    for sensor in cfg.sensors:
        dets = detectors(sensor)
        for scenario in cfg.scenarios:
            for n in cfg.n_people:
                seed += 1
                t1 = time.perf_counter()
                seq, detect_s = detect_sequence(sensor, scenario, n, cfg, seed, dets)
                row = evaluate(seq, run_sequence(seq, cfg.tracking_for(sensor)), detect_s)
                row.update(scenario=scenario, people=n, seed=seed, seconds=time.perf_counter() - t1)
                rows.append(row)
                logger.info("%s: MOTA %.3f, %d switches, %d FP, %d misses (%.0f s)", seq.name, row["mota"],
                            row["id_switches"], row["false_positives"], row["misses"], row["seconds"])
    return rows


SCANNERS = ("leg_tracker", "sick_lms1xx", "sick_tim", "hokuyo_utm30lx", "hokuyo_urg04lx", "rplidar_a")
"""The scanner presets of ``--scanners`` (those of the laser detector's training, ``results/laser_real``)."""


def run_scanners(out: Path, preset: str) -> list[dict]:
    """The laser sequences of ``preset`` once per scanner preset (the same rooms, paths and seeds for each):
    scanners.csv (a row a sequence) and scanners_summary.csv (a row a scanner); the other files are left alone."""
    base = PRESETS[preset]
    rows, summary = [], []
    for scanner in SCANNERS:
        cfg = dataclasses.replace(base, sensors=("laser",), laser_scanner=scanner)
        got = [{"scanner": scanner, **r} for r in simulate(cfg)]
        rows += got
        summary.append({"scanner": scanner, **summarise(got)})
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "scanners.csv", rows)
    write_csv(out / "scanners_summary.csv", summary)
    return summary


def plot(results_dir: Path) -> list[Path]:
    plt = pyplot()
    rows = read_csv(Path(results_dir) / "sim_sequences.csv")
    fig, ax = plt.subplots(figsize=(6, 4))
    sensors = list(dict.fromkeys(r["sensor"] for r in rows))
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    for s in sensors:
        for sc, marker in zip(scenarios, "os^"):
            sel = [r for r in rows if r["sensor"] == s and r["scenario"] == sc]
            ax.plot([int(r["people"]) for r in sel], [float(r["mota"]) for r in sel], marker=marker, ls="-",
                    label=f"{s} {sc}", color={"laser": "tab:blue", "rgbd": "tab:orange", "voxel": "tab:green"}.get(s))
    ax.axhline(0.85, color="0.5", ls=":", lw=1)
    ax.set_xlabel("people in the sequence")
    ax.set_ylabel("MOTA (0.75 m)")
    ax.set_ylim(min(0.0, ax.get_ylim()[0]), 1.02)
    ax.legend(fontsize=7, ncol=3)
    ax.set_title("tracking in simulation")
    return [save_figure(fig, Path(results_dir) / "mota.png")]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="one short crossing sequence per sensor and 600 bag scans")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/tracking)")
    p.add_argument("--scanners", action="store_true", help="only the simulated laser sequences, once per scanner "
                   "preset (scanners.csv, scanners_summary.csv)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    out, preset = args.out or results_root() / "tracking", "quick" if args.quick else "default"
    if args.scanners:
        run_scanners(out, preset)
    else:
        run(out, preset)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

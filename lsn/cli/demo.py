"""``lsn demo``: simulate an office with three people, find them with the RGB-D detector, draw it.

Needs nothing from outside the repository: the simulator renders the Kinect v1 frame
and the detector uses the model that ships with the package.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from lsn.cli import Command, non_negative_int
from lsn.errors import DataFileError


def run_demo(out_dir: Path, *, seed: int = 0, overwrite: bool = False) -> dict:
    """Simulate, detect, match against the truth, and write ``demo.png`` and ``detections.json``.

    Returns the summary that is written to ``detections.json``.
    """
    import numpy as np  # lazy: keeps lsn --help fast

    from lsn.cli.bench_rgbd import simulated_frame
    from lsn.eval import match_positions
    from lsn.geometry import KINECT_V1
    from lsn.rgbd.detector import DEFAULT_MODEL, SurfaceNormalDetector
    from lsn.rgbd.display import DetectionDisplay
    from lsn.studies.experiment import pyplot

    plt = pyplot()

    from lsn.cli.output import check_file, check_folder

    out_dir = Path(out_dir)
    targets = [out_dir / "demo.png", out_dir / "detections.json"]
    existing = [p for p in targets if p.exists()]
    if existing and not overwrite:
        raise DataFileError(f"{existing[0]} exists; pass --overwrite to replace the demo's output")
    check_folder(out_dir, overwrite=True)  # a folder that can be written (other files in it stay)
    for target in targets:
        check_file(target, overwrite=True)
    out_dir.mkdir(parents=True, exist_ok=True)

    frame, description = simulated_frame(seed)  # 640x480 Kinect v1 view of an office with three people
    detector = SurfaceNormalDetector.load(DEFAULT_MODEL)
    # The camera's pose on the robot (sensor -> floor) is known, as on a robot with a calibrated mount;
    # `lsn detect rgbd --floor auto` shows the automatic floor estimate instead.
    people = detector.detect(frame.points, pose=frame.pose, return_clusters=True)

    # Compare with the simulator's truth on the floor (world frame).
    det_world = np.array([frame.pose[:3, :3] @ p.position + frame.pose[:3, 3] for p in people]).reshape(-1, 3)
    truth = np.array([p.position for p in frame.people], dtype=np.float64).reshape(-1, 3)
    match = match_positions(det_world[:, :2], truth[:, :2], 0.5)

    fig = plt.figure(figsize=(17, 5.2))
    ax_img = fig.add_subplot(1, 3, 1)
    depth = frame.depth()
    ax_img.imshow(depth, cmap="viridis", vmin=0.5, vmax=5.0)
    ax_img.set_title("simulated Kinect v1 depth (m)")
    ax_img.axis("off")
    for p in people:  # the person's box, projected into the image
        corners = np.array([[x, y, z] for x in (p.box_min[0], p.box_max[0]) for y in (p.box_min[1], p.box_max[1])
                            for z in (p.box_min[2], p.box_max[2])])
        u, v, _ = KINECT_V1.project(np.column_stack([corners[:, :2], np.maximum(corners[:, 2], 0.1)]))
        ax_img.add_patch(plt.Rectangle((u.min(), v.min()), u.max() - u.min(), v.max() - v.min(),
                                       fill=False, ec="red", lw=1.5))
        ax_img.text(u.min(), v.min() - 4, f"{p.score:.2f}", color="red", fontsize=8)
    display = DetectionDisplay.from_detector(detector, frame.points, people, pose=frame.pose)
    display.plot(axes=(fig.add_subplot(1, 3, 2), fig.add_subplot(1, 3, 3)))
    fig.suptitle(f"lsn demo: {len(people)} people found, {match.n_true_positives} of {len(truth)} "
                 f"true people matched within 0.5 m")
    fig.tight_layout()
    fig.savefig(targets[0], dpi=100)
    plt.close(fig)

    summary = {
        "scene": description,
        "people": [p.to_json() for p in people],
        "truth_world_xy": truth[:, :2].round(3).tolist(),
        "detections_world_xy": det_world[:, :2].round(3).tolist(),
        "matched": match.n_true_positives,
        "false_positives": match.n_false_positives,
        "missed": match.n_false_negatives,
        "timings_ms": {k: round(v, 2) for k, v in detector.timings_.items()},
    }
    targets[1].write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary


def _args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("demo_out"), help="folder for demo.png and detections.json")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the simulated office")
    p.add_argument("--overwrite", action="store_true", help="replace an earlier demo's output")


def _run(args: argparse.Namespace) -> int:
    s = run_demo(args.out, seed=args.seed, overwrite=args.overwrite)
    print(f"{s['scene']}")
    print(f"found {len(s['people'])} people; {s['matched']} of {len(s['truth_world_xy'])} true people matched "
          f"within 0.5 m, {s['false_positives']} false positives")
    for p, xy in zip(s["people"], s["detections_world_xy"]):
        print(f"  person at x={xy[0]:.2f} y={xy[1]:.2f} m (room), height {p['height']:.2f} m, "
              f"score {p['score']:.2f}, {p['n_clusters']} clusters")
    total = s["timings_ms"]["total"]  # the detector's own end-to-end time, as in detections.json
    print(f"detection took {total:.0f} ms; wrote {args.out / 'demo.png'} and {args.out / 'detections.json'}")
    return 0


COMMANDS = [Command("demo", None, "simulate an office with three people, find them, and draw the result", _args, _run)]

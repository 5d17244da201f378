"""How stable "nobody here" is on the real people-free Kinect clouds (issue 12, item 7).

The shipped RGB-D detector gives nobody in the four real people-free clouds of ``rgbd/pcl`` with
the floor found in each cloud. A user's frame never has exactly that floor (a fit over other points
tilts it by tenths of a degree, where the camera stands sets the phase of the 3 cm voxel grid), and
another camera may have fewer pixels. This study looks at each cloud ``--poses`` times with its floor
perturbed (:func:`lsn.studies.rgbd_composite.jittered_empty_frames`: tilt N(0, 0.3 deg) about each
horizontal axis, height N(0, 1 cm), horizontal shift U(0, 3 cm)) at full resolution, at half (320x240,
every 2nd row and column, two pixel phases) and at a third (213x160), and counts the false people.
The first row of each cloud, its own floor unperturbed at full resolution, is what
``tests/rgbd/test_rgbd_presets_real.py`` checks (0).

Writes results/rgbd_empty_robustness/ (or --out): robustness.csv (per cloud and resolution: frames,
frames with a false person, false people a frame), config.json.

    python experiments/rgbd_empty_robustness.py             # 20 poses a cloud and resolution (about 40 s)
    python experiments/rgbd_empty_robustness.py --quick     # 2 poses, office1 only (the test)
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

from lsn.rgbd.detector import DEFAULT_MODEL, SurfaceNormalDetector
from lsn.studies.experiment import results_root, write_csv, write_run_config
from lsn.studies.rgbd_composite import empty_frames, jittered_empty_frames, load_backgrounds
from lsn.studies.rgbd_evaluation import detect_frame

logger = logging.getLogger("rgbd_empty_robustness")

#: (label, stride, pixel offset) of the resolutions looked at.
RESOLUTIONS = (("640x480", 1, 0), ("320x240 (phase 0)", 2, 0), ("320x240 (phase 1)", 2, 1), ("213x160", 3, 0))
JITTER = {"tilt_deg": 0.3, "height": 0.01, "shift": 0.03}


def _score(det: SurfaceNormalDetector, frames: list) -> tuple[int, int]:
    """Frames with a false person, false people (every detection is one: nobody is there)."""
    counts = [len(detect_frame(det, f.frame, "known")[0]) for f in frames]
    return sum(c > 0 for c in counts), sum(counts)


def run(out: Path, quick: bool, poses: int, seed: int, model: Path) -> list[dict]:
    t0 = time.perf_counter()
    det = SurfaceNormalDetector.load(model)
    backgrounds = load_backgrounds(["office"] if quick else ["office", "desk"])
    rows = []
    for b in backgrounds:
        own = _score(det, empty_frames([b]))
        rows.append({"cloud": b.name, "resolution": "640x480", "floor": "its own, as found", "frames": 1,
                     "frames_with_false_people": own[0], "false_people": own[1], "false_people_per_frame": float(own[1])})
        for k, (label, stride, offset) in enumerate(RESOLUTIONS):
            frames = jittered_empty_frames([b], poses, stride=stride, offset=offset, seed=seed + k, **JITTER)
            hit, n = _score(det, frames)
            rows.append({"cloud": b.name, "resolution": label, "floor": "perturbed", "frames": len(frames),
                         "frames_with_false_people": hit, "false_people": n, "false_people_per_frame": n / len(frames)})
            logger.info("%s %s: %d of %d frames with a false person, %d false people", b.name, label, hit,
                        len(frames), n)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "robustness.csv", rows)
    write_run_config(out, {"study": "rgbd_empty_robustness", "quick": quick, "poses": poses, "seed": seed,
                           "model": model.name, "jitter": JITTER, "resolutions": [list(r) for r in RESOLUTIONS],
                           "clouds": [b.name for b in backgrounds], "seconds": time.perf_counter() - t0})
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="lsn experiment rgbd_empty_robustness", description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="2 poses, office1 only")
    p.add_argument("--poses", type=int, default=None, help="perturbed floors a cloud and resolution (default 20)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--model", type=Path, default=DEFAULT_MODEL, help="RGB-D model file (default: the shipped one)")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/rgbd_empty_robustness)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    poses = args.poses or (2 if args.quick else 20)
    run(args.out or results_root() / "rgbd_empty_robustness", args.quick, poses, args.seed, args.model)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The voxel CNN on the real flattened images (section 2.3 of the paper).

Two image sets of ``voxel/dybedal``: the paper's indoor first set (``indoor_first_set.txt``,
3,061 images; the paper reached 95.75 % validation accuracy) and the whole indoor +
outdoor set (11,520 images). Each is split 60 / 30 / 10 (train / validation / test,
stratified, seeded). Two networks: the paper's preset (224x224x3 stretched input) and
the native-size one (48x48x1). For each: accuracy and confusion matrix on validation and
test, per-epoch validation accuracy, training time (CPU).

Writes results/voxel_real_images/ (or --out): results.json, summary.csv, config.json,
val_accuracy.png.

    python experiments/voxel_real_images.py            # the full study (about an hour of CPU)
    python experiments/voxel_real_images.py --quick    # a few hundred images, 1 epoch (the test)
"""

from __future__ import annotations

import argparse
import csv
import json
import logging
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from lsn import __version__
from lsn.config import to_dict
from lsn.data import cache_dir, data_path
from lsn.studies.experiment import pyplot, save_figure
from lsn.voxel.cnn import PRESETS, VoxelImageClassifier, checkpoint_history
from lsn.voxel.training import evaluate, list_names, read_labelled_images, read_name_list, split_indices

logger = logging.getLogger("voxel_real_images")

# Fixed-epoch runs (--patience 0, the cosine schedule): epochs chosen from the CPU cost measured on
# this machine (2 shared cores): the paper network costs about 46 ms per training image, the native
# one under 1 ms.
FULL_EPOCHS = {("indoor", "paper"): 6, ("indoor", "native"): 20, ("all", "paper"): 2, ("all", "native"): 15}
MAX_EPOCHS = 100  # the paper's epoch count, the bound of a run to convergence
PATIENCE = 5
LR_PATIENCE = 2


def checkpoint_path(set_name: str, preset: str, seed: int, quick: bool) -> Path:
    """Where the per-epoch checkpoint of one run lives (``<lsn cache>/voxel_real_images/``)."""
    return cache_dir() / "voxel_real_images" / f"{set_name}_{preset}_seed{seed}{'_quick' if quick else ''}.pt"


def train_one(set_name: str, preset: str, seed: int, quick: bool, threads: int, n_epochs: int, patience: int,
              use_checkpoint: bool) -> tuple[dict, dict]:
    """Train and evaluate one (set, preset) run; returns its record and its config."""
    root = data_path("voxel", "dybedal")
    names, labels = list_names(root, read_name_list(root / "indoor_first_set.txt") if set_name == "indoor" else None)
    if quick:  # a stratified few hundred images
        keep = split_indices(labels, [0.06, 0.94] if set_name == "indoor" else [0.016, 0.984], seed)[0]
        names = [names[i] for i in keep]
    data = read_labelled_images(root, names)
    train_i, val_i, test_i = split_indices(data.labels, [0.6, 0.3, 0.1], seed)
    tr, va, te = data.subset(train_i), data.subset(val_i), data.subset(test_i)
    logger.info("%s: %d images (%d train, %d val, %d test)", set_name, len(data), len(tr), len(va), len(te))
    stopping = {"schedule": "plateau", "patience": patience, "lr_patience": LR_PATIENCE} if patience else {}
    model = VoxelImageClassifier.from_preset(preset, epochs=n_epochs, seed=seed, threads=threads, **stopping)
    ckpt = checkpoint_path(set_name, preset, seed, quick) if use_checkpoint else None
    model.fit(tr.images, tr.labels, validation=(va.images, va.labels), checkpoint=ckpt)
    val = evaluate(model, va)
    t0 = time.perf_counter()
    test = evaluate(model, te)
    infer_ms = (time.perf_counter() - t0) / len(te) * 1000
    rec = {
        "set": set_name,
        "preset": preset,
        "n_images": len(data),
        "n_train": len(tr),
        "n_val": len(va),
        "n_test": len(te),
        "epochs": len(model.history_),
        "max_epochs": n_epochs,
        "patience": patience,
        "best_epoch": model.best_epoch_,
        "converged": model.stopped_early_,
        "train_seconds": model.train_seconds_,
        "infer_ms_per_image": infer_ms,
        "validation": val,
        "test": test,
        "history": model.history_,
    }
    logger.info("%s/%s: %d epochs (best %d, %s), val %.4f test %.4f (%.0f s)", set_name, preset, rec["epochs"],
                rec["best_epoch"], "stopped early" if rec["converged"] else "epoch budget spent",
                val["accuracy"], test["accuracy"], model.train_seconds_)
    return rec, {"cnn": to_dict(model.cnn_), "train": to_dict(model.train_)}


def run(out: Path, quick: bool, seed: int, sets: list[str], presets: list[str], threads: int = 1,
        append: bool = False, epochs: dict | None = None, patience: int = PATIENCE, jobs: int = 1,
        use_checkpoint: bool = True) -> dict:
    results: dict = {"lsn_version": __version__, "seed": seed, "quick": quick, "runs": []}
    config: dict = {"split": [0.6, 0.3, 0.1], "seed": seed, "quick": quick, "presets": {}}
    if append and (out / "results.json").is_file():  # add runs to (or replace runs of) an earlier invocation's
        results = json.loads((out / "results.json").read_text(encoding="utf-8"))
        config = json.loads((out / "config.json").read_text(encoding="utf-8"))
        config.setdefault("runs", {})
    config.setdefault("runs", {})
    overrides = epochs or {}
    order = [(s, p) for s in sets for p in presets]
    tasks = []
    for set_name, preset in order:
        if quick:  # three epochs with early stopping after one bad epoch (or one fixed epoch)
            n_epochs, pat = (3, 1) if patience else (1, 0)
        elif patience:  # to convergence, bounded by MAX_EPOCHS (or --epochs)
            n_epochs, pat = overrides.get((set_name, preset), MAX_EPOCHS), patience
        else:
            n_epochs, pat = overrides.get((set_name, preset), FULL_EPOCHS[(set_name, preset)]), 0
        tasks.append((set_name, preset, seed, quick, threads, n_epochs, pat, use_checkpoint))

    def keep(rec: dict, cfg: dict) -> None:
        key = (rec["set"], rec["preset"])
        results["runs"] = [r for r in results["runs"] if (r["set"], r["preset"]) != key] + [rec]
        rank = {k: i for i, k in enumerate([("indoor", "native"), ("indoor", "paper"), ("all", "native"), ("all", "paper")])}
        results["runs"].sort(key=lambda r: rank.get((r["set"], r["preset"]), 99))
        config["presets"][rec["preset"]] = {"cnn": cfg["cnn"]}
        config["runs"][f"{rec['set']}/{rec['preset']}"] = {"train": cfg["train"], "max_epochs": rec["max_epochs"],
                                                          "patience": rec["patience"]}
        progress = out / "progress.json"
        if progress.is_file():  # this run is finished: no longer "in progress"
            prog = json.loads(progress.read_text(encoding="utf-8"))
            prog["runs"] = [r for r in prog["runs"] if (r["set"], r["preset"]) != key]
            progress.write_text(json.dumps(prog, indent=1) + "\n", encoding="utf-8")
        write(out, results, config)  # after every run, so a long study leaves partial results

    if jobs > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(max_workers=min(jobs, len(tasks))) as pool:
            futures = [pool.submit(train_one, *t) for t in tasks]
            for fut in as_completed(futures):
                keep(*fut.result())
    else:
        for t in tasks:
            keep(*train_one(*t))
    config["machine"] = {"python": sys.version.split()[0], "platform": platform.platform()}
    write(out, results, config)
    return results


def write_progress(out: Path, sets: list[str], presets: list[str], seed: int, quick: bool) -> dict:
    """progress.json: the per-epoch history in the checkpoints of the runs (a run still going or interrupted)."""
    runs = []
    for set_name in sets:
        for preset in presets:
            path = checkpoint_path(set_name, preset, seed, quick)
            if path.is_file():
                hist = checkpoint_history(path)
                runs.append({"set": set_name, "preset": preset, "checkpoint": f"<lsn cache>/voxel_real_images/{path.name}", "epochs_done": len(hist),
                             "history": hist})
    progress = {"lsn_version": __version__, "seed": seed, "note": "runs in progress: not converged, not evaluated "
                "on the test images", "runs": runs}
    out.mkdir(parents=True, exist_ok=True)
    (out / "progress.json").write_text(json.dumps(progress, indent=1) + "\n", encoding="utf-8")
    return progress


def write(out: Path, results: dict, config: dict) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    (out / "config.json").write_text(json.dumps(config, indent=1) + "\n", encoding="utf-8")
    with open(out / "summary.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["set", "preset", "n_train", "n_val", "n_test", "epochs", "train_seconds", "infer_ms_per_image",
                    "val_accuracy", "test_accuracy", "val_confusion[[NN,NH],[HN,HH]]", "test_confusion"])
        for r in results["runs"]:
            w.writerow([r["set"], r["preset"], r["n_train"], r["n_val"], r["n_test"], r["epochs"],
                        round(r["train_seconds"], 1), round(r["infer_ms_per_image"], 3),
                        round(r["validation"]["accuracy"], 4), round(r["test"]["accuracy"], 4),
                        r["validation"]["confusion_matrix"], r["test"]["confusion_matrix"]])
    lines = ["| set | network | train / val / test images | epochs | CPU training (s) | inference (ms/image) "
             "| validation accuracy | test accuracy | validation confusion [[NN, NH], [HN, HH]] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in results["runs"]:
        lines.append(f"| {r['set']} | {r['preset']} | {r['n_train']} / {r['n_val']} / {r['n_test']} | {r['epochs']} "
                     f"| {r['train_seconds']:.0f} | {r['infer_ms_per_image']:.2f} | {100 * r['validation']['accuracy']:.2f} % "
                     f"| {100 * r['test']['accuracy']:.2f} % | {r['validation']['confusion_matrix']} |")
    (out / "summary.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    plot(out)


def plot(results_dir: Path) -> list[Path]:
    """Redraw val_accuracy.png from results.json (``lsn plot results/voxel_real_images``)."""
    out = Path(results_dir)
    path = out / "results.json"
    results = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {"runs": []}
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(6, 4))
    for r in results["runs"]:
        ep = [h["epoch"] for h in r["history"]]
        ax.plot(ep, [100 * h["val_accuracy"] for h in r["history"]], marker="o", label=f"{r['set']} / {r['preset']}")
    progress = out / "progress.json"
    if progress.is_file():  # runs still going (or interrupted): their epochs so far, dashed
        for r in json.loads(progress.read_text(encoding="utf-8"))["runs"]:
            ep = [h["epoch"] for h in r["history"]]
            ax.plot(ep, [100 * h["val_accuracy"] for h in r["history"]], ls="--", marker=".",
                    label=f"{r['set']} / {r['preset']}, to convergence: {r['epochs_done']} epochs so far")
    ax.axhline(95.75, color="grey", ls="--", lw=1, label="paper, indoor (95.75 %)")
    ax.set_xlabel("epoch")
    ax.set_ylabel("validation accuracy (%)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return [save_figure(fig, out / "val_accuracy.png")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent.parent / "results" / "voxel_real_images")
    ap.add_argument("--quick", action="store_true", help="a few hundred images, one epoch")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sets", default="indoor,all", help="comma list of: indoor, all")
    ap.add_argument("--presets", default="native,paper", help=f"comma list of: {', '.join(PRESETS)}")
    ap.add_argument("--append", action="store_true", help="add the runs to the results already in --out")
    ap.add_argument("--epochs", action="append", default=[], metavar="SET:PRESET=N",
                    help="override the epochs of one run, e.g. all:paper=1 (repeatable)")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch CPU threads (default 1: on a shared machine more threads thrash)")
    ap.add_argument("--patience", type=int, default=PATIENCE,
                    help=f"early stopping: stop after this many epochs without a lower validation loss, keep the "
                    f"best epoch (lr / 10 after {LR_PATIENCE}; at most {MAX_EPOCHS} epochs or --epochs); "
                    f"0: the fixed cosine schedules of FULL_EPOCHS")
    ap.add_argument("--jobs", type=int, default=1, help="runs trained in parallel processes (each --threads)")
    ap.add_argument("--progress", action="store_true",
                    help="train nothing: write progress.json (and the figure) from the checkpoints of the runs")
    ap.add_argument("--no-cache", action="store_true",
                    help="no per-epoch checkpoint (default: <lsn cache>/voxel_real_images/, so a rerun resumes)")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    sets = args.sets.split(",")
    presets = args.presets.split(",")
    bad = [s for s in sets if s not in ("indoor", "all")] + [p for p in presets if p not in PRESETS]
    if bad:
        ap.error(f"unknown set/preset: {bad}")
    overrides = {}
    for item in args.epochs:
        try:
            key, n = item.split("=")
            set_name, preset = key.split(":")
            overrides[(set_name, preset)] = int(n)
        except ValueError:
            ap.error(f"--epochs {item!r}: expected SET:PRESET=N")
    if args.progress:
        prog = write_progress(args.out, sets, presets, args.seed, args.quick)
        plot(args.out)
        for r in prog["runs"]:
            last = r["history"][-1]
            print(f"{r['set']:7s} {r['preset']:7s} {r['epochs_done']} epochs, last val {last['val_accuracy']:.4f}")
        return 0
    res = run(args.out, args.quick, args.seed, sets, presets, args.threads, args.append, overrides,
              args.patience, args.jobs, not args.no_cache)
    for r in res["runs"]:
        print(f"{r['set']:7s} {r['preset']:7s} {r['epochs']} epochs (best {r.get('best_epoch', r['epochs'])}) "
              f"val {r['validation']['accuracy']:.4f} test {r['test']['accuracy']:.4f} train {r['train_seconds']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

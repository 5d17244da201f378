"""Running the papers' studies: ``experiments/NAME.py`` scripts and their results folders.

An experiment script defines ``main(argv: list[str] | None) -> int`` (it parses its own
options, e.g. ``--quick``, ``--jobs``, ``--out``; :func:`run` sends a ``--quick`` run without
``--out`` to :func:`quick_results_root`, never into the committed ``results/``) and may define
``plot(results_dir: Path) -> list[Path]``, which redraws its figures from the saved
tables without recomputing. Scripts are loaded by file path, so nothing is added
to ``sys.path``.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from lsn import __version__
from lsn.data import cache_dir
from lsn.errors import ConfigError, DataFileError
from lsn.io.tables import jsonable, read_csv, write_csv, write_json  # noqa: F401 - the experiments' table helpers

log = logging.getLogger(__name__)

_REPO_ROOT = Path(__file__).resolve().parents[2]


def experiments_dir() -> Path:
    """The folder of experiment scripts: ``$LSN_EXPERIMENTS_DIR`` or ``<repo>/experiments``."""
    env = os.environ.get("LSN_EXPERIMENTS_DIR")
    return Path(env) if env else _REPO_ROOT / "experiments"


def results_root() -> Path:
    """Where experiments write by default: ``<repo>/results``."""
    return _REPO_ROOT / "results"


def available() -> list[str]:
    """Names of the experiments that can be run."""
    folder = experiments_dir()
    return sorted(p.stem for p in folder.glob("*.py") if not p.stem.startswith("_")) if folder.is_dir() else []


def load(name: str) -> ModuleType:
    """Load ``experiments/<name>.py`` as a module."""
    path = experiments_dir() / f"{name}.py"
    if not path.is_file():
        raise ConfigError(f"no experiment {name!r}; available: {', '.join(available()) or 'none'} (in {experiments_dir()})")
    spec = importlib.util.spec_from_file_location(f"lsn_experiment_{name}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    # Registered before it runs: dataclasses (and pickling by joblib workers) look the module up by name.
    sys.modules[spec.name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[spec.name]
        raise
    return module


def quick_results_root() -> Path:
    """Where a ``--quick`` run writes when it is given no ``--out``: ``<lsn cache>/results_quick``, never ``results/``."""
    return cache_dir() / "results_quick"


def quick_out(name: str, argv: Sequence[str]) -> Path | None:
    """The results folder :func:`run` gives a ``--quick`` run of ``name`` without ``--out``; None for any other run.

    The committed ``results/NAME`` hold full runs; a quick preset's tables must not replace them
    unless ``--out`` asks for it.
    """
    args = list(argv)
    if "--quick" not in args or any(a == "--out" or a.startswith("--out=") for a in args):
        return None
    return quick_results_root() / name


def run(name: str, argv: Sequence[str] | None = None) -> int:
    """Run experiment ``name`` with its own command-line arguments (a ``--quick`` run without ``--out``: see :func:`quick_out`)."""
    args = list(argv or [])
    out = quick_out(name, args)
    if out is not None:
        log.info("--quick without --out: writing %s (not results/%s)", out, name)
        args += ["--out", str(out)]
    return int(load(name).main(args) or 0)


def plot(results_dir: str | Path) -> list[Path]:
    """Redraw the figures of ``results_dir`` (its name is the experiment's) from its saved tables."""
    results_dir = Path(results_dir)
    if not results_dir.is_dir():
        raise DataFileError(f"{results_dir}: no such results folder")
    module = load(results_dir.name)
    if not callable(getattr(module, "plot", None)):
        raise ConfigError(f"experiment {results_dir.name!r} has no plot(results_dir) function")
    return list(module.plot(results_dir))


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the non-interactive Agg backend (studies write figures, never show them)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | Path, *, dpi: int = 120) -> Path:
    """Lay out, write as PNG and close a matplotlib figure; returns ``path``."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def write_run_config(out_dir: str | Path, config: dict[str, Any]) -> Path:
    """Write ``config.json``: the settings a run used, with the lsn version."""
    return write_json(Path(out_dir) / "config.json", {"lsn_version": __version__, **config})

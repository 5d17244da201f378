"""Fan-out, caching and progress for the studies.

Every study script parses :func:`add_arguments` and builds a :class:`StudyRunner` from them::

    runner = StudyRunner.from_args(args)
    with runner:
        rows = runner.map(compute_one, items, desc="slice heights")

``compute_one`` must be a module-level function of an importable module (worker processes
look it up by name), and is wrapped in ``joblib.Memory`` unless caching is off, so an
interrupted or repeated run reuses what it already computed. joblib.Memory keys a call on the
function's own code and arguments only, not on the detector code or the shipped model it
uses, so the cache lives in a subfolder named by :func:`code_fingerprint` (every ``lsn``
source file and model file): after any change of code or model nothing stale is reused.
``--backend dask`` runs the
same jobs on a ``dask.distributed.LocalCluster`` of ``--jobs`` worker processes through
joblib's dask backend (install the ``dask`` extra).
"""

from __future__ import annotations

import argparse
import hashlib
import logging
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from lsn.data import cache_dir
from lsn.errors import ConfigError, OptionalDependencyError

log = logging.getLogger(__name__)

BACKENDS = ("loky", "threading", "sequential", "dask")


def add_arguments(parser: argparse.ArgumentParser, *, default_seed: int = 0) -> argparse.ArgumentParser:
    """Add the options every study takes: --quick, --out, --jobs, --backend, --cache, --no-cache, --no-progress, --seed."""
    parser.add_argument("--quick", action="store_true", help="tiny preset (seconds; the tests use it)")
    parser.add_argument("--out", type=Path, default=None, help="results folder (default results/<study>)")
    parser.add_argument("--jobs", type=int, default=1, help="parallel worker processes (default 1)")
    parser.add_argument("--backend", choices=BACKENDS, default="loky",
                        help="joblib backend; 'dask' runs the jobs on a local dask.distributed cluster")
    parser.add_argument("--cache", type=Path, default=None,
                        help="joblib.Memory folder of intermediate results (default <lsn cache>/studies)")
    parser.add_argument("--no-cache", action="store_true", help="recompute everything, cache nothing")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--seed", type=int, default=default_seed, help="seed of everything drawn")
    return parser


def code_fingerprint() -> str:
    """SHA-256 (16 hex digits) of every ``.py``, ``.npz`` and ``.json`` file of the installed ``lsn`` package."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for f in sorted(root.rglob("*")):
        if f.suffix in (".py", ".npz", ".json") and f.is_file() and "__pycache__" not in f.parts:
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def default_cache_dir() -> Path:
    """``<lsn.data.cache_dir()>/studies``."""
    return Path(cache_dir()) / "studies"


class StudyRunner:
    """Runs a function over items in parallel, cached and with a progress bar.

    Parameters
    ----------
    jobs : int
        Worker processes (>= 1).
    backend : {"loky", "threading", "sequential", "dask"}
    cache : Path or None
        joblib.Memory location; None: no caching.
    progress : bool
        Show a tqdm bar per :meth:`map`.
    """

    def __init__(self, jobs: int = 1, backend: str = "loky", cache: Path | None = None, progress: bool = True) -> None:
        if jobs < 1:
            raise ConfigError(f"--jobs must be >= 1, got {jobs}")
        if backend not in BACKENDS:
            raise ConfigError(f"--backend must be one of {BACKENDS}, got {backend!r}")
        self.jobs = jobs
        self.backend = backend
        self.cache = cache
        self.progress = progress
        self._cluster: Any = None
        self._client: Any = None
        self._memory: Any = None

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> StudyRunner:
        """From the options of :func:`add_arguments`."""
        cache = None if args.no_cache else (args.cache if args.cache is not None else default_cache_dir())
        return cls(jobs=args.jobs, backend=args.backend, cache=cache, progress=not args.no_progress)

    # ------------------------------------------------------------------ context
    def __enter__(self) -> StudyRunner:
        if self.backend == "dask":
            try:
                from dask.distributed import Client, LocalCluster
            except ImportError as exc:  # pragma: no cover - depends on the installation
                raise OptionalDependencyError(
                    "--backend dask needs dask.distributed: pip install 'lsn[dask]' (or \"dask[distributed]\")"
                ) from exc
            self._cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                         dashboard_address=None)
            self._client = Client(self._cluster)
            log.info("dask cluster with %d workers at %s", self.jobs, self._cluster.scheduler_address)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._client is not None:
            self._client.close()
            self._cluster.close()
            self._client = self._cluster = None

    # ------------------------------------------------------------------ work
    def cached(self, func: Callable[..., Any]) -> Callable[..., Any]:
        """``func`` wrapped in joblib.Memory (or itself when caching is off)."""
        if self.cache is None:
            return func
        if self._memory is None:
            from joblib import Memory

            location = Path(self.cache) / f"lsn-{code_fingerprint()}"
            location.mkdir(parents=True, exist_ok=True)
            self._memory = Memory(str(location), verbose=0)
        return self._memory.cache(func)

    def map(self, func: Callable[..., Any], items: Iterable[Sequence[Any]], *, desc: str = "",
            cache: bool = True) -> list[Any]:
        """``[func(*item) for item in items]``, in parallel, in order.

        Parameters
        ----------
        func : callable
            Module-level function of an importable module.
        items : iterable of tuples
            The positional arguments of each call.
        desc : str
            Label of the progress bar.
        cache : bool
            Cache the calls (when the runner caches).
        """
        from joblib import Parallel, delayed, parallel_config

        items = [tuple(it) for it in items]
        f = self.cached(func) if cache else func
        bar = None
        if self.progress:
            from tqdm import tqdm

            bar = tqdm(total=len(items), desc=desc or getattr(func, "__name__", "jobs"), leave=False)
        out: list[Any] = []
        try:
            if self.jobs == 1 and self.backend != "dask" or self.backend == "sequential":
                for it in items:
                    out.append(f(*it))
                    if bar is not None:
                        bar.update()
                return out
            backend = "dask" if self.backend == "dask" else self.backend
            with parallel_config(backend=backend, n_jobs=self.jobs):
                for r in Parallel(return_as="generator")(delayed(f)(*it) for it in items):
                    out.append(r)
                    if bar is not None:
                        bar.update()
            return out
        finally:
            if bar is not None:
                bar.close()

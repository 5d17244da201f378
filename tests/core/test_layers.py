"""The package's layers (STYLE.md): every ``lsn`` import points to the same layer or one below.

The layers, bottom to top: the ground floor (errors, geometry, config, data paths, the laser scan
type, the npz reader, the model-file format), ``io``, the shared stages (the voxel grid, the compiled trees,
the static background) and evaluation, the three detectors,
tracking, the simulator, the studies, and the CLI. Imports inside functions count as well:
a lazy import does not make an upward arrow legal.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "lsn"

# module prefix -> layer; the longest matching prefix wins
LAYERS: dict[str, int] = {
    "lsn": 0,
    "lsn.errors": 0,
    "lsn.geometry": 1,
    "lsn.config": 1,
    "lsn.data": 1,
    "lsn.scan": 1,
    "lsn.model_file": 1,
    "lsn.npz": 1,
    "lsn.limits": 1,
    "lsn.io": 2,
    "lsn.voxel_grid": 3,
    "lsn.trees": 3,
    "lsn.background": 3,
    "lsn.eval": 3,
    "lsn.rgbd": 4,
    "lsn.laser": 4,
    "lsn.voxel": 4,
    "lsn.tracking": 5,
    "lsn.sim": 6,
    "lsn.studies": 7,
    "lsn.cli": 8,
}
DETECTORS = ("lsn.rgbd", "lsn.laser", "lsn.voxel")


def _layer(module: str) -> int:
    parts = module.split(".")
    if parts == ["lsn"]:
        return LAYERS["lsn"]
    for k in range(len(parts), 1, -1):  # lsn.X at least: a new top-level module needs its own entry
        prefix = ".".join(parts[:k])
        if prefix in LAYERS:
            return LAYERS[prefix]
    raise AssertionError(f"{module}: not in any layer of tests/core/test_layers.py")


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[int, str]]:
    """(line, imported lsn module) of every import in ``path``, relative ones resolved."""
    return _imports_in(path.read_text(encoding="utf-8"), _module_name(path), path.name == "__init__.py")


def _imports_in(source: str, module: str, is_package: bool) -> list[tuple[int, str]]:
    tree = ast.parse(source)
    package = module.split(".") if is_package else module.split(".")[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "lsn"]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1] + ([base] if base else []))
            if base.split(".")[0] != "lsn":
                continue
            # ``from lsn.sim import camera`` imports the module lsn.sim.camera
            out += [(node.lineno, f"{base}.{a.name}" if f"{base}.{a.name}" in _ALL_MODULES else base) for a in node.names]
    return out


_SOURCES = sorted(PACKAGE.rglob("*.py"))
_ALL_MODULES = {_module_name(p) for p in _SOURCES}


def test_every_module_has_a_layer() -> None:
    for name in _ALL_MODULES:
        _layer(name)


@pytest.mark.parametrize("path", _SOURCES, ids=lambda p: _module_name(p))
def test_imports_point_down(path: Path) -> None:
    me = _module_name(path)
    mine = _layer(me)
    up = [(line, m) for line, m in _imports(path) if _layer(m) > mine]
    assert not up, f"{me} (layer {mine}) imports from a higher layer: {up}"


def test_detectors_do_not_import_each_other_sideways_into_sim_studies_or_cli() -> None:
    for path in _SOURCES:
        me = _module_name(path)
        if not me.startswith(DETECTORS):
            continue
        bad = [m for _, m in _imports(path) if m.startswith(("lsn.sim", "lsn.studies", "lsn.cli"))]
        assert not bad, f"{me} imports {bad}"


def test_the_checker_catches_upward_and_relative_imports() -> None:
    source = "import numpy\nfrom . import features\n\ndef f():\n    from lsn.sim import camera\n    from ..cli import main\n"
    found = _imports_in(source, "lsn.rgbd.detector", is_package=False)
    assert found == [(2, "lsn.rgbd.features"), (5, "lsn.sim.camera"), (6, "lsn.cli")]
    assert [_layer(m) > _layer("lsn.rgbd.detector") for _, m in found] == [False, True, True]

"""The package ships its type marker (PEP 561) and its models: in the source tree and in a built wheel."""

from __future__ import annotations

import importlib.resources
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

import lsn

REPO = Path(__file__).resolve().parents[2]


def test_py_typed_is_in_the_package_and_declared_as_package_data():
    marker = importlib.resources.files("lsn") / "py.typed"
    assert marker.is_file() and Path(str(marker)).parent == Path(lsn.__file__).parent
    data = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["lsn"]
    assert "py.typed" in data and {"models/*.npz", "models/*.json"} <= set(data)


@pytest.mark.slow
def test_the_wheel_holds_py_typed_and_the_shipped_models(tmp_path):
    src = tmp_path / "src"  # a copy: building writes build/ and *.egg-info beside the sources
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    shutil.copytree(REPO / "lsn", src / "lsn", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                          "-w", str(tmp_path / "dist"), str(src)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    (wheel,) = (tmp_path / "dist").glob("lsn-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "lsn/py.typed" in names
    assert {f"lsn/models/{m}_default.npz" for m in ("rgbd", "laser", "voxel")} <= names
    assert "lsn/models/voxel_default.json" in names

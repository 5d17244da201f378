import json

import pytest

from lsn import __version__
from lsn.cli import main
from lsn.studies import experiment


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"lsn {__version__}"


def test_unknown_experiment_is_a_clear_error(capsys):
    assert main(["experiment", "no_such_study"]) == 1
    err = capsys.readouterr().err
    assert "no experiment 'no_such_study'" in err and "available:" in err


def test_experiment_and_plot_run_a_script(tmp_path, monkeypatch, capsys):
    scripts = tmp_path / "experiments"
    scripts.mkdir()
    (scripts / "toy.py").write_text(
        "from __future__ import annotations\n"
        "import dataclasses\n"
        "from pathlib import Path\n"
        "from lsn.studies.experiment import write_csv, read_csv\n"
        "@dataclasses.dataclass(frozen=True)\n"
        "class Cfg:\n"
        "    quick: bool = False\n"
        "def main(argv):\n"
        "    out = Path(argv[argv.index('--out') + 1])\n"
        "    write_csv(out / 'table.csv', [{'x': 1, 'err': 0.25}])\n"
        "    return 0\n"
        "def plot(results_dir):\n"
        "    rows = read_csv(results_dir / 'table.csv')\n"
        "    p = results_dir / 'fig.txt'\n"
        "    p.write_text(rows[0]['err'])\n"
        "    return [p]\n"
    )
    monkeypatch.setenv("LSN_EXPERIMENTS_DIR", str(scripts))
    out = tmp_path / "toy"
    assert main(["experiment", "toy", "--out", str(out)]) == 0
    assert main(["plot", str(out)]) == 0
    assert (out / "fig.txt").read_text() == "0.25"
    assert str(out / "fig.txt") in capsys.readouterr().out


def test_write_json_handles_numpy_and_nan(tmp_path):
    import numpy as np

    p = experiment.write_json(tmp_path / "a.json", {"a": np.arange(3), "b": np.float32(0.5), "c": float("nan")})
    assert json.loads(p.read_text()) == {"a": [0, 1, 2], "b": 0.5, "c": None}

"""The README's Python API block runs as written, on the shared recordings."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_readme_api_example_runs_on_real_recordings(real_file, monkeypatch):
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## The Python API"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    cloud = real_file("rgbd", "pcl", "office1.pcd")
    bag = real_file("laser", "leg_tracker", "positive_1_extracted.bag")
    code = code.replace('"office1.pcd"', repr(str(cloud))).replace('"run.bag", "/scan"', f'{str(bag)!r}, "/training_scan"')
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(README), "exec"), {})  # noqa: S102 -- our own README
    lines = out.getvalue().splitlines()
    # office1 is people-free: nothing printed for it; positive_1's walkers (labelled within about 15 deg and 5 m in
    # front of the still robot) are tracked there: one line a scan and track, "stamp id [x y]"
    assert len(lines) >= 50
    xy = [[float(v) for v in line.split("[", 1)[1].rstrip("]").split()] for line in lines]
    assert all(0.0 < x < 6.0 and abs(y) < 2.0 for x, y in xy)
    assert all(int(line.split()[1]) >= 1 for line in lines)

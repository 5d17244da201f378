"""The settings files not covered by test_fuzz_inputs: ``simulate --config``, ``track --tracking``, ``train rgbd --training``.

Each file is the default settings with one or two values replaced by extreme ones (huge, negative,
NaN, inf, wrong types). Loading gives a config or a ConfigError/InputError; a tracking config that
loads then tracks a short sequence of people and static points without a traceback or an
allocation above the suite's 1 GiB. The settings that size the simulator's buffers (image size,
beams, rays) are refused when loaded, since rendering a frame is too slow to fuzz.
"""

from __future__ import annotations

import numpy as np
import pytest
from fuzz_support import clean
from hypothesis import given, settings
from hypothesis import strategies as st
from test_fuzz_inputs import _leaves, _write_toml, pipeline_files

from lsn.config import load_toml, to_dict
from lsn.errors import LsnError


@given(st.data())
def test_simulation_configs(tmp_path_factory, data):
    from lsn.sim.sequence import SequenceConfig

    path = tmp_path_factory.mktemp("sim") / "s.toml"
    path.write_text(data.draw(pipeline_files(to_dict(SequenceConfig()))))
    cfg, _ = clean(load_toml, SequenceConfig, path)
    if cfg is not None:  # what sizes a rendered frame stays near the defaults' order
        for cam in (cfg.camera, cfg.wall_sensor):
            assert cam.intrinsics.width * cam.intrinsics.height <= 1 << 22
        assert cfg.laser.n_beams * cfg.laser.n_sub_rays <= 100_000 * 99


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[camera.intrinsics]\nwidth = 100000\nheight = 100000\n", "more than lsn's bound|simulator's bound"),
        ("[wall_sensor.intrinsics]\nwidth = 4000\nheight = 3000\n", "simulator's bound"),
        ("[laser]\nn_beams = 1000000000\n", "n_beams must lie in"),
        ("[laser]\nn_sub_rays = 100001\n", "n_sub_rays must be odd .* at most"),
    ],
)
def test_simulation_sizes_are_bounded_when_loaded(tmp_path, text, match):
    # the fuzz finding: [camera.intrinsics] width = height = 100000 ran the simulator out of memory
    from lsn.sim.sequence import SequenceConfig

    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(LsnError, match=match):
        load_toml(SequenceConfig, tmp_path / "s.toml")


@pytest.fixture(scope="module")
def people_frames() -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """12 frames at 10 Hz: two people walking, a pillar of static points."""
    rng = np.random.default_rng(0)
    pillar = np.column_stack([rng.normal(3.0, 0.05, 200), rng.normal(-1.0, 0.05, 200), rng.uniform(0.0, 1.5, 200)])
    out = []
    for k in range(12):
        pos = np.array([[1.0 + 0.1 * k, 0.0], [2.0, 1.0 - 0.1 * k]])
        out.append((pos, np.array([0.9, 0.8]), pillar))
    return out


def _track(cfg, frames) -> None:
    from lsn.tracking.people import PeopleTracking

    tracking, _ = clean(PeopleTracking, cfg)
    if tracking is None:
        return
    for k, (pos, scores, pts) in enumerate(frames):
        tracks, err = clean(tracking.step_floor, pos, scores, 0.1 * k, pts)
        if err is not None:
            return
        for t in tracks:
            assert np.isfinite(np.asarray(t.position, dtype=np.float64)).all()


@settings(max_examples=15)
@given(st.data())
def test_tracking_configs(tmp_path_factory, people_frames, data):
    from lsn.tracking.people import PeopleTrackingConfig

    path = tmp_path_factory.mktemp("track") / "t.toml"
    path.write_text(data.draw(pipeline_files(to_dict(PeopleTrackingConfig()))))
    cfg, _ = clean(load_toml, PeopleTrackingConfig, path)
    if cfg is not None:
        _track(cfg, people_frames)


@given(st.data())
def test_rgbd_training_configs(tmp_path_factory, data):
    from lsn.studies.rgbd_training import TrainingConfig

    path = tmp_path_factory.mktemp("train") / "t.toml"
    path.write_text(data.draw(pipeline_files(to_dict(TrainingConfig()))))
    cfg, _ = clean(load_toml, TrainingConfig, path)
    if cfg is not None:
        assert cfg.n_negative_frames >= 0 and cfg.n_positive_frames >= 0 and cfg.max_people >= 0


def _config_class(name: str):
    from lsn.sim.sequence import SequenceConfig
    from lsn.studies.rgbd_training import TrainingConfig
    from lsn.tracking.people import PeopleTrackingConfig

    return {"simulation": SequenceConfig, "tracking": PeopleTrackingConfig, "rgbd_training": TrainingConfig}[name]


SWEEP_VALUES = [-1, 0, 1e-300, 1e300, 10**15, float("nan"), float("inf"), float("-inf"), "x", [1, 2]]
"""One of each kind of test_fuzz_inputs.EXTREME_VALUES (negative, zero, tiny, huge, huge int, NaN, inf, wrong types)."""

SWEPT: dict[str, int] = {}
"""Settings files tried by :func:`test_every_setting_at_every_extreme`, per config (for results/hardening)."""


@pytest.mark.parametrize("name", ["simulation", "tracking", "rgbd_training"])
def test_every_setting_at_every_extreme(tmp_path, people_frames, name):
    # not random: every setting of the file, one at a time, at each of the extreme values
    # (the random tests above missed tracking's query_radius = 1e6 and process_noise = 1e308)
    cls = _config_class(name)
    defaults = to_dict(cls())
    path = tmp_path / "c.toml"
    tried = 0
    for leaf in _leaves(defaults):
        for value in SWEEP_VALUES:
            tree: dict = {}  # a file that sets this one setting
            node = tree
            for k in leaf[:-1]:
                node = node.setdefault(k, {})
            node[leaf[-1]] = value
            path.write_text("\n".join(_write_toml(tree)) + "\n")
            cfg, _ = clean(load_toml, cls, path)
            tried += 1
            if cfg is not None and name == "tracking":
                _track(cfg, people_frames[:3])
    SWEPT[name] = tried
    assert tried == len(SWEEP_VALUES) * len(_leaves(defaults))

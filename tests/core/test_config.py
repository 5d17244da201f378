import dataclasses

import pytest

from lsn.config import describe, field, from_dict, load_toml, to_dict
from lsn.errors import ConfigError


@dataclasses.dataclass(frozen=True)
class Inner:
    cell: float = field(0.03, description="voxel cell size (m)")
    k: int = field(10, description="neighbours")


@dataclasses.dataclass(frozen=True)
class Outer:
    name: str = field("paper", description="preset name")
    inner: Inner = field(default_factory=Inner, description="the inner stage")
    bounds: tuple[float, float] = field((0.5, 5.0), description="range limits (m)")
    fast: bool = field(False, description="use the fast path")


def test_round_trip_and_defaults():
    cfg = from_dict(Outer, {"inner": {"k": 12}, "bounds": [0.4, 4.0]})
    assert cfg.inner == Inner(cell=0.03, k=12)
    assert cfg.bounds == (0.4, 4.0)
    assert from_dict(Outer, to_dict(cfg)) == cfg
    assert describe(Inner)["cell"] == "voxel cell size (m)"


def test_unknown_keys_are_named():
    with pytest.raises(ConfigError, match=r"inner\.kk"):
        from_dict(Outer, {"inner": {"kk": 3}})
    with pytest.raises(ConfigError, match="colour"):
        from_dict(Outer, {"colour": "red"})


def test_wrong_types_are_rejected_not_coerced():
    with pytest.raises(ConfigError, match=r"inner\.k.*integer"):
        from_dict(Outer, {"inner": {"k": "12"}})
    with pytest.raises(ConfigError, match="true or false"):
        from_dict(Outer, {"fast": 1})
    with pytest.raises(ConfigError, match="2 values"):
        from_dict(Outer, {"bounds": [1.0]})
    # An int where a float is declared is fine and becomes a float.
    assert from_dict(Inner, {"cell": 1}).cell == 1.0


def test_load_toml(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text('name = "x"\ndescription = "d"\n[inner]\ncell = 0.05\n')
    cfg = load_toml(Inner, p, section="inner")
    assert cfg.cell == 0.05
    bad = tmp_path / "bad.toml"
    bad.write_text("[inner\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_toml(Outer, bad)
    with pytest.raises(ConfigError, match="no such pipeline file"):
        load_toml(Outer, tmp_path / "missing.toml")
    with pytest.raises(ConfigError, match=r"no \[rgbd\] table"):
        load_toml(Inner, p, section="rgbd")


def test_a_partial_section_keeps_the_composite_default(tmp_path):
    """[normals] setting only k keeps the detector's own normals defaults (the grid method),
    not those of a bare NormalsConfig() (knn)."""
    from lsn.rgbd.config import SurfaceNormalConfig
    from lsn.rgbd.normals import NormalsConfig

    f = tmp_path / "p.toml"
    f.write_text("[normals]\nk = 12\n")
    cfg = load_toml(SurfaceNormalConfig, f)
    default = SurfaceNormalConfig().normals
    assert default.method != NormalsConfig().method  # the case being tested
    assert cfg.normals.k == 12 and cfg.normals.method == default.method
    assert cfg.roi == SurfaceNormalConfig().roi

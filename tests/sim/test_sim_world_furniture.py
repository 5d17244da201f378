"""Furniture builders: closed meshes, classes, catalogue sizes, seats where the sitter goes."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim import furniture as fu
from lsn.sim import geometry as g
from lsn.sim.people import BodyShape, make_person
from lsn.sim.scene import ObjectClass as C

RNG = np.random.default_rng(0)
BUILT = {
    "table": (fu.table((1.0, 2.0), 0.3), C.TABLE),
    "chair": (fu.chair((1.0, 2.0), 0.3, armrests=True), C.CHAIR),
    "office_chair": (fu.chair((1.0, 2.0), 0.3, style="office", armrests=True), C.CHAIR),
    "stool": (fu.chair((1.0, 2.0), 0.3, style="stool", seat_height=0.6), C.CHAIR),
    "desk": (fu.desk((1.0, 2.0), 0.3, monitors=2), C.DESK),
    "sofa": (fu.sofa((1.0, 2.0), 0.3), C.SOFA),
    "bench": (fu.bench((1.0, 2.0), 0.3), C.CHAIR),
    "shelf": (fu.shelf((1.0, 2.0), 0.3, rng=np.random.default_rng(1)), C.SHELF),
    "cupboard": (fu.cupboard((1.0, 2.0), 0.3), C.CUPBOARD),
    "boxes": (fu.boxes((1.0, 2.0), 0.3, RNG, n=3), C.BOX),
    "bin": (fu.bin_((1.0, 2.0)), C.BIN),
    "tall_bin": (fu.bin_((1.0, 2.0), kind="tall", radius=0.25, height=0.9), C.BIN),
    "plant": (fu.plant((1.0, 2.0), RNG, height=1.7, foliage_radius=0.35), C.PLANT),
    "tree": (fu.tree((1.0, 2.0), RNG), C.PLANT),
    "pillar": (fu.pillar((1.0, 2.0), round_=True), C.PILLAR),
    "lamp_post": (fu.lamp_post((1.0, 2.0)), C.PILLAR),
    "bollard": (fu.bollard((1.0, 2.0)), C.PILLAR),
    "door": (fu.door_frame((1.0, 2.0), 0.3, leaf_angle=0.8), C.DOOR_FRAME),
    "coat_stand": (fu.coat_stand((1.0, 2.0), 0.3, coat=True, hat=True), C.COAT_STAND),
    "whiteboard": (fu.whiteboard((1.0, 2.0), 0.3), C.OTHER),
    "bag": (fu.bag((1.0, 2.0), 0.3), C.OTHER),
    "radiator": (fu.radiator((1.0, 2.0), 0.3), C.OTHER),
    "floor_lamp": (fu.floor_lamp((1.0, 2.0)), C.OTHER),
}


@pytest.mark.parametrize("kind", sorted(BUILT))
def test_builders_closed_classed_on_the_floor(kind: str) -> None:
    objs, cls = BUILT[kind]
    assert objs[0].cls == cls
    for o in objs:
        assert g.is_closed(o.mesh), o.name
        assert g.signed_volume(o.mesh) > 0
        assert o.person_id == -1
        assert o.name.startswith(objs[0].name)
    lo = min(o.mesh.vertices[:, 2].min() for o in objs)
    assert lo == pytest.approx(0.0, abs=0.02)  # stands on the floor
    flo, fhi = fu.footprint(objs)
    assert np.all(flo < [1.0, 2.0]) and np.all(fhi > [1.0, 2.0])  # around its centre


def _top(objs, cls=None) -> float:
    return max(o.mesh.vertices[:, 2].max() for o in objs if cls is None or o.cls == cls)


def test_catalogue_heights() -> None:
    assert _top(BUILT["table"][0]) == pytest.approx(0.74)
    assert _top(BUILT["desk"][0], C.DESK) == pytest.approx(0.74)
    assert _top(BUILT["cupboard"][0]) == pytest.approx(0.80)
    assert 0.8 < _top(BUILT["chair"][0]) < 0.95
    assert 1.75 < _top(BUILT["coat_stand"][0]) < 1.9
    coat = [o for o in BUILT["coat_stand"][0] if o.name.endswith("/coat")][0].mesh.vertices
    assert 0.9 < np.ptp(coat[:, 2]) < 1.2 and 0.4 < np.ptp(coat[:, 1]) < 0.6  # a long coat, shoulder-wide
    monitors = [o for o in BUILT["desk"][0] if "monitor" in o.name]
    assert len(monitors) == 2 and all(o.cls == C.OTHER for o in monitors)


def test_table_legs_are_thin_at_laser_height() -> None:
    cut = g.slice_points(BUILT["table"][0][0].mesh, 0.30)
    # four legs of 5 cm: the cut outline spans the table but each leg is 5 cm
    local = (cut[:, :2] - [1.0, 2.0]) @ g.rot_z(0.3)[:2, :2]
    assert np.ptp(local[:, 0]) == pytest.approx(0.8 - 0.08, abs=1e-6)
    for sx in (-1, 1):
        for sy in (-1, 1):
            leg = local[(np.sign(local[:, 0]) == sx) & (np.sign(local[:, 1]) == sy)]
            assert np.ptp(leg[:, 0]) == pytest.approx(0.05, abs=1e-6)


@pytest.mark.parametrize("style", ["four_legs", "office", "stool"])
@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5])
def test_chair_seat_puts_the_sitter_on_the_chair(style: str, yaw: float) -> None:
    objs = fu.chair((2.0, -1.0), yaw, style=style, seat_height=0.46)
    seat = fu.chair_seat((2.0, -1.0), yaw, seat_height=0.46, style=style)
    assert seat.height == 0.46 and seat.yaw == yaw
    lo, hi = fu.footprint(objs)
    assert np.all(seat.position > lo) and np.all(seat.position < hi)
    body, truth = make_person(0, BodyShape(), "sitting", seat.position, seat.yaw, seat_height=seat.height)
    v = body[0].mesh.vertices
    # the knees point the way the chair faces: the body extends in front of the seat
    fwd = np.array([np.cos(yaw), np.sin(yaw)])
    assert (v[:, :2] - seat.position).dot(fwd).max() > 0.45
    if style != "stool":
        back = [x for x in objs[0].mesh.vertices if x[2] > 0.7]
        assert (np.array(back)[:, :2] - seat.position).dot(fwd).max() < -0.05  # the backrest is behind the sitter
        # an average sitter's back just touches the backrest's front, it does not sink into it
        local = (v[:, :2] - [2.0, -1.0]) @ g.rot_z(yaw)[:2, :2]
        band = (v[:, 2] > 0.46 + 0.1) & (v[:, 2] < 0.46 + 0.4) & (np.abs(local[:, 1]) < 0.2)
        front_face = -0.22 + (-0.005 if style == "office" else 0.04)
        assert local[band, 0].min() > front_face - 0.02


def test_door_leaf_closed_and_open() -> None:
    frame = fu.door_frame((0.0, 0.0), 0.0, width=0.8, depth=0.16)[0].mesh.vertices
    closed = fu.door_frame((0.0, 0.0), 0.0, width=0.8, depth=0.16, leaf_angle=0.0)[0].mesh.vertices
    opened = fu.door_frame((0.0, 0.0), 0.0, width=0.8, depth=0.16, leaf_angle=np.pi / 2)[0].mesh.vertices
    leaf_c, leaf_o = closed[len(frame):], opened[len(frame):]
    assert np.ptp(leaf_c[:, 1]) == pytest.approx(0.79) and np.abs(leaf_c[:, 0]).max() <= 0.02 + 1e-12
    assert leaf_o[:, 0].max() == pytest.approx(0.795) and np.ptp(leaf_o[:, 1]) == pytest.approx(0.04)


def test_sofa_seats() -> None:
    seats = fu.sofa_seats((0.0, 0.0), 0.0, width=2.0, depth=0.9, seat_height=0.43)
    assert len(seats) == 2
    assert all(s.height == 0.43 and s.yaw == 0.0 for s in seats)
    assert abs(seats[0].position[1] - seats[1].position[1]) == pytest.approx(0.8)
    assert len(fu.sofa_seats((0.0, 0.0), 0.0, width=0.9)) == 1
    assert len(fu.bench_seats((0.0, 0.0), 0.0, length=1.8)) == 3


def test_bad_sizes_rejected() -> None:
    with pytest.raises(InputError, match="width"):
        fu.table((0, 0), width=-1.0)
    with pytest.raises(InputError, match="style"):
        fu.chair((0, 0), style="throne")
    with pytest.raises(InputError, match="seat"):
        fu.sofa((0, 0), width=0.5)
    with pytest.raises(InputError, match="center"):
        fu.table((np.nan, 0.0))

"""Simulated people: heights, floor contact, gait, boxes, clothing, groups."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim import geometry as g
from lsn.sim.people import ARM_POSITIONS, CLOTHING, SITTING_ARMS, BodyShape, make_person, place_group, sample_body
from lsn.sim.scene import ObjectClass


def _parts_closed(mesh) -> bool:
    return g.is_closed(mesh) and g.signed_volume(mesh) > 0


@pytest.mark.parametrize("height", [1.50, 1.62, 1.75, 1.95])
@pytest.mark.parametrize("clothing", CLOTHING)
def test_standing_height_and_floor_contact(height: float, clothing: str) -> None:
    shape = BodyShape(height=height, build=0.5, sex="female", clothing=clothing)
    objs, truth = make_person(3, shape, "standing", (1.0, 2.0), 0.4)
    assert truth.height == pytest.approx(height, abs=0.01)
    assert truth.standing_height == height
    body = objs[0].mesh
    assert body.vertices[:, 2].min() == pytest.approx(0.0, abs=1e-9)
    assert truth.box_max[2] == pytest.approx(height, abs=0.01)
    np.testing.assert_allclose(truth.position, [1.0, 2.0, 0.0])
    assert objs[0].cls == ObjectClass.PERSON and objs[0].person_id == 3
    assert _parts_closed(body)
    assert 1000 <= len(body.triangles) <= 3200


@pytest.mark.parametrize(
    ("pose", "kwargs", "lo", "hi"),
    [
        ("sitting", {"seat_height": 0.45}, 0.70, 0.82),
        ("crouching", {}, 0.45, 0.70),
        ("bending", {}, 0.60, 0.85),
        ("running", {"phase": 0.1}, 0.85, 0.99),
    ],
)
def test_lower_poses_are_lower(pose: str, kwargs: dict, lo: float, hi: float) -> None:
    shape = BodyShape(height=1.80)
    _, truth = make_person(0, shape, pose, (0, 0), 0.0, **kwargs)
    assert lo * 1.80 <= truth.height <= hi * 1.80


def test_sitting_rests_on_the_seat() -> None:
    shape = BodyShape(height=1.75)
    for seat in (0.40, 0.45):
        objs, truth = make_person(0, shape, "sitting", (0, 0), 0.0, seat_height=seat)
        v = objs[0].mesh.vertices
        under_seat = v[(v[:, 0] > -0.1) & (v[:, 0] < 0.25)]  # below the pelvis and thighs
        assert under_seat[:, 2].min() == pytest.approx(seat, abs=0.03)
        assert v[:, 2].min() < 0.02  # feet reach the floor
    _, low = make_person(0, shape, "sitting", (0, 0), 0.0, seat_height=0.40)
    _, high = make_person(0, shape, "sitting", (0, 0), 0.0, seat_height=0.50)
    assert high.height - low.height == pytest.approx(0.10, abs=0.005)


@pytest.mark.parametrize("pose", ["standing", "walking", "carrying", "bending", "crouching"])
def test_box_holds_body_and_feet_on_floor(pose: str) -> None:
    rng = np.random.default_rng(0)
    for k in range(5):
        shape = sample_body(rng)
        objs, truth = make_person(k, shape, pose, rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi),
                                  phase=k / 5, rng=rng)
        v = objs[0].mesh.vertices
        assert np.all(v >= truth.box_min - 1e-12) and np.all(v <= truth.box_max + 1e-12)
        np.testing.assert_allclose(truth.box_min, v.min(axis=0))
        assert v[:, 2].min() == pytest.approx(0.0, abs=1e-9)
        assert truth.pose == pose
        assert truth.height <= truth.box_max[2] + 1e-12


def test_gait_phase_moves_legs_and_is_periodic() -> None:
    shape = BodyShape()
    for pose in ("walking", "running"):
        v0 = make_person(0, shape, pose, (0, 0), 0.0, phase=0.0)[0][0].mesh.vertices
        v1 = make_person(0, shape, pose, (0, 0), 0.0, phase=1.0)[0][0].mesh.vertices
        v_half = make_person(0, shape, pose, (0, 0), 0.0, phase=0.5)[0][0].mesh.vertices
        v_q = make_person(0, shape, pose, (0, 0), 0.0, phase=0.25)[0][0].mesh.vertices
        np.testing.assert_allclose(v0, v1, atol=1e-9)
        low0, lowh, lowq = (v[v[:, 2] < 0.3] for v in (v0, v_half, v_q))
        # at heel strike the feet are far apart front to back; half a cycle later the sides swap
        assert np.ptp(low0[:, 0]) > 0.6 if pose == "walking" else np.ptp(low0[:, 0]) > 0.7
        assert np.abs(v0 - v_q).max() > 0.2
        right0 = low0[low0[:, 1] < 0][:, 0].mean()
        righth = lowh[lowh[:, 1] < 0][:, 0].mean()
        assert right0 > 0.15 and righth < -0.1
        # a quarter cycle on, mid-swing: the feet pass each other (0.61 vs 0.95 m walking, 0.64 vs 1.17 running)
        assert np.ptp(lowq[:, 0]) < 0.8 * np.ptp(low0[:, 0])


def test_running_has_larger_stride_and_lean() -> None:
    shape = BodyShape()
    walk = make_person(0, shape, "walking", (0, 0), 0.0, phase=0.0)[0][0].mesh.vertices
    run = make_person(0, shape, "running", (0, 0), 0.0, phase=0.0)[0][0].mesh.vertices
    assert np.ptp(run[run[:, 2] < 0.5][:, 0]) > np.ptp(walk[walk[:, 2] < 0.5][:, 0])
    head_run = run[run[:, 2] > run[:, 2].max() - 0.05][:, 0].mean()
    head_walk = walk[walk[:, 2] > walk[:, 2].max() - 0.05][:, 0].mean()
    assert head_run > head_walk + 0.05


def test_leg_width_at_laser_height_is_realistic() -> None:
    """A shin cut at 30 cm is 9-18 cm wide, as the legs of the real leg-tracker scans (median 14-15 cm at 1-2 m)."""
    for build, loose in ((0.0, 0.0), (0.5, 0.5), (1.0, 1.0)):
        for clothing in ("trousers", "skirt"):
            shape = BodyShape(height=1.75, build=build, clothing=clothing, loose=loose)
            cut = g.slice_points(make_person(0, shape, "standing", (0, 0), 0.0)[0][0].mesh, 0.30)
            left = cut[cut[:, 1] > 0]
            width = np.ptp(left[:, 1])
            assert 0.09 <= width <= 0.18, (build, clothing, width)


def test_trouser_legs_hang_straight_down_to_the_hem() -> None:
    """Below the calf a trouser leg keeps its width (a tube, >= 12.5 cm for a medium body); a bare shin tapers."""

    def width(clothing: str, z: float) -> float:
        shape = BodyShape(height=1.75, build=0.5, clothing=clothing, loose=0.5)
        cut = g.slice_points(make_person(0, shape, "standing", (0, 0), 0.0)[0][0].mesh, z)
        return float(np.ptp(cut[cut[:, 1] > 0][:, 1]))

    for z in (0.12, 0.20, 0.25):
        assert width("trousers", z) >= 0.125, z
    assert width("trousers", 0.12) > 0.9 * width("trousers", 0.30)
    assert width("skirt", 0.12) < 0.8 * width("skirt", 0.30)  # bare calf and ankle under a skirt


def test_skirt_and_coat_cover_the_legs() -> None:
    bare = g.slice_points(make_person(0, BodyShape(clothing="trousers"), "standing", (0, 0), 0.0)[0][0].mesh, 0.6)
    for clothing in ("skirt", "dress", "coat"):
        mesh = make_person(0, BodyShape(clothing=clothing, hem=1.0), "standing", (0, 0), 0.0)[0][0].mesh
        cut = g.slice_points(mesh, 0.6)
        assert np.ptp(cut[:, 1]) > np.ptp(bare[:, 1]) + 0.04, clothing
        # the gap between the legs is closed by the cloth: points on the mid-line
        assert np.any(np.abs(cut[:, 1]) < 0.03), clothing


@pytest.mark.parametrize("arms", ARM_POSITIONS)
def test_arm_positions(arms: str) -> None:
    shape = BodyShape(height=1.75)
    objs, truth = make_person(0, shape, "standing", (0, 0), 0.0, arms=arms)
    v = objs[0].mesh.vertices
    if arms == "raised":
        assert truth.box_max[2] > truth.height + 0.25
    else:
        assert truth.box_max[2] == pytest.approx(truth.height, abs=1e-9)
    if arms == "hips":
        assert np.ptp(v[:, 1]) > 0.7  # elbows out
    if arms == "phone":
        assert [o.cls for o in objs[1:]] == [ObjectClass.CARRIED]
    else:
        assert len(objs) == 1


@pytest.mark.parametrize("arms", SITTING_ARMS)
def test_sitting_arm_positions(arms: str) -> None:
    objs, truth = make_person(0, BodyShape(), "sitting", (0, 0), 0.0, seat_height=0.45, arms=arms)
    v = objs[0].mesh.vertices
    if arms == "desk":
        # forearms reach forward at table height (0.72-0.78 m)
        front = v[v[:, 0] > 0.35]
        assert front[:, 2].max() > 0.72 and np.percentile(front[:, 2], 90) < 0.85
    assert (len(objs) == 2) == (arms == "phone")
    assert truth.pose == "sitting"


def test_hair_changes_the_head_only() -> None:
    short = make_person(0, BodyShape(sex="female", hair="short"), "standing", (0, 0), 0.0)[0][0].mesh.vertices
    long_ = make_person(0, BodyShape(sex="female", hair="long"), "standing", (0, 0), 0.0)[0][0].mesh.vertices
    assert len(long_) > len(short)
    seen = {tuple(x) for x in short.round(9)}
    extra = np.array([x for x in long_.round(9) if tuple(x) not in seen])
    assert 50 <= len(extra) <= 60  # one ellipsoid of 10 x 5 + 2 vertices
    assert extra[:, 2].min() > 1.25 and extra[:, 0].max() < 0.0  # behind the head and neck, above the shoulder blades


def test_carried_box_in_front() -> None:
    objs, truth = make_person(5, BodyShape(), "carrying", (0, 0), np.pi / 2, carried_size=(0.3, 0.4, 0.3))
    assert [o.cls for o in objs] == [ObjectClass.PERSON, ObjectClass.CARRIED]
    box = objs[1].mesh.vertices
    assert objs[1].person_id == -1
    assert box[:, 1].min() > 0.15  # facing +y: the box is in front of the chest
    assert 0.9 < box[:, 2].mean() < 1.3
    assert g.is_closed(objs[1].mesh)


def test_bad_arguments() -> None:
    shape = BodyShape()
    with pytest.raises(InputError, match="pose"):
        make_person(0, shape, "flying", (0, 0), 0.0)
    with pytest.raises(InputError, match="arms"):
        make_person(0, shape, "walking", (0, 0), 0.0, arms="crossed")
    with pytest.raises(InputError, match="height"):
        BodyShape(height=2.5)
    with pytest.raises(InputError, match="clothing"):
        BodyShape(clothing="kilt")


def test_sample_body_ranges_and_seed() -> None:
    shapes = [sample_body(np.random.default_rng(7)) for _ in range(2)]
    assert shapes[0] == shapes[1]
    rng = np.random.default_rng(1)
    many = [sample_body(rng) for _ in range(300)]
    heights = np.array([s.height for s in many])
    assert heights.min() >= 1.50 and heights.max() <= 1.95
    assert heights.std() > 0.07
    assert {s.clothing for s in many} == set(CLOTHING)


@pytest.mark.parametrize("n", [2, 3, 4, 5])
@pytest.mark.parametrize("arrangement", ["line", "row", "circle"])
def test_groups_have_the_requested_spacing(n: int, arrangement: str) -> None:
    rng = np.random.default_rng(n)
    for _ in range(10):
        members = place_group(rng, n, (2.0, 3.0), (0.4, 0.6), arrangement=arrangement)
        xy = np.array([m[0] for m in members])
        assert len(xy) == n
        dist = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
        np.fill_diagonal(dist, np.inf)
        nearest = dist.min(axis=1)
        assert np.all(nearest >= 0.4 - 1e-9) and np.all(nearest <= 0.6 + 1e-9)
        assert np.linalg.norm(xy.mean(axis=0) - [2.0, 3.0]) < 0.6


def test_a_row_faces_its_way_shoulder_to_shoulder_and_a_line_turns() -> None:
    # 0.45 m apart, less than a body's 0.5 m across the arms: a line turns its members' shoulders to fit, a row
    # (people posing for the camera) does not: every member faces the given way (4 deg of jitter), side by side
    rng = np.random.default_rng(7)
    facing = 0.3
    for _ in range(10):
        row = place_group(rng, 5, (2.0, 3.0), (0.45, 0.45), arrangement="row", yaw=facing)
        line = place_group(rng, 5, (2.0, 3.0), (0.45, 0.45), arrangement="line", yaw=facing)
        turn_row = np.degrees(np.abs(np.angle(np.exp(1j * (np.array([m[1] for m in row]) - facing)))))
        turn_line = np.degrees(np.abs(np.angle(np.exp(1j * (np.array([m[1] for m in line]) - facing)))))
        assert turn_row.max() < 15 and turn_line.min() > 20
        xy = np.array([m[0] for m in row])
        across = np.array([-np.sin(facing), np.cos(facing)])
        assert np.allclose(np.diff(xy @ across), 0.45) and np.allclose(xy @ np.array([np.cos(facing), np.sin(facing)]),
                                                                        np.dot([2.0, 3.0], [np.cos(facing), np.sin(facing)]))


def _inside(mesh, points: np.ndarray) -> np.ndarray:
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(mesh.vertices.astype(np.float32)),
                        o3d.core.Tensor(mesh.triangles.astype(np.uint32)))
    return scene.compute_occupancy(o3d.core.Tensor(points.astype(np.float32))).numpy() > 0


@pytest.mark.parametrize("arrangement", ["line", "circle"])
def test_group_bodies_do_not_overlap_above_the_hips(arrangement: str) -> None:
    rng = np.random.default_rng(3)
    for n in (2, 3, 4, 5):
        for _ in range(3):
            members = place_group(rng, n, (0.0, 0.0), (0.4, 0.6), arrangement=arrangement)
            bodies = [make_person(k, sample_body(rng), "standing", xy, yaw, arms="down", rng=rng)[0][0].mesh
                      for k, (xy, yaw) in enumerate(members)]
            for i, a in enumerate(bodies):
                for j, b in enumerate(bodies):
                    if i != j:
                        high = b.vertices[b.vertices[:, 2] > 1.1]
                        assert not _inside(a, high).any(), (arrangement, n, i, j)

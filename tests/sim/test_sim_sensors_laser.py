"""2D laser model: beam geometry, surface points, noise, no-return convention, mixed measurements."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim.laser import BENCHMARK_SCANNER, LEG_TRACKER_SCANNER, SICK_LMS200, Laser2D, LaserConfig, laser_pose
from lsn.sim.scene import Mesh, ObjectClass, Scene, SceneObject

_BOX = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                 [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])


def box(lo, hi) -> Mesh:
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = [[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0], [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]]
    return Mesh(np.array(v, float), _BOX)


def cylinder(x: float, y: float, r: float, z0: float, z1: float, n: int = 64) -> Mesh:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.column_stack([x + r * np.cos(a), y + r * np.sin(a)])
    v = np.vstack([np.column_stack([ring, np.full(n, z0)]), np.column_stack([ring, np.full(n, z1)]), [[x, y, z0], [x, y, z1]]])
    t = []
    for i in range(n):
        j = (i + 1) % n
        t += [[i, j, n + j], [i, n + j, n + i], [2 * n, j, i], [2 * n + 1, n + i, n + j]]
    return Mesh(v, np.array(t))


POSE = laser_pose(0.0, 0.0, 0.0, 0.30)


def test_beam_geometry_matches_the_config():
    scan = Laser2D().render(Scene("empty"), POSE, np.random.default_rng(0)).scan
    assert scan.n_beams == 361
    np.testing.assert_allclose(scan.angles()[[0, 180, -1]], [-np.pi / 2, 0.0, np.pi / 2], atol=1e-12)
    assert scan.range_max == 8.0 and not scan.valid().any()
    assert np.isinf(scan.ranges).all()  # LMS200 convention: no return = inf
    leg = Laser2D(LEG_TRACKER_SCANNER).render(Scene("empty"), POSE, np.random.default_rng(0)).scan
    assert leg.n_beams == 768 and leg.range_max == 11.0
    assert abs(np.degrees(leg.angles()[-1] - leg.angles()[0]) - 269.65) < 0.05
    assert (leg.ranges == 0.0).all() and not leg.valid().any()  # the leg_tracker bags write 0
    bench = Laser2D(BENCHMARK_SCANNER).render(Scene("empty"), POSE, np.random.default_rng(0)).scan
    assert bench.n_beams == 245
    np.testing.assert_allclose(np.degrees(bench.angles()[[0, -1]]), [-34.45, 51.33], atol=0.01)


def test_wall_noise_is_15_mm():
    s = Scene("wall")
    s.add(SceneObject("wall", ObjectClass.WALL, box((3.0, -20.0, 0.0), (3.2, 20.0, 2.5))))
    laser = Laser2D(dataclasses.replace(SICK_LMS200, dropout_prob=0.0))
    rng = np.random.default_rng(1)
    res = []
    for _ in range(6):
        frame = laser.render(s, POSE, rng)
        a = frame.scan.angles()
        ok = frame.scan.valid() & (np.abs(a) < np.radians(60))
        res.append(frame.scan.ranges[ok] - 3.0 / np.cos(a[ok]))
        assert (frame.object_class[ok] == int(ObjectClass.WALL)).all()
    res = np.concatenate(res)
    assert len(res) > 1000
    assert abs(np.std(res) - 0.015) < 0.0015 and abs(np.mean(res)) < 0.002


@pytest.mark.parametrize(("r", "d"), [(0.06, 1.5), (0.3, 4.0)])
def test_cylinder_gives_points_on_its_surface(r, d):
    s = Scene("pole")
    s.add(SceneObject("pole", ObjectClass.PILLAR, cylinder(d, 0.0, r, 0.0, 1.0)))
    laser = Laser2D()
    frame = laser.render(s, POSE, np.random.default_rng(2))
    pts, _, cls = frame.points_world()
    on = cls == int(ObjectClass.PILLAR)
    radial = np.hypot(pts[on, 0] - d, pts[on, 1])
    assert (np.abs(radial - r) < 3 * 0.015 + 0.002).all()
    np.testing.assert_allclose(pts[:, 2], 0.30)
    expected_beams = 2 * np.degrees(np.arcsin(r / d)) / 0.5
    assert abs(np.count_nonzero(frame.scan.valid()) - expected_beams) <= 2
    valid = frame.scan.valid()
    assert ((frame.object_class == int(ObjectClass.PILLAR)) | frame.mixed)[valid].all()


def test_mixed_measurements_lie_between_the_surfaces_and_carry_no_label():
    s = Scene("pole")
    s.add(SceneObject("wall", ObjectClass.WALL, box((4.0, -20.0, 0.0), (4.2, 20.0, 2.5))))
    for i in range(8):
        s.add(SceneObject(f"pole{i}", ObjectClass.PILLAR, cylinder(2.0, -1.0 + 0.27 * i, 0.05, 0.0, 1.0)))
    cfg = dataclasses.replace(SICK_LMS200, mixed_prob=1.0, beam_divergence_deg=0.5, noise_sigma=0.0, dropout_prob=0.0)
    frame = Laser2D(cfg).render(s, POSE, np.random.default_rng(3))
    m = frame.mixed
    assert m.sum() >= 8  # every pole edge is straddled by a beam now and then
    r = frame.scan.ranges[m]
    assert (r > 1.9).all() and (r < 4.0 / np.cos(frame.scan.angles()[m])).all()
    assert (np.abs(frame.scan.angles()[m]) < np.radians(30)).all()  # only at the poles, not on the slanted wall
    assert (frame.person_id[m] == -1).all() and (frame.object_class[m] == -1).all()
    clean = Laser2D(dataclasses.replace(cfg, n_sub_rays=1)).render(s, POSE, np.random.default_rng(3))
    assert not clean.mixed.any()


def test_footprint_beams_widen_a_thin_pole_and_mix_at_its_edges():
    s = Scene("pole")
    s.add(SceneObject("pole", ObjectClass.PILLAR, cylinder(2.0, 0.0, 0.03, 0.0, 1.0)))
    quiet = dict(noise_sigma=0.0, noise_sigma_per_m=0.0, dropout_prob=0.0)
    centre = Laser2D(dataclasses.replace(LEG_TRACKER_SCANNER, range_model="centre", n_sub_rays=1, **quiet))
    foot = Laser2D(dataclasses.replace(LEG_TRACKER_SCANNER, range_model="footprint", **quiet))
    assert foot.config.beam_divergence_deg == 1.0 and foot.config.n_sub_rays == 9
    pose = laser_pose(0.0, 0.0, 0.0, 0.25)
    fc = centre.render(s, pose, np.random.default_rng(0))
    ff = foot.render(s, pose, np.random.default_rng(0))
    n_c, n_f = fc.scan.valid().sum(), ff.scan.valid().sum()
    assert abs(n_c - np.degrees(2 * np.arcsin(0.03 / 2.0)) / np.degrees(0.006135923)) <= 1
    assert n_f >= n_c + 1  # a beam that half covers the pole still returns
    r = ff.scan.ranges[ff.scan.valid()]
    assert (r > 1.97 - 0.001).all() and (r < 2.03).all()
    assert (ff.object_class[ff.scan.valid()] == int(ObjectClass.PILLAR)).all()  # nothing behind: no mixing
    # with a wall behind, the beams over the pole's edges mix the two surfaces
    s.add(SceneObject("wall", ObjectClass.WALL, box((3.0, -20.0, 0.0), (3.2, 20.0, 2.5))))
    fw = foot.render(s, pose, np.random.default_rng(0))
    a = fw.scan.angles()
    m = fw.mixed & (np.abs(a) < np.radians(3))
    assert m.sum() >= 2
    assert ((fw.scan.ranges[m] > 1.97) & (fw.scan.ranges[m] < 3.0)).all()
    assert (fw.person_id[m] == -1).all() and (fw.object_class[m] == -1).all()
    assert not (fw.mixed & (np.abs(a) > np.radians(5))).any()  # the flat wall alone never mixes


def test_nearest_surface_beams_widen_a_pole_without_phantom_points_and_mix_a_little_behind_it():
    # the leg_tracker scanner's model: a beam reports the nearest surface covering 30 % of its footprint
    assert LEG_TRACKER_SCANNER.range_model == "nearest"
    s = Scene("pole")
    s.add(SceneObject("pole", ObjectClass.PILLAR, cylinder(2.0, 0.0, 0.03, 0.0, 1.0)))
    s.add(SceneObject("wall", ObjectClass.WALL, box((3.0, -20.0, 0.0), (3.2, 20.0, 2.5))))
    quiet = dict(noise_sigma=0.0, noise_sigma_per_m=0.0, dropout_prob=0.0)
    pose = laser_pose(0.0, 0.0, 0.0, 0.25)
    centre = Laser2D(dataclasses.replace(LEG_TRACKER_SCANNER, range_model="centre", n_sub_rays=1, **quiet))
    n_c = (centre.render(s, pose, np.random.default_rng(0)).object_class == int(ObjectClass.PILLAR)).sum()
    clean = Laser2D(dataclasses.replace(LEG_TRACKER_SCANNER, mixed_prob=0.0, **quiet)).render(s, pose, np.random.default_rng(0))
    r, cls = clean.scan.ranges, clean.object_class
    on_pole = cls == int(ObjectClass.PILLAR)
    assert on_pole.sum() >= n_c + 1  # a beam a third on the pole still reports the pole
    assert ((r[on_pole] > 1.969) & (r[on_pole] < 2.03)).all()
    assert not clean.mixed.any()
    # every other beam reports the wall (x = 3): no point between the two surfaces
    a = clean.scan.angles()
    wall = clean.scan.valid() & ~on_pole & (np.abs(clean.scan.angles()) < np.radians(60))
    assert wall.sum() > 300 and (cls[wall] == int(ObjectClass.WALL)).all()
    assert np.allclose((r * np.cos(a))[wall], 3.0, atol=2e-3)
    # mixed_prob 1: every beam straddling the pole's edge returns a mixed range, nearer the pole than the mean
    mix = Laser2D(dataclasses.replace(LEG_TRACKER_SCANNER, mixed_prob=1.0, **quiet)).render(s, pose, np.random.default_rng(0))
    m = mix.mixed
    assert 2 <= m.sum() <= 8 and (np.abs(a[m]) < np.radians(2)).all()
    assert ((mix.scan.ranges[m] > 2.0) & (mix.scan.ranges[m] < 3.0)).all()
    assert (mix.person_id[m] == -1).all() and (mix.object_class[m] == -1).all()
    # energy weighting (1 / t^2) pulls a half-and-half beam nearer than the midpoint 2.5 m
    assert np.median(mix.scan.ranges[m]) < 2.5


def test_grazing_beams_drop_out():
    s = Scene("corridor")
    s.add(SceneObject("wall", ObjectClass.WALL, box((-1.0, 1.0, 0.0), (30.0, 1.2, 2.5))))
    cfg = dataclasses.replace(SICK_LMS200, range_max=30.0, dropout_prob=0.0)
    frame = Laser2D(cfg).render(s, POSE, np.random.default_rng(4))
    a = frame.scan.angles()
    inc = np.degrees(np.pi / 2 - a)  # incidence angle on the wall y = 1 of a beam at angle a > 0
    ok = frame.scan.valid()
    assert ok[(a > 0) & (inc < 75)].all()
    assert not ok[(a > 0) & (inc > 89.5)].any()


def test_seeded_scans_repeat():
    s = Scene("pole")
    s.add(SceneObject("pole", ObjectClass.PILLAR, cylinder(2.0, 0.0, 0.2, 0.0, 1.0)))
    a = Laser2D().render(s, POSE, np.random.default_rng(7)).scan.ranges
    b = Laser2D().render(s, POSE, np.random.default_rng(7)).scan.ranges
    c = Laser2D().render(s, POSE, np.random.default_rng(8)).scan.ranges
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_pose_and_config_checks():
    p = laser_pose(1.0, 2.0, np.pi / 2, 0.4)
    np.testing.assert_allclose(p[:3, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(p[:3, 3], [1.0, 2.0, 0.4])
    np.testing.assert_allclose(Laser2D().pose_at(0, 0, 0)[2, 3], 0.30)
    with pytest.raises(InputError):
        LaserConfig(n_beams=0)
    with pytest.raises(InputError):
        LaserConfig(range_min=3.0, range_max=2.0)
    with pytest.raises(InputError, match="odd"):
        LaserConfig(n_sub_rays=2)
    with pytest.raises(InputError, match="4x4"):
        Laser2D().render(Scene("x"), np.eye(3), np.random.default_rng(0))

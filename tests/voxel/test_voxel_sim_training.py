"""Simulated training images for the voxel CNN: known rooms and their labels, seeds, the training command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim.camera import KINECT_V2, DepthSensorRig
from lsn.sim.furniture import coat_stand, shelf
from lsn.sim.motion import PeopleTrack, Stander
from lsn.sim.multi import ceiling_sensor_poses
from lsn.sim.people import sample_body
from lsn.sim.rooms import make_scene
from lsn.studies.voxel_training import label_candidates, room_detector_config, simulated_images


def _room(rng: np.random.Generator, person_xy, extra=()):
    """A bare 6 x 6 m room (walls, floor, ceiling) with one person standing at ``person_xy`` and ``extra`` objects;
    positions from the room's centre."""
    base = make_scene("laboratory_empty", rng, size=(6.0, 6.0), clutter=0.0)
    lo, hi = base.bounds_min, base.bounds_max
    base.objects = [o for o in base.objects if o.cls.name in ("FLOOR", "CEILING", "WALL")]
    for objs in extra:
        for o in objs:
            base.add(o)
    centre = 0.5 * (lo[:2] + hi[:2])
    stander = Stander(0, sample_body(rng), centre + np.asarray(person_xy, dtype=float), 0.3, "standing")
    scene = PeopleTrack([stander]).scene_at(base, 0.0)
    rig = DepthSensorRig(ceiling_sensor_poses(lo, hi, 4), KINECT_V2)
    return rig.render(scene, rng), room_detector_config(lo, hi), centre


def test_a_person_is_human_and_a_coat_stand_is_not():
    rng = np.random.default_rng(0)
    frame, cfg, c = _room(rng, (-1.0, 0.5), [coat_stand(np.array([3.0 + 1.2, 3.0 - 1.0]), height=1.8)])
    got = label_candidates(frame, cfg)
    assert len(got.images) == len(got.labels) == len(got.centres) == 2 * (got.stats["human"] + got.stats["not_human"])
    by_label = {lab: np.array([c[:2] for c, y in zip(got.centres, got.labels) if y == lab]) for lab in (0, 1)}
    # one Human candidate (two views) at the person, one NotHuman at the stand
    assert got.stats["human"] == 1 and len(by_label[1]) == 2
    np.testing.assert_allclose(by_label[1] - c, [[-1.0, 0.5]] * 2, atol=0.25)
    assert np.min(np.linalg.norm(by_label[0] - c - [1.2, -1.0], axis=1)) < 0.25
    assert got.stats["mixed"] == 0


def test_a_person_merged_with_furniture_is_left_out_not_called_nothuman():
    rng = np.random.default_rng(1)
    # the person stands with the back against a shelf (open to +x, its front at x = 0.175 m): one cluster of both
    frame, cfg, c = _room(rng, (0.38, 0.0), [shelf(np.array([3.0, 3.0]), 0.0, width=1.0, depth=0.35, height=1.8)])
    got = label_candidates(frame, cfg)
    assert got.stats["human"] == 0 and got.stats["mixed"] == 1
    assert 1 not in got.labels and not any(np.linalg.norm(q[:2] - c - [0.38, 0.0]) < 0.3 for q in got.centres)
    paper = label_candidates(frame, cfg, mixed_share=None)  # the paper's rule: anything not a whole person
    assert paper.stats["not_human"] == got.stats["not_human"] + 1 and paper.stats["mixed"] == 0


def test_simulated_images_are_seeded_and_balanced():
    a = simulated_images(3, seed=11)
    b = simulated_images(3, seed=11)
    assert len(a.images) == len(b.images) == len(a.labels) > 0
    assert all(np.array_equal(x, y) for x, y in zip(a.images, b.images))
    np.testing.assert_array_equal(a.labels, b.labels)
    assert a.stats["frames"] == 3 and sum(a.stats["rooms"].values()) == 3
    assert a.stats["not_human"] <= 6 * 3  # at most max_negatives a frame
    c = simulated_images(3, seed=12)
    assert len(c.images) != len(a.images) or not all(np.array_equal(x, y) for x, y in zip(a.images, c.images))
    for bad in ({"n_frames": -1}, {"n_frames": 1, "kinds": ("moon",)}, {"n_frames": 1, "empty_share": 2.0}):
        with pytest.raises(InputError):
            simulated_images(**bad)


def test_the_training_command_adds_simulated_rooms(real_file, tmp_path, capsys):
    pytest.importorskip("torch")
    from lsn.cli import main
    from lsn.voxel.training import list_names, read_name_list, split_indices

    folder = real_file("voxel", "dybedal")
    names, labels = list_names(folder, read_name_list(folder / "indoor_first_set.txt"))
    lst = tmp_path / "few.txt"
    lst.write_text("\n".join(names[i] for i in split_indices(labels, [0.03, 0.97], 1)[0]) + "\n")
    assert main(["train", "voxel-images", str(folder), "--out", str(tmp_path / "m"), "--list", str(lst), "--epochs", "1",
                 "--threads", "1", "--sim-frames", "2", "--sim-seed", "3"]) == 0
    out = capsys.readouterr().out
    meta = json.loads((tmp_path / "m.json").read_text())["extra"]["training_data"]
    sim = simulated_images(2, seed=3)
    assert meta["simulated"]["n_images"] == len(sim.images) > 0
    assert meta["simulated"]["n_human_images"] == int(sim.labels.sum())
    assert f"on {meta['n_train'] + len(sim.images)} images" in out

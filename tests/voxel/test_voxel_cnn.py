"""The CNN: network shapes, resizing onto the input, training determinism, safe persistence, no-torch behaviour."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from lsn.errors import InputError, ModelFileError, NotFittedError, OptionalDependencyError
from lsn.voxel.cnn import PRESETS, CnnConfig, TrainConfig, VoxelImageClassifier, build_network, model_paths, to_canvas

torch = pytest.importorskip("torch")  # CI installs the cnn extra (.ci/setup), so this always runs there


def _toy_images(n: int, seed: int) -> tuple[list[np.ndarray], np.ndarray]:
    """Tall thin bars (label 1) and low wide blobs (label 0) of varying size."""
    rng = np.random.default_rng(seed)
    imgs, labels = [], []
    for k in range(n):
        if k % 2:
            h, w = rng.integers(35, 48), rng.integers(10, 20)
        else:
            h, w = rng.integers(14, 24), rng.integers(25, 45)
        imgs.append(rng.uniform(0.2, 1.0, (h, w)))
        labels.append(k % 2)
    return imgs, np.array(labels)


TINY = TrainConfig(epochs=6, batch_size=8, learning_rate=0.02, seed=1, threads=1)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_every_preset_maps_images_of_any_size_to_two_logits(name):
    cnn = PRESETS[name].cnn
    net = build_network(cnn).eval()
    from lsn.voxel.cnn import _batch

    canvas, sizes = to_canvas([np.ones((45, 25)), np.ones((14, 7)), np.ones((59, 51))])
    x = _batch(torch, canvas, sizes, cnn, None)
    assert tuple(x.shape) == (3, cnn.channels, cnn.input_size, cnn.input_size)
    assert tuple(net(x).shape) == (3, 2)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_inference_pooling_gives_exactly_the_network_outputs(name):
    # eval_forward replaces each 2x2 max pooling by element-wise maxima: bit-identical logits,
    # also for odd feature-map sides (floor mode drops the last row / column).
    from lsn.voxel.cnn import _batch, _max_pool_2x2, eval_forward

    torch.manual_seed(3)
    cnn = PRESETS[name].cnn
    net = build_network(cnn).eval()
    rng = np.random.default_rng(0)
    canvas, sizes = to_canvas([rng.uniform(0, 1, (rng.integers(5, 60), rng.integers(5, 60))) for _ in range(7)])
    x = _batch(torch, canvas, sizes, cnn, None)
    with torch.inference_mode():
        assert torch.equal(eval_forward(torch, net, x), net(x))
        odd = torch.from_numpy(rng.normal(size=(3, 4, 13, 9)).astype(np.float32))
        assert torch.equal(_max_pool_2x2(torch, odd), torch.nn.functional.max_pool2d(odd, 2, 2))


def test_native_input_keeps_one_pixel_per_voxel_centred_and_stretch_fills_the_input():
    from lsn.voxel.cnn import _batch

    img = np.zeros((10, 7))
    img[0, 0], img[9, 6] = 1.0, 0.5
    canvas, sizes = to_canvas([img])
    out = _batch(torch, canvas, sizes, CnnConfig(input_size=16, resize="native"), None)[0, 0].numpy()
    # 10 x 7 centred on 16 x 16: rows 3..12, columns 4..10, values unchanged
    assert out[3, 4] == pytest.approx(1.0) and out[12, 10] == pytest.approx(0.5)
    assert np.count_nonzero(out > 1e-6) == 2
    out = _batch(torch, canvas, sizes, CnnConfig(input_size=20, resize="stretch"), None)[0, 0].numpy()
    assert out[:2, :2].max() > 0.3 and out[-2:, -2:].max() > 0.15  # corners reach the input's corners


@pytest.mark.slow
def test_training_is_deterministic_and_learns_a_separable_toy_problem():
    imgs, y = _toy_images(48, 0)
    a = VoxelImageClassifier(CnnConfig(input_size=32, widths=(8, 16)), TINY).fit(imgs, y)
    b = VoxelImageClassifier(CnnConfig(input_size=32, widths=(8, 16)), TINY).fit(imgs, y)
    sa, sb = a.network_.state_dict(), b.network_.state_dict()
    assert list(sa) == list(sb) and len(sa) >= 4  # weights and biases of two convolutions at least
    for k in sa:
        assert torch.equal(sa[k], sb[k]), k
    test_imgs, test_y = _toy_images(40, 1)
    assert np.mean(a.predict(test_imgs) == test_y) >= 0.9
    p = a.predict_proba(test_imgs)
    assert p.shape == (40, 2) and np.allclose(p.sum(1), 1.0)


def test_save_load_round_trip_gives_equal_outputs(tmp_path):
    imgs, y = _toy_images(48, 2)
    model = VoxelImageClassifier(CnnConfig(input_size=32), TrainConfig(epochs=1, batch_size=16, threads=1)).fit(imgs, y)
    path = model.save(tmp_path / "m")
    assert path.name == "m.npz" and (tmp_path / "m.json").is_file()
    loaded = VoxelImageClassifier.load(tmp_path / "m.npz")
    np.testing.assert_array_equal(loaded.predict_proba(imgs), model.predict_proba(imgs))
    assert loaded.cnn_ == model.cnn_
    # The tensors are a plain npz: readable without pickle, without torch.
    with np.load(path, allow_pickle=False) as data:
        assert "0.weight" in data.files


def test_tampered_or_mismatching_model_files_are_refused(tmp_path):
    imgs, y = _toy_images(32, 3)
    model = VoxelImageClassifier(CnnConfig(input_size=32), TrainConfig(epochs=1, batch_size=16, threads=1)).fit(imgs, y)
    npz, meta = model_paths(model.save(tmp_path / "m"))
    good_npz, good_meta = npz.read_bytes(), meta.read_text()

    # changed weights: checksum mismatch
    with np.load(npz) as d:
        arrays = {k: d[k] for k in d.files}
    arrays["0.weight"] = arrays["0.weight"] + 1.0
    np.savez(npz, **arrays)
    with pytest.raises(ModelFileError, match="checksum"):
        VoxelImageClassifier.load(npz)
    # truncated file
    npz.write_bytes(good_npz[:100])
    with pytest.raises(ModelFileError):
        VoxelImageClassifier.load(npz)
    npz.write_bytes(good_npz)
    # an architecture that does not fit the tensors (checksum made consistent, so the shapes are what fail)
    m = json.loads(good_meta)
    m["cnn"]["input_size"] = 48
    meta.write_text(json.dumps(m))
    with pytest.raises(ModelFileError, match="shape"):
        VoxelImageClassifier.load(npz)
    # unknown config keys, other formats, missing files
    m = json.loads(good_meta)
    m["cnn"]["dropout"] = 0.5
    meta.write_text(json.dumps(m))
    with pytest.raises(ModelFileError, match="dropout"):
        VoxelImageClassifier.load(npz)
    meta.write_text(json.dumps({"format": "something.else"}))
    with pytest.raises(ModelFileError, match="not a lsn.voxel.cnn model"):
        VoxelImageClassifier.load(npz)
    meta.write_text("{not json")
    with pytest.raises(ModelFileError, match="JSON"):
        VoxelImageClassifier.load(npz)
    with pytest.raises(ModelFileError, match="not found"):
        VoxelImageClassifier.load(tmp_path / "absent.npz")


def test_misuse_errors():
    with pytest.raises(NotFittedError):
        VoxelImageClassifier().predict([np.ones((20, 10))])
    with pytest.raises(InputError, match="one label per image"):
        VoxelImageClassifier().fit([np.ones((20, 10))], [1, 0])
    with pytest.raises(InputError, match=r"images\[0\]"):
        VoxelImageClassifier().fit([np.full((20, 10), 2.0)], [1])


def test_without_torch_lsn_works_and_the_cnn_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", None)  # `import torch` now raises ImportError
    with pytest.raises(OptionalDependencyError, match=r"pip install torch==2\.13\.0"):
        VoxelImageClassifier().fit([np.ones((20, 10))] * 2, [1, 0])
    with pytest.raises(OptionalDependencyError, match="torch"):
        VoxelImageClassifier.load("whatever.npz")
    # In a fresh interpreter without torch: lsn and every voxel module import, and the torch-free stages run.
    # torch is hidden as an uninstalled package is: no entry in sys.modules (a None entry there breaks
    # scipy, which takes any 'torch' key for the module), and `import torch` raises ModuleNotFoundError.
    code = (
        "import sys\n"
        "class NoTorch:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.partition('.')[0] == 'torch':\n"
        "            raise ModuleNotFoundError(f'No module named {name!r}', name=name)\n"
        "sys.meta_path.insert(0, NoTorch())\n"
        "import numpy as np, lsn, lsn.voxel, lsn.cli.voxel, lsn.cli.bench_voxel, lsn.voxel.training\n"
        "from lsn.voxel import merge_clouds, cluster_voxels, flatten_cluster, VoxelCnnDetector\n"
        "from lsn.errors import OptionalDependencyError\n"
        "pts = np.array([[0.5, 0.5, 1.0]] * 3)\n"
        "c = merge_clouds([pts], [np.eye(4)])\n"
        "assert c.intensity.sum() > 0\n"
        "try:\n"
        "    VoxelCnnDetector.default()\n"
        "except OptionalDependencyError as e:\n"
        "    print('OK', e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("OK") and "pip install torch==2.13.0" in out.stdout

"""The CNN that tells 'Human' from 'NotHuman' in flattened cluster images.

Two presets of one network family (Table 1 of the paper): three blocks of a 3x3
convolution (16, 32, 64 filters, padding 1), batch norm and ReLU, with 2x2 max
pooling after the first two, then one fully connected layer with two outputs.

* ``PAPER``: the paper's input, the image stretched to 224 x 224 and replicated over
  three channels; trained by SGD with momentum and augmented by rotation up to
  +-90 deg, reflection about the vertical axis and shear.
* ``NATIVE``: the same blocks on the image at its native scale (one pixel per
  voxel), centred on a 48 x 48 single-channel canvas (images larger than that are
  shrunk to fit), so that the physical size of the cluster stays visible to the
  network; milder augmentation (reflection, +-10 deg, small shear).

Resizing and augmentation are one affine ``grid_sample`` per batch from a fixed
64 x 64 canvas holding each image in its top-left corner.

PyTorch is an optional extra: this module imports without it, and every function
that needs it raises :class:`~lsn.errors.OptionalDependencyError` saying how to
install it. Saved models are a ``.npz`` of the network's tensors (read with
``allow_pickle=False``) plus a ``.json`` of metadata; nothing in them can run code. A model
of another format version or lsn minor version is refused (the one rule of
:func:`lsn.model_file.check_version`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import logging
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from lsn import __version__
from lsn.config import field, from_dict, to_dict
from lsn.errors import ConfigError, DataFileError, InputError, ModelFileError, NotFittedError, OptionalDependencyError
from lsn.limits import parse_json, read_text
from lsn.model_file import check_version
from lsn.npz import read_npz

logger = logging.getLogger(__name__)

CLASS_NAMES: tuple[str, str] = ("NotHuman", "Human")
"""Output order of the network: label 0 is 'NotHuman', label 1 is 'Human'."""

CANVAS = 64
"""Side of the canvas an image is placed on before resizing; the real images are at most 51 x 59."""

MODEL_FORMAT = "lsn.voxel.cnn"
MODEL_FORMAT_VERSION = 1
_RETRAIN = "retrain with `lsn train voxel-images`"
TORCH_INSTALL = "pip install torch==2.13.0"


def require_torch() -> Any:
    """Import and return ``torch``, or raise :class:`OptionalDependencyError` naming the install command."""
    try:
        import torch
    except ImportError as exc:
        raise OptionalDependencyError(
            f"the voxel CNN needs PyTorch, which is not installed: {TORCH_INSTALL} "
            "(the CPU build; or `pip install lsn[cnn]`)"
        ) from exc
    return torch


@contextlib.contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """Run the block with ``n`` torch CPU threads (0: torch's own setting), then restore the caller's."""
    if n <= 0:
        yield
        return
    torch = require_torch()
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


MAX_INPUT_SIZE = 1024
MAX_BLOCKS = 8
MAX_WIDTH = 1024
MAX_PARAMETERS = 50_000_000  # 200 MB of float32; the presets have 0.03 and 3.2 million


@dataclass(frozen=True)
class CnnConfig:
    """Architecture and input layout of the classifier."""

    input_size: int = field(48, description="side of the square network input (px)")
    channels: int = field(1, description="input channels: 3 replicates the grey image as RGB (the paper), 1 keeps it grey")
    resize: Literal["stretch", "native"] = field(
        "native",
        description="'stretch': scale the image to fill the input (the paper); "
        "'native': keep one pixel per voxel, centred, shrunk only if larger than the input",
    )
    widths: tuple[int, ...] = field((16, 32, 64), description="filters of each conv block")
    pool_last: bool = field(False, description="max-pool after the last conv block too (the paper does not)")

    def __post_init__(self) -> None:
        if self.input_size < 8 or self.channels not in (1, 3) or not self.widths:
            raise ConfigError(f"bad CnnConfig: input_size {self.input_size}, channels {self.channels}, widths {self.widths}")
        # bounds on what the network allocates (a model description must not make lsn allocate gigabytes)
        if self.input_size > MAX_INPUT_SIZE or len(self.widths) > MAX_BLOCKS or not all(1 <= w <= MAX_WIDTH for w in self.widths):
            raise ConfigError(
                f"bad CnnConfig: input_size {self.input_size} (at most {MAX_INPUT_SIZE}), widths {self.widths} "
                f"(at most {MAX_BLOCKS} blocks of 1..{MAX_WIDTH} filters)"
            )
        pools = len(self.widths) - 1 + int(self.pool_last)
        if self.input_size >> pools < 1:
            raise ConfigError(f"bad CnnConfig: an input of {self.input_size} px is pooled {pools} times, to nothing")
        if self.n_parameters() > MAX_PARAMETERS:
            raise ConfigError(f"bad CnnConfig: {self.n_parameters():,} parameters, more than {MAX_PARAMETERS:,}")

    def n_parameters(self) -> int:
        """Number of parameters of :func:`build_network` of this config (weights, biases, batch-norm state)."""
        n, c, side = 0, self.channels, self.input_size
        for i, width in enumerate(self.widths):
            n += c * width * 9 + width + 4 * width + 1  # conv weight and bias; batch norm weight, bias, mean, var, count
            if i < len(self.widths) - 1 or self.pool_last:
                side //= 2
            c = width
        return n + (c * side * side + 1) * len(CLASS_NAMES)


@dataclass(frozen=True)
class TrainConfig:
    """Training of the classifier (SGD with momentum) and its augmentation."""

    epochs: int = field(30, description="passes over the training images")
    batch_size: int = field(64, description="images per SGD step")
    learning_rate: float = field(0.02, description="initial SGD learning rate (cosine-annealed to 0 over the epochs)")
    momentum: float = field(0.9, description="SGD momentum")
    weight_decay: float = field(1e-4, description="L2 weight decay")
    augment: bool = field(True, description="augment the training images")
    rotation_deg: float = field(10.0, description="random rotation, uniform in +-this (deg)")
    shear_deg: float = field(5.0, description="random horizontal shear, uniform in +-this (deg)")
    reflect: bool = field(True, description="random reflection about the vertical axis")
    seed: int = field(0, description="seed of initialisation, shuffling and augmentation")
    threads: int = field(0, description="torch CPU threads (0: leave torch's default)")
    schedule: Literal["cosine", "plateau"] = field(
        "cosine",
        description="'cosine': the learning rate annealed to 0 over `epochs`; 'plateau': divided by 10 "
        "after `lr_patience` epochs without a lower validation loss (needs validation data)",
    )
    lr_patience: int = field(2, description="'plateau' schedule: epochs without a lower validation loss before lr / 10")
    patience: int = field(
        0, description="early stopping: stop after this many epochs without a lower validation loss and keep "
        "the best epoch's weights (0: train all `epochs`; needs validation data)",
    )

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 2 or self.patience < 0 or self.lr_patience < 0:
            raise ConfigError(f"bad TrainConfig: epochs {self.epochs}, batch_size {self.batch_size}, "
                              f"patience {self.patience}, lr_patience {self.lr_patience}")
        if self.schedule not in ("cosine", "plateau"):
            raise ConfigError(f"bad TrainConfig: schedule {self.schedule!r} (known: cosine, plateau)")

    def trajectory_key(self) -> dict[str, Any]:
        """The settings that decide the weights after each epoch (a checkpoint is resumed only when they agree).

        Not the stopping rule (``patience``; ``epochs`` under the 'plateau' schedule, where it only says where to
        stop) and not ``threads``, so a stopped run can be continued with a larger budget.
        """
        d = to_dict(self)
        for k in ("patience", "threads") + (("epochs",) if self.schedule == "plateau" else ()):
            d.pop(k)
        return d


@dataclass(frozen=True)
class Preset:
    """A named classifier configuration."""

    name: str
    description: str
    cnn: CnnConfig
    train: TrainConfig


PRESETS: dict[str, Preset] = {
    "paper": Preset(
        "paper",
        "Table 1 of the paper: 224x224x3 stretched input, conv 16/32/64, SGDM, rotation +-90, reflection, shear",
        CnnConfig(input_size=224, channels=3, resize="stretch"),
        TrainConfig(epochs=8, batch_size=32, learning_rate=0.01, rotation_deg=90.0, shear_deg=10.0),
    ),
    "native": Preset(
        "native",
        "the same blocks at the images' native scale: 48x48x1 canvas, one pixel per 4 cm voxel",
        CnnConfig(input_size=48, channels=1, resize="native"),
        TrainConfig(epochs=15, batch_size=64, learning_rate=0.02, rotation_deg=10.0, shear_deg=5.0),
    ),
}


def _check_images(images: Sequence[np.ndarray], name: str = "images") -> list[np.ndarray]:
    out = []
    for i, img in enumerate(images):
        a = np.asarray(img)
        if a.ndim != 2 or a.shape[0] < 1 or a.shape[1] < 1:
            raise InputError(f"{name}[{i}] must be a non-empty 2-D grey image, got shape {a.shape}")
        a = a.astype(np.float32) / 255.0 if a.dtype == np.uint8 else a.astype(np.float32)
        if not np.all(np.isfinite(a)) or a.min() < 0 or a.max() > 1:
            raise InputError(f"{name}[{i}] must hold values in [0, 1] (float) or 0..255 (uint8)")
        out.append(a)
    return out


def to_canvas(images: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Place grey images in the top-left corner of 64 x 64 canvases.

    Parameters
    ----------
    images : sequence of 2-D arrays, float in [0, 1] or uint8
        Images larger than the canvas are shrunk (keeping their aspect) to fit.

    Returns
    -------
    canvas : ndarray of shape (n, 64, 64), float32
    sizes : ndarray of shape (n, 2), int
        (height, width) of each image on its canvas.
    """
    imgs = _check_images(images)
    canvas = np.zeros((len(imgs), CANVAS, CANVAS), dtype=np.float32)
    sizes = np.zeros((len(imgs), 2), dtype=np.int64)
    for i, a in enumerate(imgs):
        if max(a.shape) > CANVAS:
            a = _shrink(a, CANVAS / max(a.shape))
        h, w = a.shape
        canvas[i, :h, :w] = a
        sizes[i] = (h, w)
    return canvas, sizes


def _shrink(a: np.ndarray, factor: float) -> np.ndarray:
    from scipy import ndimage

    out = ndimage.zoom(a, factor, order=1)
    return np.clip(out[:CANVAS, :CANVAS], 0.0, 1.0).astype(np.float32)


def _affine(sizes: np.ndarray, cnn: CnnConfig, aug: np.ndarray | None) -> np.ndarray:
    """Affine matrices (n, 2, 3) mapping output coordinates to canvas coordinates (align_corners=False).

    ``aug`` (n, 2, 2) is applied in output coordinates first (rotation, shear, flip).
    """
    h = sizes[:, 0].astype(np.float64)
    w = sizes[:, 1].astype(np.float64)
    if cnn.resize == "stretch":
        span_x, span_y = w, h
    else:
        span = np.maximum(float(cnn.input_size), np.maximum(h, w))
        span_x = span_y = span
    off_x = np.floor((span_x - w) / 2.0)
    off_y = np.floor((span_y - h) / 2.0)
    theta = np.zeros((len(sizes), 2, 3))
    scale = np.zeros((len(sizes), 2, 2))
    scale[:, 0, 0] = span_x / CANVAS
    scale[:, 1, 1] = span_y / CANVAS
    theta[:, :, :2] = scale if aug is None else scale @ aug
    theta[:, 0, 2] = (span_x - 2 * off_x) / CANVAS - 1.0
    theta[:, 1, 2] = (span_y - 2 * off_y) / CANVAS - 1.0
    return theta


def _random_aug(n: int, train: TrainConfig, rng: np.random.Generator) -> np.ndarray:
    ang = np.deg2rad(rng.uniform(-train.rotation_deg, train.rotation_deg, n))
    shear = np.tan(np.deg2rad(rng.uniform(-train.shear_deg, train.shear_deg, n)))
    flip = np.where(rng.random(n) < 0.5, -1.0, 1.0) if train.reflect else np.ones(n)
    c, s = np.cos(ang), np.sin(ang)
    rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    sh = np.zeros((n, 2, 2))
    sh[:, 0, 0] = 1.0
    sh[:, 1, 1] = 1.0
    sh[:, 0, 1] = shear
    fl = np.zeros((n, 2, 2))
    fl[:, 0, 0] = flip
    fl[:, 1, 1] = 1.0
    return rot @ sh @ fl


def _batch(torch: Any, canvas: np.ndarray, sizes: np.ndarray, cnn: CnnConfig, aug: np.ndarray | None) -> Any:
    """Network input (n, channels, s, s) from canvases: resize (+ augmentation) by one grid_sample."""
    f = torch.nn.functional
    x = torch.from_numpy(np.ascontiguousarray(canvas[:, None]))
    theta = torch.from_numpy(_affine(sizes, cnn, aug).astype(np.float32))
    grid = f.affine_grid(theta, [len(canvas), 1, cnn.input_size, cnn.input_size], align_corners=False)
    out = f.grid_sample(x, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    if cnn.channels == 3:
        out = out.expand(-1, 3, -1, -1).contiguous()
    return out


def build_network(cnn: CnnConfig) -> Any:
    """The ``torch.nn.Sequential`` of ``cnn`` (uninitialised seed: call ``torch.manual_seed`` first)."""
    torch = require_torch()
    nn = torch.nn
    layers: list[Any] = []
    c, side = cnn.channels, cnn.input_size
    for i, width in enumerate(cnn.widths):
        layers += [nn.Conv2d(c, width, 3, padding=1), nn.BatchNorm2d(width), nn.ReLU(inplace=True)]
        if i < len(cnn.widths) - 1 or cnn.pool_last:
            layers.append(nn.MaxPool2d(2, 2))
            side //= 2
        c = width
    layers += [nn.Flatten(), nn.Linear(c * side * side, len(CLASS_NAMES))]
    return nn.Sequential(*layers)


def _max_pool_2x2(torch: Any, x: Any) -> Any:
    """``max_pool2d(x, 2, 2)`` (floor mode) as two element-wise maxima of strided views.

    The same values (a maximum is exact), several times faster than torch's NCHW CPU kernel on
    these small batches (4 ms of a 10 ms forward pass of 20 native images).
    """
    h, w = x.shape[-2] // 2 * 2, x.shape[-1] // 2 * 2
    rows = torch.maximum(x[..., 0:h:2, :], x[..., 1:h:2, :])
    return torch.maximum(rows[..., 0:w:2], rows[..., 1:w:2])


def eval_forward(torch: Any, net: Any, x: Any) -> Any:
    """``net(x)`` in eval mode, with each 2x2 / stride-2 max pooling done by :func:`_max_pool_2x2`.

    Training keeps ``torch.nn.MaxPool2d`` (its gradient goes to one element of a tie, that of the
    element-wise maxima is split), so only inference takes this path.
    """
    pool = torch.nn.MaxPool2d
    for layer in net:
        if isinstance(layer, pool) and layer.kernel_size in (2, (2, 2)) and layer.stride in (2, (2, 2)) \
                and layer.padding in (0, (0, 0)) and layer.dilation in (1, (1, 1)) and not layer.ceil_mode:
            x = _max_pool_2x2(torch, x)
        else:
            x = layer(x)
    return x


class VoxelImageClassifier:
    """Human / NotHuman classifier of flattened cluster images (scikit-learn style).

    Parameters
    ----------
    cnn : CnnConfig, optional
        Architecture; default the ``native`` preset.
    train : TrainConfig, optional
        Training settings; default the ``native`` preset.
    show_progress : bool
        Log one line per epoch at INFO level.
    warm_start : bool
        When fitted already, ``fit`` goes on training the current network (fine-tuning, e.g.
        on a new environment's images) instead of starting from a fresh initialisation.

    Attributes
    ----------
    network_ : torch.nn.Sequential
        The trained network (after ``fit`` or ``load``).
    history_ : list of dict
        Per epoch: ``epoch``, ``loss``, ``train_accuracy``, ``val_accuracy`` (when validation data were given), ``seconds``.
    train_seconds_ : float
    """

    def __init__(self, cnn: CnnConfig | None = None, train: TrainConfig | None = None, show_progress: bool = True,
                 warm_start: bool = False):
        self.cnn = cnn
        self.train = train
        self.show_progress = show_progress
        self.warm_start = warm_start

    @classmethod
    def from_preset(cls, name: str, **train_overrides: Any) -> VoxelImageClassifier:
        """A classifier of preset ``name`` ('paper' or 'native'); ``train_overrides`` replace TrainConfig fields."""
        if name not in PRESETS:
            raise ConfigError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}")
        p = PRESETS[name]
        try:
            train = dataclasses.replace(p.train, **train_overrides)
        except TypeError as exc:
            raise ConfigError(f"bad TrainConfig override: {exc}") from exc
        return cls(p.cnn, train)

    @property
    def cnn_(self) -> CnnConfig:
        return self.cnn or PRESETS["native"].cnn

    @property
    def train_(self) -> TrainConfig:
        return self.train or PRESETS["native"].train

    def fit(
        self,
        images: Sequence[np.ndarray],
        labels: Sequence[int] | np.ndarray,
        validation: tuple[Sequence[np.ndarray], Sequence[int] | np.ndarray] | None = None,
        checkpoint: str | Path | None = None,
    ) -> VoxelImageClassifier:
        """Train on grey ``images`` with ``labels`` (1 = Human, 0 = NotHuman); returns self.

        Deterministic for a given ``train.seed`` on the CPU. With ``validation`` each epoch records the
        validation loss and accuracy; ``train.patience`` > 0 stops once the validation loss has not
        fallen for that many epochs and keeps the weights of the best epoch (``best_epoch_``).

        ``checkpoint``: a file written after every epoch (network, optimiser, schedule, random state,
        history); a later ``fit`` with the same data and :meth:`TrainConfig.trajectory_key` resumes
        from it and gives the weights an uninterrupted run gives. A checkpoint of other data or
        settings is replaced.
        """
        torch = require_torch()
        cnn, tr = self.cnn_, self.train_
        y = np.asarray(labels, dtype=np.int64)
        if y.ndim != 1 or len(y) != len(images) or len(y) == 0:
            raise InputError(f"need one label per image, got {len(y)} labels for {len(images)} images")
        if not np.isin(y, (0, 1)).all():
            raise InputError("labels must be 0 (NotHuman) or 1 (Human)")
        if validation is None and (tr.patience or tr.schedule == "plateau"):
            raise InputError("early stopping (patience > 0) and the 'plateau' schedule need validation data")
        canvas, sizes = to_canvas(images)
        val = None
        if validation is not None:
            vc, vs = to_canvas(validation[0])
            val = (vc, vs, np.asarray(validation[1], dtype=np.int64))
        if tr.threads:
            torch.set_num_threads(tr.threads)
        torch.manual_seed(tr.seed)
        rng = np.random.default_rng(tr.seed)
        previous = getattr(self, "network_", None)
        warm = self.warm_start and previous is not None
        net = previous if warm else build_network(cnn)
        opt = torch.optim.SGD(net.parameters(), lr=tr.learning_rate, momentum=tr.momentum, weight_decay=tr.weight_decay)
        steps_per_epoch = math.ceil(len(y) / tr.batch_size)
        total = max(1, tr.epochs * steps_per_epoch)
        if tr.schedule == "cosine":
            sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda k: 0.5 * (1 + math.cos(math.pi * min(k, total) / total)))
        else:
            sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, mode="min", factor=0.1, patience=tr.lr_patience)
        loss_fn = torch.nn.CrossEntropyLoss()
        history: list[dict[str, Any]] = []
        best: dict[str, Any] | None = None  # epoch, val_loss, state of the best epoch so far
        ckpt_path = Path(checkpoint) if checkpoint is not None and not warm else None
        key = _fit_key(cnn, tr, canvas, sizes, y, val) if ckpt_path is not None else ""
        if ckpt_path is not None and ckpt_path.is_file():
            state = _read_checkpoint(torch, ckpt_path, key)
            if state is not None:
                net.load_state_dict(state["network"])
                opt.load_state_dict(state["optimizer"])
                sched.load_state_dict(state["scheduler"])
                rng.bit_generator.state = json.loads(state["rng"])
                history = json.loads(state["history"])
                best = state["best"]
                logger.info("%s: resuming after epoch %d", ckpt_path, len(history))
        t_start = time.perf_counter() - sum(h["seconds"] + h.get("val_seconds", 0.0) for h in history)
        for epoch in range(len(history), tr.epochs):
            if tr.patience and best is not None and epoch - best["epoch"] >= tr.patience:
                break  # a resumed run that had stopped already
            t0 = time.perf_counter()
            net.train()
            order = rng.permutation(len(y))
            tot_loss, correct = 0.0, 0
            for b in range(steps_per_epoch):
                idx = order[b * tr.batch_size : (b + 1) * tr.batch_size]
                if len(idx) < 2:  # batch norm needs two samples
                    continue
                aug = _random_aug(len(idx), tr, rng) if tr.augment else None
                x = _batch(torch, canvas[idx], sizes[idx], cnn, aug)
                target = torch.from_numpy(y[idx])
                out = net(x)
                loss = loss_fn(out, target)
                opt.zero_grad()
                loss.backward()
                opt.step()
                if tr.schedule == "cosine":
                    sched.step()
                tot_loss += loss.item() * len(idx)
                correct += int((out.argmax(1) == target).sum())
            rec: dict[str, Any] = {
                "epoch": epoch + 1,
                "loss": tot_loss / len(y),
                "train_accuracy": correct / len(y),
                "lr": opt.param_groups[0]["lr"],
                "seconds": time.perf_counter() - t0,
            }
            self.network_ = net
            if val is not None:
                t1 = time.perf_counter()
                proba = self._predict_canvas(val[0], val[1])
                rec["val_loss"] = float(-np.mean(np.log(np.clip(proba[np.arange(len(val[2])), val[2]], 1e-12, None))))
                rec["val_accuracy"] = float(np.mean(proba.argmax(1) == val[2]))
                rec["val_seconds"] = time.perf_counter() - t1
                if tr.schedule == "plateau":
                    sched.step(rec["val_loss"])
                if best is None or rec["val_loss"] < best["val_loss"]:
                    best = {"epoch": epoch + 1, "val_loss": rec["val_loss"],
                            "state": {k: v.detach().clone() for k, v in net.state_dict().items()}}
            history.append(rec)
            if self.show_progress:
                logger.info("epoch %d/%d %s", epoch + 1, tr.epochs,
                            {k: (round(v, 4) if isinstance(v, float) else v) for k, v in rec.items()})
            if ckpt_path is not None:
                _write_checkpoint(torch, ckpt_path, {
                    "key": key, "network": net.state_dict(), "optimizer": opt.state_dict(),
                    "scheduler": sched.state_dict(), "rng": json.dumps(rng.bit_generator.state),
                    "history": json.dumps(history), "best": best,
                })
        self.best_epoch_ = len(history)
        if tr.patience and best is not None:
            net.load_state_dict(best["state"])
            self.best_epoch_ = int(best["epoch"])
        self.stopped_early_ = bool(tr.patience and best is not None and len(history) - best["epoch"] >= tr.patience)
        self.network_ = net
        self.history_ = history
        self.train_seconds_ = time.perf_counter() - t_start
        return self

    def _check_fitted(self) -> None:
        if getattr(self, "network_", None) is None:
            raise NotFittedError("VoxelImageClassifier is not fitted: call fit() or load() first")

    def _predict_canvas(self, canvas: np.ndarray, sizes: np.ndarray, batch_size: int = 256) -> np.ndarray:
        torch = require_torch()
        net = self.network_
        net.eval()
        out = []
        with torch.inference_mode():
            for b in range(0, len(canvas), batch_size):
                x = _batch(torch, canvas[b : b + batch_size], sizes[b : b + batch_size], self.cnn_, None)
                out.append(torch.softmax(eval_forward(torch, net, x), dim=1).numpy().astype(np.float64))
        return np.concatenate(out) if out else np.zeros((0, len(CLASS_NAMES)))

    def predict_proba(self, images: Sequence[np.ndarray]) -> np.ndarray:
        """Class probabilities (n, 2), columns in :data:`CLASS_NAMES` order."""
        self._check_fitted()
        if len(images) == 0:
            return np.zeros((0, len(CLASS_NAMES)))
        return self._predict_canvas(*to_canvas(images))

    def predict(self, images: Sequence[np.ndarray]) -> np.ndarray:
        """Labels (n,) int: 1 = Human, 0 = NotHuman."""
        return self.predict_proba(images).argmax(axis=1).astype(np.int64)

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | Path, extra: dict[str, Any] | None = None) -> Path:
        """Write ``PATH.npz`` (tensors) and ``PATH.json`` (metadata, plus JSON-able ``extra``); returns the .npz path."""
        self._check_fitted()
        npz, meta_path = model_paths(path)
        state = {k: v.detach().cpu().numpy() for k, v in self.network_.state_dict().items()}
        npz.parent.mkdir(parents=True, exist_ok=True)
        with open(npz, "wb") as fh:
            np.savez(fh, **state)
        meta = {
            "format": MODEL_FORMAT,
            "format_version": MODEL_FORMAT_VERSION,
            "lsn_version": __version__,
            "class_names": list(CLASS_NAMES),
            "cnn": to_dict(self.cnn_),
            "train": to_dict(self.train_),
            "input_shape": [self.cnn_.channels, self.cnn_.input_size, self.cnn_.input_size],
            "tensors": {k: {"shape": list(v.shape), "dtype": str(v.dtype)} for k, v in state.items()},
            "sha256": hashlib.sha256(npz.read_bytes()).hexdigest(),
            "history": getattr(self, "history_", []),
            "extra": extra or {},
        }
        meta_path.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
        return npz

    @classmethod
    def load(cls, path: str | Path) -> VoxelImageClassifier:
        """Read a model written by :meth:`save`; raises :class:`ModelFileError` on any mismatch or corruption."""
        torch = require_torch()
        npz, meta_path = model_paths(path)
        for p in (npz, meta_path):
            if not p.is_file():
                raise ModelFileError(f"{p}: model file not found (a model is a .npz of tensors and a .json beside it)")
        text = read_text(meta_path, what="model description (.json)", error=ModelFileError)
        meta = parse_json(text, meta_path, what="model description", error=ModelFileError)
        if not isinstance(meta, dict):
            raise ModelFileError(f"{meta_path}: not a model description")
        check_version(meta, meta_path, MODEL_FORMAT, MODEL_FORMAT_VERSION, retrain_hint=_RETRAIN)
        if meta.get("class_names") != list(CLASS_NAMES):
            raise ModelFileError(f"{meta_path}: class names {meta.get('class_names')} differ from {list(CLASS_NAMES)}")
        digest = hashlib.sha256(npz.read_bytes()).hexdigest()
        if digest != meta.get("sha256"):
            raise ModelFileError(f"{npz}: checksum does not match {meta_path.name}: the tensors were changed or corrupted")
        try:
            cnn = from_dict(CnnConfig, meta["cnn"])
            train = from_dict(TrainConfig, meta["train"])
        except (KeyError, ConfigError) as exc:
            raise ModelFileError(f"{meta_path}: bad configuration: {exc}") from exc
        try:
            arrays = read_npz(npz, what="npz of tensors")
        except DataFileError as exc:
            raise ModelFileError(str(exc)) from exc
        net = build_network(cnn)
        expected = net.state_dict()
        if set(arrays) != set(expected):
            missing, extra = sorted(set(expected) - set(arrays)), sorted(set(arrays) - set(expected))
            raise ModelFileError(f"{npz}: tensors do not fit the architecture (missing {missing}, unexpected {extra})")
        state = {}
        for k, ref in expected.items():
            a = arrays[k]
            if a.dtype.kind not in "biuf":
                raise ModelFileError(f"{npz}: tensor {k} has dtype {a.dtype}, not a number type")
            if tuple(a.shape) != tuple(ref.shape):
                raise ModelFileError(f"{npz}: tensor {k} has shape {a.shape}, the architecture needs {tuple(ref.shape)}")
            if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
                raise ModelFileError(f"{npz}: tensor {k} holds NaN or inf")
            state[k] = torch.from_numpy(np.ascontiguousarray(a)).to(ref.dtype)
        net.load_state_dict(state)
        net.eval()
        model = cls(cnn, train, show_progress=False)
        model.network_ = net
        history = meta.get("history", [])
        model.history_ = list(history) if isinstance(history, list) else []
        model.metadata_ = meta
        return model


def _fit_key(cnn: CnnConfig, tr: TrainConfig, canvas: np.ndarray, sizes: np.ndarray, y: np.ndarray,
             val: tuple[np.ndarray, np.ndarray, np.ndarray] | None) -> str:
    """sha256 naming a training run: lsn version, network, trajectory settings, training and validation data."""
    h = hashlib.sha256()
    h.update(json.dumps({"lsn": __version__, "cnn": to_dict(cnn), "train": tr.trajectory_key()}, sort_keys=True).encode())
    for a in (canvas, sizes, y) + (val or ()):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _read_checkpoint(torch: Any, path: Path, key: str) -> dict[str, Any] | None:
    """The state in checkpoint ``path`` when it belongs to the run ``key``, else None (logged)."""
    try:
        state = torch.load(path, weights_only=True)  # tensors, numbers, strings: no code runs
    except Exception as exc:  # a truncated or foreign file: start afresh
        logger.warning("%s: unreadable checkpoint (%s); training from the start", path, exc)
        return None
    if not isinstance(state, dict) or state.get("key") != key:
        logger.warning("%s: checkpoint of other data or settings; training from the start", path)
        return None
    return state


def checkpoint_history(path: str | Path) -> list[dict[str, Any]]:
    """The per-epoch history (as in ``history_``) stored in a training checkpoint of :meth:`VoxelImageClassifier.fit`.

    For watching a long run or reporting how far an interrupted one got; raises
    :class:`DataFileError` when ``path`` is not such a checkpoint.
    """
    torch = require_torch()
    try:
        state = torch.load(Path(path), weights_only=True)
        history = json.loads(state["history"])
    except Exception as exc:  # missing, truncated, foreign
        raise DataFileError(f"{path}: not a voxel CNN training checkpoint ({exc})") from exc
    if not isinstance(history, list):
        raise DataFileError(f"{path}: not a voxel CNN training checkpoint (history is not a list)")
    return history


def _write_checkpoint(torch: Any, path: Path, state: dict[str, Any]) -> None:
    """Write ``state`` to ``path`` whole or not at all (a temporary file renamed over it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(state, tmp)
    tmp.replace(path)


def model_paths(path: str | Path) -> tuple[Path, Path]:
    """The (.npz, .json) pair of a model path given with or without its .npz suffix."""
    p = Path(path)
    if p.suffix == ".json":
        p = p.with_suffix(".npz")
    elif p.suffix != ".npz":
        p = p.with_name(p.name + ".npz")
    return p, p.with_suffix(".json")


def confusion_matrix(y_true: np.ndarray, y_pred: np.ndarray) -> np.ndarray:
    """2 x 2 counts: row = true class, column = predicted class, in :data:`CLASS_NAMES` order."""
    y_true = np.asarray(y_true, dtype=np.int64)
    y_pred = np.asarray(y_pred, dtype=np.int64)
    if y_true.shape != y_pred.shape:
        raise InputError(f"y_true shape {y_true.shape} != y_pred shape {y_pred.shape}")
    return np.bincount(y_true * 2 + y_pred, minlength=4).reshape(2, 2)

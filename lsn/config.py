"""Typed, frozen configuration: every stage has a dataclass, every field a description.

Conventions (see ``../shared/STYLE.md``):

* a stage config is a ``@dataclass(frozen=True)``; each field is declared with
  :func:`field` so that it carries a one-line description;
* detector configs compose stage configs as nested dataclass fields;
* presets and sweeps build new configs with :func:`dataclasses.replace`;
* :func:`from_dict` / :func:`load_toml` build a config from plain data and reject
  unknown keys and wrongly typed values with a :class:`~lsn.errors.ConfigError`
  that names them.
"""

from __future__ import annotations

import dataclasses
import functools
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

from lsn.errors import ConfigError
from lsn.limits import read_text

T = TypeVar("T")

MAX_TOML_BYTES = 1 << 20
"""Largest pipeline or settings file read (1 MiB; the presets are under 2 kB)."""


def field(default: Any = dataclasses.MISSING, *, description: str, default_factory: Any = dataclasses.MISSING) -> Any:
    """Declare a config field with a one-line ``description`` (kept in the field metadata)."""
    kwargs: dict[str, Any] = {"metadata": {"description": description}}
    if default is not dataclasses.MISSING:
        kwargs["default"] = default
    if default_factory is not dataclasses.MISSING:
        kwargs["default_factory"] = default_factory
    return dataclasses.field(**kwargs)


def describe(cls_or_obj: Any) -> dict[str, str]:
    """Map each field name of a config dataclass to its description."""
    return {f.name: f.metadata.get("description", "") for f in dataclasses.fields(cls_or_obj)}


def to_dict(cfg: Any) -> dict[str, Any]:
    """Plain nested dict of a config (tuples become lists), suitable for JSON and TOML."""
    if not dataclasses.is_dataclass(cfg) or isinstance(cfg, type):
        raise TypeError(f"to_dict expects a dataclass instance, got {type(cfg).__name__}")
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cfg):
        out[f.name] = _plain(getattr(cfg, f.name))
    return out


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return to_dict(value)
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


@functools.cache
def _type_hints(cls: type) -> dict[str, Any]:
    """The resolved field types of a config class (resolving them compiles every annotation: done once per class)."""
    return typing.get_type_hints(cls)


def from_dict(cls: type[T], data: dict[str, Any], *, where: str = "") -> T:
    """Build the config dataclass ``cls`` from ``data``, recursively for nested configs.

    Missing keys keep their defaults; a nested table given in part keeps the rest of *this*
    class's default for it (a ``[clustering]`` table that sets only ``method`` keeps the other
    clustering settings of ``cls``'s default, not those of ``ClusteringConfig()``). Unknown keys,
    and values whose type does not match the annotation, raise :class:`ConfigError` naming the
    key path.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{where or cls.__name__}: expected a table of settings, got {type(data).__name__}")
    hints = _type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - names)
    if unknown:
        prefix = f"{where}." if where else ""
        raise ConfigError(
            f"unknown key(s) {', '.join(prefix + k for k in unknown)} for {cls.__name__}; "
            f"known keys: {', '.join(sorted(names))}"
        )
    kwargs = {}
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for key, value in data.items():
        path = f"{where}.{key}" if where else key
        default = _field_default(fields[key])
        if isinstance(value, dict) and dataclasses.is_dataclass(default) and not isinstance(default, type):
            value = _deep_merge(to_dict(default), value)
        kwargs[key] = _coerce(hints[key], value, path)
    try:
        return cls(**kwargs)
    except (TypeError, ValueError, ArithmeticError) as exc:  # a __post_init__ refusing a value (InputError)
        raise ConfigError(f"{where or cls.__name__}: {exc}") from exc


def _field_default(f: dataclasses.Field) -> Any:
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None if f.default is dataclasses.MISSING else f.default


def _deep_merge(base: dict[str, Any], update: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in update.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _coerce(annotation: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(annotation)
    if dataclasses.is_dataclass(annotation):
        return from_dict(annotation, value, where=path)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(arg, value, path)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(f"{path}: {value!r} matches none of {annotation}")
    if origin is typing.Literal:
        allowed = typing.get_args(annotation)
        if value not in allowed:
            raise ConfigError(f"{path}: {value!r} is not one of {', '.join(map(repr, allowed))}")
        return value
    if origin is tuple:
        args = typing.get_args(annotation)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: expected a list, got {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, f"{path}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{path}: expected {len(args)} values, got {len(value)}")
        return tuple(_coerce(a, v, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        return float(value)
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return value
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return value
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return value
    return value


PIPELINES_DIR = Path(__file__).resolve().parent.parent / "pipelines"
"""The named pipeline presets (``pipelines/NAME.toml`` of the source tree)."""


def pipeline_names(prefix: str = "") -> list[str]:
    """Names of the presets in :data:`PIPELINES_DIR` that start with ``prefix`` (e.g. ``"rgbd_"``)."""
    if not PIPELINES_DIR.is_dir():
        return []
    return sorted(p.stem for p in PIPELINES_DIR.glob("*.toml") if p.stem.startswith(prefix))


def pipeline_path(name_or_path: str | Path, *, prefix: str = "") -> Path:
    """The TOML file of a pipeline: a file path as it is, or a preset name (``rgbd_fast``) from :data:`PIPELINES_DIR`.

    An unknown name (or a path that is no file) raises :class:`ConfigError` listing the presets
    that start with ``prefix``.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    if path.is_dir():
        raise ConfigError(f"{path}: a folder, not a pipeline file (give a .toml file or a preset name)")
    preset = PIPELINES_DIR / (path.name if path.suffix == ".toml" else f"{path.name}.toml")
    if path.name == str(name_or_path) and preset.is_file():  # a bare name, not a path
        return preset
    names = pipeline_names(prefix)
    raise ConfigError(
        f"{str(name_or_path)!r}: no such pipeline file or preset; presets: {', '.join(names) or 'none'} "
        f"(in {PIPELINES_DIR}), or give a .toml file"
    )


def load_toml(cls: type[T], path: str | Path, *, section: str | None = None, base: T | None = None) -> T:
    """Load a config of type ``cls`` from a TOML file (optionally from one ``section``).

    The top-level keys ``name`` and ``description`` of a pipeline preset are metadata
    and are not passed to the config. Keys the file leaves out take ``base``'s values
    (default: the class defaults).
    """
    path = Path(path)
    text = read_text(path, what="pipeline file", max_bytes=MAX_TOML_BYTES, error=ConfigError)
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc or type(exc).__name__}") from exc
    if section is not None:
        if section not in data:
            raise ConfigError(f"{path}: no [{section}] table (has: {', '.join(sorted(data)) or 'nothing'})")
        data = data[section]
    else:
        data = {k: v for k, v in data.items() if k not in ("name", "description")}
    if base is not None:
        data = _deep_merge(to_dict(base), data)
    try:
        return from_dict(cls, data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc

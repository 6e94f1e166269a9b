"""Datasets by name: the built-in synthetic ones, with options, or a Movebank CSV path.

A dataset is ``zebra`` or ``tortoise``, optionally with generator options as
``zebra:animals=1000,days=90,interval=10`` (interval in minutes), or the path of a
Movebank CSV. An existing file always wins over a built-in name.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from uavmon.errors import BadInput
from uavmon.traces import synthetic
from uavmon.traces.movebank import read_movebank
from uavmon.traces.raw import RawTracks

BUILTIN: dict[str, Callable[..., RawTracks]] = {"zebra": synthetic.zebra, "tortoise": synthetic.tortoise}
# The paper's simulated spans: the first 70 h of the zebras, 200 h of the tortoises.
DEFAULT_HOURS: dict[str, float] = {"zebra": 70.0, "tortoise": 200.0}
_OPTIONS = {"animals": ("n_animals", int), "days": ("days", float), "interval": ("fix_interval_min", float)}


def builtin_name(dataset: str | Path) -> str | None:
    """The built-in generator a dataset names (``zebra:days=3`` -> ``zebra``), or None for a file."""
    text = str(dataset)
    if Path(text).is_file():
        return None
    name = text.split(":", 1)[0].strip().lower()
    return name if name in BUILTIN else None


def default_hours(dataset: str | Path) -> float | None:
    """The span the paper simulated for a built-in dataset; None = the whole track."""
    name = builtin_name(dataset)
    return DEFAULT_HOURS.get(name) if name else None


def load_raw(dataset: str | Path | RawTracks, seed: int = 0) -> RawTracks:
    """The fixes of a dataset (see the module docstring); a `RawTracks` passes through."""
    if isinstance(dataset, RawTracks):
        return dataset
    name = builtin_name(dataset)
    if name is None:
        path = Path(dataset)
        if not path.exists() and Path(str(dataset).split(":", 1)[0]).suffix == "":
            raise BadInput(f"unknown dataset {str(dataset)!r}: expected zebra, tortoise or the path "
                           "of a Movebank CSV")
        return read_movebank(path)
    return BUILTIN[name](seed=seed, **_generator_options(str(dataset)))


def _generator_options(spec: str) -> dict[str, float | int]:
    """Keyword arguments of ``name:key=value,...``, checked."""
    if ":" not in spec:
        return {}
    options: dict[str, float | int] = {}
    for part in spec.split(":", 1)[1].split(","):
        key, sep, value = (s.strip() for s in part.partition("="))
        if key not in _OPTIONS or not sep:
            raise BadInput(f"dataset {spec!r}: unknown option {part.strip()!r} "
                           f"(expected {', '.join(k + '=N' for k in _OPTIONS)})")
        argument, kind = _OPTIONS[key]
        try:
            number = kind(value)
        except ValueError:
            raise BadInput(f"dataset {spec!r}: {key} must be a {kind.__name__}, got {value!r}") from None
        if not number > 0:
            raise BadInput(f"dataset {spec!r}: {key} must be positive, got {value}")
        options[argument] = number
    return options

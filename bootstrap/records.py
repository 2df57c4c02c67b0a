"""Typed records stored as JSON: frozen dataclasses with `to_dict` and a checked `from_dict`.

A record's fields carry type hints, and `Record.from_dict` checks a decoded JSON
object against them, naming the first field that is wrong
(``experiment.main.per_period[2].amplitude: expected a number, got "x"``), so that a
damaged or foreign payload is refused where it is read instead of failing later as an
AttributeError.  Supported field types: bool, int, float, str, None, `enum.Enum`
subclasses, ``X | None``, ``tuple[X, ...]``, ``tuple[X, Y]``, ``list[X]``,
``dict[str, X]`` and nested dataclasses (records or plain frozen dataclasses such as
`WorldConfig`).  Missing keys take the field's default where it has one, so a record
that gained a field still reads older logs; unknown keys are refused.
"""

from __future__ import annotations

import dataclasses
import datetime
import enum
import math
import types
import typing
from functools import cache
from typing import Any, TypeVar, Union

from bootstrap.errors import BootstrapError

T = TypeVar("T")


class RecordError(ValueError):
    """A JSON value does not match a record's fields; the message names the field."""


def to_jsonable(value: Any) -> Any:
    """``value`` as JSON types: dataclasses as dicts in field order, tuples as lists, enums as their values.

    A non-record class with its own ``to_dict`` (e.g. `GroundedAction`) is stored by it.
    """
    if hasattr(value, "to_dict") and not isinstance(value, (Record, type)):
        return value.to_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value) if f.init}
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, (list, tuple)):
        return [to_jsonable(item) for item in value]
    if isinstance(value, dict):
        return {str(key): to_jsonable(item) for key, item in value.items()}
    return value


def from_jsonable(cls: type[T], data: Any, where: str | None = None) -> T:
    """Build the dataclass ``cls`` from decoded JSON, checking every field (`RecordError`)."""
    return _convert(cls, data, where or cls.__name__)


class Record:
    """Mixin of a frozen dataclass that is stored as JSON (stage payloads, results, configs)."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict, keys in field order."""
        return to_jsonable(self)

    @classmethod
    def from_dict(cls: type[T], data: Any, where: str | None = None) -> T:
        """Inverse of `to_dict`; `RecordError` naming the field when ``data`` does not fit."""
        return from_jsonable(cls, data, where)


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def describe(value: Any, limit: int = 40) -> str:
    """``value`` for a message: its repr (a date or time as TOML writes it), cut to ``limit`` characters."""
    dated = isinstance(value, (datetime.date, datetime.time))  # a datetime is a date too
    text = value.isoformat() if dated else repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _convert(kind: Any, data: Any, where: str) -> Any:
    origin = typing.get_origin(kind)
    if kind is Any:
        return data
    if kind is type(None):
        if data is not None:
            raise RecordError(f"{where}: expected null, got {describe(data)}")
        return None
    if origin in (Union, types.UnionType):
        options = typing.get_args(kind)
        if data is None and type(None) in options:
            return None
        errors = []
        for option in (o for o in options if o is not type(None)):
            try:
                return _convert(option, data, where)
            except RecordError as error:
                errors.append(str(error))
        raise RecordError(errors[0] if len(errors) == 1 else f"{where}: {describe(data)} fits none of {kind}")
    if kind is bool:
        if not isinstance(data, bool):
            raise RecordError(f"{where}: expected true or false, got {describe(data)}")
        return data
    if kind is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise RecordError(f"{where}: expected an integer, got {describe(data)}")
        return data
    if kind is float:
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise RecordError(f"{where}: expected a number, got {describe(data)}")
        try:
            return float(data)
        except OverflowError:  # an integer beyond any float
            raise RecordError(f"{where}: expected a finite number, got {describe(data)}") from None
    if kind is str:
        if not isinstance(data, str):
            raise RecordError(f"{where}: expected a string, got {describe(data)}")
        return data
    if isinstance(kind, type) and issubclass(kind, enum.Enum):
        try:
            return kind(data)
        except ValueError:
            allowed = ", ".join(str(member.value) for member in kind)
            raise RecordError(f"{where}: {describe(data)} is not one of {allowed}") from None
    if origin is tuple:
        args = typing.get_args(kind)
        if not isinstance(data, (list, tuple)):
            raise RecordError(f"{where}: expected an array, got {describe(data)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], item, f"{where}[{i}]") for i, item in enumerate(data))
        if len(data) != len(args):
            raise RecordError(f"{where}: expected {len(args)} values, got {len(data)}")
        return tuple(_convert(arg, item, f"{where}[{i}]") for i, (arg, item) in enumerate(zip(args, data)))
    if origin is list:
        (arg,) = typing.get_args(kind)
        if not isinstance(data, list):
            raise RecordError(f"{where}: expected an array, got {describe(data)}")
        return [_convert(arg, item, f"{where}[{i}]") for i, item in enumerate(data)]
    if origin is dict:
        key_kind, value_kind = typing.get_args(kind)
        if not isinstance(data, dict):
            raise RecordError(f"{where}: expected an object, got {describe(data)}")
        return {
            _convert(key_kind, key, f"{where} key"): _convert(value_kind, value, f"{where}.{key}")
            for key, value in data.items()
        }
    if isinstance(kind, type) and hasattr(kind, "from_dict") and not issubclass(kind, Record):
        if not isinstance(data, dict):
            raise RecordError(f"{where}: expected an object, got {describe(data)}")
        try:
            return kind.from_dict(data)
        except (TypeError, ValueError, KeyError, BootstrapError) as error:
            raise RecordError(f"{where}: {error}") from None
    if dataclasses.is_dataclass(kind):
        if not isinstance(data, dict):
            raise RecordError(f"{where}: expected an object, got {describe(data)}")
        fields = {f.name: f for f in dataclasses.fields(kind) if f.init}
        unknown = sorted(set(data) - set(fields))
        if unknown:
            raise RecordError(f"{where}: unknown key {unknown[0]!r} (expected {', '.join(fields)})")
        hints = _hints(kind)
        values = {}
        for name, f in fields.items():
            if name in data:
                values[name] = _convert(hints[name], data[name], f"{where}.{name}")
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise RecordError(f"{where}: missing key {name!r}")
        try:
            return kind(**values)
        except (TypeError, ValueError, BootstrapError) as error:
            raise RecordError(f"{where}: {error}") from None
    raise TypeError(f"{where}: records do not support fields of type {kind!r}")


def check_range(
    name: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    *,
    integer: bool = False,
    low_open: bool = False,
    high_open: bool = False,
) -> None:
    """ValueError ``name = value: must be ...`` unless ``value`` is a finite number (an integer if ``integer``) within the bounds.

    The bounds are inclusive unless ``low_open`` / ``high_open``; None: unbounded on that side.
    """
    kind = "an integer" if integer else "a finite number"
    shown = lambda bound: str(bound) if isinstance(bound, int) else f"{bound:g}"  # noqa: E731 - an int bound in full
    bounds = [f"{'>' if low_open else '>='} {shown(low)}" if low is not None else "", f"{'<' if high_open else '<='} {shown(high)}" if high is not None else ""]
    allowed = " and ".join(b for b in bounds if b)
    number = not isinstance(value, bool) and isinstance(value, int if integer else (int, float))
    if (
        not number
        or not math.isfinite(value)
        or (low is not None and (value <= low if low_open else value < low))
        or (high is not None and (value >= high if high_open else value > high))
    ):
        raise ValueError(f"{name} = {value!r}: must be {kind}{' ' + allowed if allowed else ''}")


def check_finite(data: typing.Mapping[str, Any], where: str = "") -> None:
    """ValueError naming the first number of a (nested) JSON-ready mapping that is not finite (NaN, infinity)."""
    for key, value in flatten(data).items():
        for i, item in enumerate(value if isinstance(value, list) else [value]):
            if isinstance(item, float) and not math.isfinite(item):
                shown = f"{where}{key}" + (f"[{i}]" if isinstance(value, list) else "")
                raise ValueError(f"{shown} = {item!r}: must be a finite number")


def flatten(data: typing.Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings as one level of dotted names: ``{"cycle": {"max_periods": 8}}`` -> ``{"cycle.max_periods": 8}``."""
    flat: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, typing.Mapping):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat

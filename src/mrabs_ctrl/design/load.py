"""Read design files (TOML) into frozen :class:`~mrabs_ctrl.design.params.Design` values.

A design file is data, and it is checked (STYLE §2): unknown keys (with a did-you-mean
suggestion), missing keys, wrong types (a boolean is not a number; a float is accepted for an
integer only when it is integral), NaN / inf, and every bound carried in the dataclass field
metadata (``gt`` / ``ge`` / ``lt`` / ``le``, ``choices``) are rejected with a one-line
:class:`DesignError` that names the file, the dotted field path and what is allowed.
Cross-field rules live in :func:`check_design`, which also re-checks every field, so it can be
called again after :func:`dataclasses.replace`.

File layout (see ``designs/motorcycle.toml``)::

    [design]          name, brake ("mr" | "hydraulic"), default_road (a tyre.ROADS name)
    [vehicle]         kind ("motorcycle" | "quarter_car"), mass
    [vehicle.geometry]            motorcycle only
    [wheels.<name>]               motorcycle: front, rear; quarter car: wheel
    [resistances]
    [brakes.<name>.mr]            with [...mr.yield_stress] (law = "power" | "carlson")
                                  and [...mr.coil]
    [brakes.<name>.hydraulic]
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import os
import tomllib
import types
import typing
from collections.abc import Mapping
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from mrabs_ctrl.design.params import (
    CarlsonLaw,
    Design,
    Geometry,
    MRBrake,
    PowerLaw,
    Resistances,
    Vehicle,
    Wheel,
    WheelBrake,
)

__all__ = [
    "DesignError",
    "check_design",
    "design_from_dict",
    "design_to_dict",
    "load_design",
    "packaged_designs",
]

_PACKAGE = "mrabs_ctrl"
_DATA_DIR = "data"

#: Discriminated unions: the key that names the member, and member name -> class.
_TAGGED_UNIONS: dict[frozenset[type], tuple[str, dict[str, type]]] = {
    frozenset({PowerLaw, CarlsonLaw}): ("law", {"power": PowerLaw, "carlson": CarlsonLaw}),
}

#: Wheel names each vehicle kind must have, in order (front first).
_WHEELS_OF_KIND: dict[str, tuple[str, ...]] = {
    "motorcycle": ("front", "rear"),
    "quarter_car": ("wheel",),
}

_TOP_KEYS: tuple[str, ...] = ("design", "vehicle", "wheels", "resistances", "brakes")
_DESIGN_KEYS: tuple[str, ...] = ("name", "brake", "default_road")  # [design] -> Design fields
_VEHICLE_KEYS: tuple[str, ...] = ("kind", "mass", "geometry")  # [vehicle] -> Vehicle fields

_MAX_GAP: float = 0.01
"""Sanity bound on the MR fluid gap [m]; real gaps are 0.25-2 mm (SPEC §3)."""

_SUM_RTOL: float = 1e-6
"""Relative tolerance of ``cg_to_front + cg_to_rear = wheelbase`` [-]."""


class DesignError(ValueError):
    """A design file or design value is invalid.

    The message is one line: ``"<source>: <dotted.field.path> <problem and fix>"``.

    Parameters
    ----------
    source : str
        File (or ``"packaged:NAME"``, ``"<dict>"``) the design came from.
    field : str
        Dotted path of the offending field, e.g. ``"brakes.front.mr.r_inner"``; ``""`` when
        the problem concerns the whole file.
    problem : str
        What is wrong and what is allowed.
    """

    def __init__(self, source: str, field: str, problem: str) -> None:
        self.source = source
        self.field = field
        self.problem = problem
        where = f"{source}: {field}" if field else f"{source}:"
        super().__init__(f"{where} {problem}")

    def __reduce__(self) -> tuple[type, tuple[str, str, str]]:
        return (type(self), (self.source, self.field, self.problem))


# --------------------------------------------------------------------------- helpers


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _fmt_num(x: float) -> str:
    return repr(x) if isinstance(x, float) else str(x)


def _with_unit(text: str, unit: str | None) -> str:
    return f"{text} {unit}" if unit and unit != "-" else text


def _shown(value: Any) -> str:
    """A value as TOML would spell it (``true``, ``nan``, ``'text'``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list | tuple):
        return "an array"
    return repr(value)


_BOUND_OPS: tuple[tuple[str, str, Any], ...] = (
    ("gt", ">", lambda v, b: v > b),
    ("ge", ">=", lambda v, b: v >= b),
    ("lt", "<", lambda v, b: v < b),
    ("le", "<=", lambda v, b: v <= b),
)


def _bounds_text(meta: Mapping[str, Any]) -> str:
    unit = meta.get("unit")
    parts = [_with_unit(f"{sym} {meta[key]:g}", unit) for key, sym, _ in _BOUND_OPS if key in meta]
    return " and ".join(parts)


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _fields(cls: type) -> dict[str, dataclasses.Field[Any]]:
    return {f.name: f for f in dataclasses.fields(cls)}


def _union_members(hint: Any) -> tuple[tuple[type, ...], bool] | None:
    """``(members without None, has None)`` for a union hint, else ``None``."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        args = typing.get_args(hint)
        return tuple(a for a in args if a is not type(None)), type(None) in args
    return None


def _check_keys(
    table: Mapping[str, Any],
    allowed: tuple[str, ...],
    required: tuple[str, ...],
    path: str,
    src: str,
) -> None:
    """Reject unknown keys (with a suggestion) first, then missing ones."""
    where = f"[{path}]" if path else "the top level"
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise DesignError(
                src,
                _join(path, str(key)),
                f"is not a known key: {hint}allowed keys in {where} are {', '.join(allowed)}",
            )
    for key in required:
        if key not in table:
            raise DesignError(src, _join(path, key), f"is missing: add it to {where}")


def _need_table(value: Any, path: str, src: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise DesignError(
            src, path, f"= {_shown(value)} is not allowed: must be a table ([{path}])"
        )
    return value


# --------------------------------------------------------------------------- scalars


def _scalar(hint: Any, meta: Mapping[str, Any], value: Any, path: str, src: str) -> Any:
    """Check (and convert) one scalar field value against its type hint and metadata."""
    unit = meta.get("unit")
    bad = f"= {_shown(value)} is not allowed:"
    if hint is str:
        if not isinstance(value, str):
            raise DesignError(src, path, f"{bad} must be a string (in quotes)")
        choices = meta.get("choices")
        if choices is not None and value not in choices:
            listed = ", ".join(repr(c) for c in choices)
            raise DesignError(src, path, f"{bad} must be one of {listed}")
        if not value:
            raise DesignError(src, path, f"{bad} must be a non-empty string")
        return value
    if hint not in (float, int):
        raise TypeError(f"unsupported field type {hint!r} at {path}")  # a bug in params.py
    kind = "whole number" if hint is int else "number"
    if unit and unit != "-":
        kind = f"{kind} [{unit}]"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        what = " (true/false is not a number)" if isinstance(value, bool) else ""
        raise DesignError(src, path, f"{bad} must be a {kind}{what}")
    if not math.isfinite(value):
        raise DesignError(src, path, f"{bad} must be a finite {kind}")
    if hint is int:
        if not isinstance(value, numbers.Integral) and not float(value).is_integer():
            raise DesignError(src, path, f"{bad} must be a {kind}")
        converted: float | int = int(value)
    else:
        converted = float(value)
    for key, _sym, ok in _BOUND_OPS:
        if key in meta and not ok(converted, meta[key]):
            shown = _with_unit(f"= {_fmt_num(converted)}", unit)
            raise DesignError(src, path, f"{shown} is not allowed: must be {_bounds_text(meta)}")
    return converted


# --------------------------------------------------------------------------- from TOML


def _parse_value(hint: Any, meta: Mapping[str, Any], raw: Any, path: str, src: str) -> Any:
    union = _union_members(hint)
    if union is not None:
        members, _optional = union
        if len(members) == 1:
            return _parse_value(members[0], meta, raw, path, src)
        return _parse_tagged(frozenset(members), raw, path, src)
    if dataclasses.is_dataclass(hint):
        return _parse_dataclass(hint, raw, path, src)
    return _scalar(hint, meta, raw, path, src)


def _parse_tagged(members: frozenset[type], raw: Any, path: str, src: str) -> Any:
    tag_key, by_tag = _TAGGED_UNIONS[members]
    table = _need_table(raw, path, src)
    if tag_key not in table:
        raise DesignError(
            src,
            _join(path, tag_key),
            f"is missing: add {tag_key} = one of {', '.join(repr(t) for t in by_tag)}",
        )
    tag = table[tag_key]
    if not isinstance(tag, str) or tag not in by_tag:
        raise DesignError(
            src,
            _join(path, tag_key),
            f"= {_shown(tag)} is not allowed: must be one of {', '.join(repr(t) for t in by_tag)}",
        )
    rest = {k: v for k, v in table.items() if k != tag_key}
    return _parse_dataclass(by_tag[tag], rest, path, src, extra_allowed=(tag_key,))


def _parse_subset(
    cls: type,
    names: tuple[str, ...],
    raw: Any,
    path: str,
    src: str,
    extra_allowed: tuple[str, ...] = (),
) -> dict[str, Any]:
    """Parse the fields ``names`` of dataclass ``cls`` from the table ``raw`` (absent -> None)."""
    table = _need_table(raw, path, src)
    fields = _fields(cls)
    required = tuple(n for n in names if not fields[n].metadata.get("optional"))
    _check_keys(table, (*extra_allowed, *names), required, path, src)
    hints = _hints(cls)
    return {
        n: _parse_value(hints[n], fields[n].metadata, table[n], _join(path, n), src)
        if n in table
        else None
        for n in names
    }


def _parse_dataclass(
    cls: type, raw: Any, path: str, src: str, extra_allowed: tuple[str, ...] = ()
) -> Any:
    return cls(**_parse_subset(cls, tuple(_fields(cls)), raw, path, src, extra_allowed))


def design_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Design:
    """Validate a nested dict in the design-file layout and build a :class:`Design`.

    Parameters
    ----------
    data : Mapping[str, Any]
        Parsed TOML (``tomllib.load``) or an equivalent nested dict, with the tables
        ``design``, ``vehicle``, ``wheels``, ``resistances``, ``brakes``.
    source : str
        Where the data came from; it names the file in error messages and becomes
        :attr:`Design.source`.

    Returns
    -------
    Design
        The frozen, fully checked design (:func:`check_design` has been applied).

    Raises
    ------
    DesignError
        On any unknown or missing key, wrong type, NaN / inf, bound or cross-field violation.
    """
    src = str(source)
    if not isinstance(data, Mapping):
        raise DesignError(src, "", f"a design must be a table, got {type(data).__name__}")
    top = data
    _check_keys(top, _TOP_KEYS, _TOP_KEYS, "", src)

    head = _parse_subset(Design, _DESIGN_KEYS, top["design"], "design", src)
    body = _parse_subset(Vehicle, _VEHICLE_KEYS, top["vehicle"], "vehicle", src)

    wheels_table = _need_table(top["wheels"], "wheels", src)
    if not wheels_table:
        raise DesignError(src, "wheels", "is empty: add a [wheels.<name>] table per wheel")
    names = tuple(str(k) for k in wheels_table)
    wheels = tuple(_parse_dataclass(Wheel, wheels_table[n], f"wheels.{n}", src) for n in names)

    resistances = _parse_dataclass(Resistances, top["resistances"], "resistances", src)

    brakes_table = _need_table(top["brakes"], "brakes", src)
    for key in brakes_table:
        if key not in names:
            close = difflib.get_close_matches(str(key), names, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise DesignError(
                src,
                f"brakes.{key}",
                f"is not a wheel of this design: {hint}"
                f"[brakes.<name>] keys must be the wheel names {', '.join(names)}",
            )
    for n in names:
        if n not in brakes_table:
            raise DesignError(
                src, f"brakes.{n}", f"is missing: wheel {n!r} needs a [brakes.{n}] table"
            )
    brakes = tuple(_parse_dataclass(WheelBrake, brakes_table[n], f"brakes.{n}", src) for n in names)

    vehicle = Vehicle(
        kind=body["kind"],
        mass=body["mass"],
        geometry=body["geometry"],
        wheel_names=names,
        wheels=wheels,
    )
    design = Design(
        name=head["name"],
        source=src,
        vehicle=vehicle,
        resistances=resistances,
        brakes=brakes,
        brake=head["brake"],
        default_road=head["default_road"],
    )
    return check_design(design)


# --------------------------------------------------------------------------- files


def packaged_designs() -> list[str]:
    """Names of the designs shipped with the package (``load_design(name)`` reads them).

    Returns
    -------
    list[str]
        Sorted names, e.g. ``["motorcycle", "quarter_car"]``.
    """
    data = resources.files(_PACKAGE) / _DATA_DIR
    if not data.is_dir():
        return []
    return sorted(p.name[: -len(".toml")] for p in data.iterdir() if p.name.endswith(".toml"))


def load_design(path_or_name: str | os.PathLike[str] = "motorcycle") -> Design:
    """Load and check a design file.

    Parameters
    ----------
    path_or_name : str or os.PathLike
        Path of a TOML design file; if no such file exists, the name of a packaged design
        (see :func:`packaged_designs`; a ``.toml`` suffix is accepted).

    Returns
    -------
    Design
        The frozen, checked design. ``Design.source`` is the path as given, or
        ``"packaged:NAME"``.

    Raises
    ------
    DesignError
        When the file is neither a file nor a packaged name, is not valid TOML (the message
        carries tomllib's line and column), or fails validation.
    """
    path = Path(path_or_name)
    if path.is_file():
        source = str(path)
        try:
            blob = path.read_bytes()
        except OSError as exc:
            raise DesignError(source, "", f"cannot read the file: {exc.strerror or exc}") from None
    else:
        text = os.fspath(path_or_name)
        name = text[: -len(".toml")] if text.endswith(".toml") else text
        available = packaged_designs()
        if Path(text).name != text or name not in available:
            raise DesignError(
                text,
                "",
                "no such design file or packaged design: give an existing .toml "
                f"path or one of {', '.join(available) or '(none installed)'}",
            )
        source = f"packaged:{name}"
        blob = (resources.files(_PACKAGE) / _DATA_DIR / f"{name}.toml").read_bytes()
    try:
        data = tomllib.loads(blob.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise DesignError(source, "", f"not UTF-8 text: {exc.reason}") from None
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(source, "", f"invalid TOML: {exc}") from None
    return design_from_dict(data, source)


# --------------------------------------------------------------------------- checks


def _check_value(hint: Any, meta: Mapping[str, Any], value: Any, path: str, src: str) -> None:
    union = _union_members(hint)
    if union is not None:
        members, optional = union
        if value is None:
            if optional:
                return
            raise DesignError(src, path, "is None: a value is required")
        for member in members:
            if isinstance(value, member):
                _check_value(member, meta, value, path, src)
                return
        names = ", ".join(m.__name__ for m in members)
        raise DesignError(src, path, f"is a {type(value).__name__}: must be one of {names}")
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, hint):
            raise DesignError(src, path, f"is a {type(value).__name__}: must be a {hint.__name__}")
        _check_dataclass(value, path, src)
        return
    _scalar(hint, meta, value, path, src)


def _check_dataclass(obj: Any, path: str, src: str) -> None:
    hints = _hints(type(obj))
    for f in dataclasses.fields(obj):
        _check_value(hints[f.name], f.metadata, getattr(obj, f.name), _join(path, f.name), src)


def _check_field(cls: type, name: str, value: Any, path: str, src: str) -> None:
    _check_value(_hints(cls)[name], _fields(cls)[name].metadata, value, path, src)


def _check_mr(mr: MRBrake, path: str, wheel_radius: float, src: str) -> None:
    if mr.r_inner >= mr.r_outer:
        raise DesignError(
            src,
            f"{path}.r_inner",
            f"= {mr.r_inner!r} m is not allowed: must be < r_outer = {mr.r_outer!r} m",
        )
    if mr.r_outer >= wheel_radius:
        raise DesignError(
            src,
            f"{path}.r_outer",
            f"= {mr.r_outer!r} m is not allowed: the disc pack must fit inside the wheel, "
            f"r_outer < wheel radius = {wheel_radius!r} m",
        )
    if mr.gap > _MAX_GAP:
        raise DesignError(
            src,
            f"{path}.gap",
            f"= {mr.gap!r} m is not allowed: must be <= {_MAX_GAP:g} m "
            "(MR brake gaps are 0.25-2 mm; did you write millimetres?)",
        )
    coil = mr.coil
    if coil.drive == "voltage" and not coil.loop_gain > 0.0:
        raise DesignError(
            src,
            f"{path}.coil.loop_gain",
            f"= {coil.loop_gain!r} V/A is not allowed: must be > 0 V/A when drive = 'voltage' "
            "(the inner current loop needs a gain)",
        )
    if coil.v_max < coil.resistance * coil.i_max:
        raise DesignError(
            src,
            f"{path}.coil.v_max",
            f"= {coil.v_max!r} V is not allowed: the coil can never reach i_max = "
            f"{coil.i_max!r} A since resistance * i_max = {coil.resistance * coil.i_max:g} V; "
            "raise v_max or lower i_max / resistance",
        )


def check_design(design: Design) -> Design:
    """Check every field and the cross-field rules of a built design.

    Safe to call again after :func:`dataclasses.replace`. Checks, besides each field's type,
    finiteness, bounds and choices: ``r_inner < r_outer < wheel radius``;
    ``gap <= 0.01 m``; ``loop_gain > 0`` for a voltage-driven coil;
    ``v_max >= resistance * i_max``; a motorcycle has a geometry with
    ``cg_to_front + cg_to_rear = wheelbase`` (relative tolerance 1e-6) and the wheels
    ``front, rear``; a quarter car has no geometry and one wheel ``wheel``; one brake per
    wheel; ``default_road`` is a key of :data:`mrabs_ctrl.tyre.ROADS`.

    Parameters
    ----------
    design : Design
        The design to check.

    Returns
    -------
    Design
        The same object, unchanged, so calls chain.

    Raises
    ------
    DesignError
        Naming ``design.source``, the dotted field path and the fix.
    """
    if not isinstance(design, Design):
        raise TypeError(f"check_design needs a Design, got {type(design).__name__}")
    src = str(design.source)
    for name in _DESIGN_KEYS:
        _check_field(Design, name, getattr(design, name), f"design.{name}", src)

    vehicle = design.vehicle
    if not isinstance(vehicle, Vehicle):
        raise DesignError(src, "vehicle", f"is a {type(vehicle).__name__}: must be a Vehicle")
    for name in _VEHICLE_KEYS:
        _check_field(Vehicle, name, getattr(vehicle, name), f"vehicle.{name}", src)

    names, wheels = vehicle.wheel_names, vehicle.wheels
    if not isinstance(names, tuple) or not all(isinstance(n, str) for n in names):
        raise DesignError(src, "wheels", f"wheel_names = {names!r} must be a tuple of strings")
    if not isinstance(wheels, tuple) or len(wheels) != len(names):
        raise DesignError(
            src, "wheels", f"= {wheels!r:.60} does not match the wheel names {names!r}"
        )
    for n, wheel in zip(names, wheels, strict=True):
        _check_value(Wheel, {}, wheel, f"wheels.{n}", src)
    _check_value(Resistances, {}, design.resistances, "resistances", src)
    brakes = design.brakes
    if not isinstance(brakes, tuple) or len(brakes) != len(names):
        raise DesignError(
            src,
            "brakes",
            f"= {brakes!r:.60} does not match the wheels {', '.join(names)}: "
            "give one [brakes.<wheel>] table per wheel",
        )
    for n, wheel, brake in zip(names, wheels, brakes, strict=True):
        _check_value(WheelBrake, {}, brake, f"brakes.{n}", src)
        _check_mr(brake.mr, f"brakes.{n}.mr", wheel.radius, src)

    expected = _WHEELS_OF_KIND[vehicle.kind]
    if names != expected:
        listed = ", ".join(f"[wheels.{n}]" for n in expected)
        given = ", ".join(f"[wheels.{n}]" for n in names)
        raise DesignError(
            src,
            "wheels",
            f"= {given} is not allowed: a {vehicle.kind} has exactly {listed}"
            + (" in that order" if len(expected) > 1 else ""),
        )
    geometry = vehicle.geometry
    if vehicle.kind == "motorcycle":
        if geometry is None:
            raise DesignError(
                src,
                "vehicle.geometry",
                "is missing: a motorcycle needs [vehicle.geometry] with "
                f"{', '.join(f.name for f in dataclasses.fields(Geometry))}",
            )
        total = geometry.cg_to_front + geometry.cg_to_rear
        if abs(total - geometry.wheelbase) > _SUM_RTOL * geometry.wheelbase:
            raise DesignError(
                src,
                "vehicle.geometry",
                f"has cg_to_front + cg_to_rear = {geometry.cg_to_front!r} + "
                f"{geometry.cg_to_rear!r} = {total:.6g} m: must equal wheelbase = "
                f"{geometry.wheelbase!r} m (relative tolerance {_SUM_RTOL:g}); fix one of them",
            )
    elif geometry is not None:
        raise DesignError(
            src,
            "vehicle.geometry",
            f"is not allowed for a {vehicle.kind}: remove the [vehicle.geometry] table",
        )

    from mrabs_ctrl.tyre import ROADS  # lazy: tyre may import the design package

    if design.default_road not in ROADS:
        close = difflib.get_close_matches(design.default_road, list(ROADS), n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise DesignError(
            src,
            "design.default_road",
            f"= {design.default_road!r} is not allowed: {hint}"
            f"must be a road preset: {', '.join(ROADS)}",
        )
    return design


# --------------------------------------------------------------------------- to dict


def _dataclass_to_dict(obj: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    hints = _hints(type(obj))
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if value is None:
            continue
        if dataclasses.is_dataclass(value):
            sub = _dataclass_to_dict(value)
            union = _union_members(hints[f.name])
            if union is not None and frozenset(union[0]) in _TAGGED_UNIONS:
                tag_key, by_tag = _TAGGED_UNIONS[frozenset(union[0])]
                tag = next(t for t, c in by_tag.items() if isinstance(value, c))
                sub = {tag_key: tag, **sub}
            out[f.name] = sub
        else:
            out[f.name] = value
    return out


def design_to_dict(design: Design) -> dict[str, Any]:
    """A design as a plain nested dict in the design-file layout.

    ``design_from_dict(design_to_dict(d), d.source) == d``. (Writing TOML back is not
    supported; any TOML writer can serialise the dict, without the source comments.)

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    dict[str, Any]
        Tables ``design``, ``vehicle`` (with ``geometry`` when present), ``wheels``,
        ``resistances``, ``brakes``.
    """
    vehicle = design.vehicle
    body: dict[str, Any] = {"kind": vehicle.kind, "mass": vehicle.mass}
    if vehicle.geometry is not None:
        body["geometry"] = _dataclass_to_dict(vehicle.geometry)
    names = vehicle.wheel_names
    return {
        "design": {n: getattr(design, n) for n in _DESIGN_KEYS},
        "vehicle": body,
        "wheels": {n: _dataclass_to_dict(w) for n, w in zip(names, vehicle.wheels, strict=True)},
        "resistances": _dataclass_to_dict(design.resistances),
        "brakes": {n: _dataclass_to_dict(b) for n, b in zip(names, design.brakes, strict=True)},
    }

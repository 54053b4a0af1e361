"""Uncertain factors of a study and their ranges, read from TOML and checked against the spec.

A factors file names each factor, the :class:`~icecore.specs.StudySpec` field it sets (a
dotted ``path`` such as ``"plate.k_dm"`` or ``"contact_distance"``) and its range::

    [factors.k_dm]
    path = "plate.k_dm"
    low = 0.05
    high = 0.2
    description = "spin-moment constant of the linear F_DM law"   # optional

    [factors.dummy]
    path = "dummy"          # enters nothing: its index is the design's noise floor
    low = 0.0
    high = 1.0

Every factor is checked when the file is read, with the spec's own validation: a path that
names no numeric spec field, a range outside the field's bounds (or one that breaks a rule
between fields, such as ``sampling.span_jitter`` leaving the wing), or ``low >= high`` is a
:class:`FactorError` naming the factor.  Ranges are uniform (SALib's ``unif``).
"""

from __future__ import annotations

import math
import tomllib
import types
import typing
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel

from icecore.specs import SpecError, StudySpec

__all__ = [
    "DUMMY",
    "FactorError",
    "Factor",
    "FactorSet",
    "loads_factors",
    "load_factors",
    "default_factors_path",
    "default_factors",
]

#: The ``path`` of a factor that enters nothing (its sensitivity index is the noise floor).
DUMMY = "dummy"
MAX_FACTORS = 64
_KEYS = {"path", "low", "high", "description", "unit"}


class FactorError(SpecError):
    """A factors file is malformed or a factor does not fit the spec (names the factor)."""


@dataclass(frozen=True)
class Factor:
    """One uncertain input: ``name`` sets the spec field at ``path`` (or nothing, for the
    dummy) to a value drawn from ``[low, high]``."""

    name: str
    path: str
    low: float
    high: float
    description: str = ""
    integer: bool = False

    @property
    def is_dummy(self) -> bool:
        return self.path == DUMMY

    def value(self, x: float) -> float | int:
        """The value given to the spec field for the design value ``x``.

        Parameters
        ----------
        x : float
            The factor's value in a design row, in the unit of the spec field.

        Returns
        -------
        float or int
            ``x`` as a float, or rounded to the nearest int for an integer field.
        """
        if self.integer:
            return int(round(x))
        return float(x)


def _field_annotation(model: type[BaseModel], name: str):
    info = model.model_fields[name]
    ann = info.annotation
    args = [a for a in typing.get_args(ann) if a is not type(None)]
    # Optional[float] (typing.Union) and float | None (types.UnionType) alike
    if typing.get_origin(ann) in (typing.Union, types.UnionType) and len(args) == 1:
        ann = args[0]
    return ann


def _models_of(ann) -> list[type[BaseModel]]:
    """The spec classes of an annotation that is a union of specs (possibly Annotated)."""
    while typing.get_origin(ann) is typing.Annotated:
        ann = typing.get_args(ann)[0]
    if typing.get_origin(ann) not in (typing.Union, types.UnionType):
        return []
    out = []
    for a in typing.get_args(ann):
        while typing.get_origin(a) is typing.Annotated:
            a = typing.get_args(a)[0]
        if isinstance(a, type) and issubclass(a, BaseModel):
            out.append(a)
    return out


def _resolve(path: str, factor: str) -> tuple[list[str], bool]:
    """Split ``path`` into field names and check each exists; returns (parts, integer)."""
    parts = path.split(".")
    model: type[BaseModel] = StudySpec
    for k, part in enumerate(parts):
        fields = model.model_fields
        if part not in fields:
            where = ".".join(parts[:k]) or "StudySpec"
            raise FactorError(
                f"factor {factor!r}: path {path!r} names no spec field: {where} has no field {part!r} "
                f"(fields: {', '.join(sorted(fields))})"
            )
        ann = _field_annotation(model, part)
        last = k == len(parts) - 1
        models = _models_of(ann)
        if models and last:
            names = sorted({f for m in models for f in m.model_fields})
            raise FactorError(
                f"factor {factor!r}: path {path!r} is a section, not a number; name one of its fields "
                f"({', '.join(names)})"
            )
        if models:
            # a union of specs (StudySpec.plate: any piece shape): the one that has the
            # next field; the base spec's own shape is checked by FactorSet.check
            ann = next((m for m in models if parts[k + 1] in m.model_fields), models[0])
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            if last:
                raise FactorError(
                    f"factor {factor!r}: path {path!r} is a section, not a number; name one of its fields "
                    f"({', '.join(sorted(ann.model_fields))})"
                )
            model = ann
            continue
        if not last:
            raise FactorError(
                f"factor {factor!r}: path {path!r}: {part!r} is a field, not a section"
            )
        if ann is bool or ann not in (float, int):
            raise FactorError(
                f"factor {factor!r}: path {path!r} is not a numeric field (it is {getattr(ann, '__name__', ann)}); "
                "a factor needs a float or int field"
            )
        return parts, ann is int
    raise FactorError(f"factor {factor!r}: empty path")  # pragma: no cover


def set_path(data: dict, parts: Sequence[str], value: Any) -> None:
    """Set ``data[parts[0]][parts[1]]... = value`` in a spec's ``model_dump``."""
    node = data
    for part in parts[:-1]:
        if node.get(part) is None:
            node[part] = {}
        node = node[part]
    node[parts[-1]] = value


def _dump(spec: StudySpec) -> dict:
    return spec.model_dump(exclude_none=True)


@dataclass(frozen=True)
class FactorSet:
    """An ordered set of factors (SALib's ``problem``) and how they change a spec."""

    factors: tuple[Factor, ...]

    def __post_init__(self) -> None:
        names = [f.name for f in self.factors]
        if len(set(names)) != len(names):
            raise FactorError(f"factor names must be unique: {names}")
        paths = [f.path for f in self.factors if not f.is_dummy]
        dup = sorted({p for p in paths if paths.count(p) > 1})
        if dup:
            raise FactorError(f"two factors set the same spec field: {dup}")

    def __len__(self) -> int:
        return len(self.factors)

    def __iter__(self):
        return iter(self.factors)

    @property
    def names(self) -> list[str]:
        return [f.name for f in self.factors]

    @property
    def problem(self) -> dict:
        """SALib's problem dictionary."""
        return {
            "num_vars": len(self.factors),
            "names": self.names,
            "bounds": [[f.low, f.high] for f in self.factors],
        }

    def subset(self, names: Sequence[str]) -> FactorSet:
        """The factors called ``names``, in that order.

        Parameters
        ----------
        names : sequence of str
            Factor names, each one of :attr:`names`.

        Returns
        -------
        FactorSet
            A new set of those factors, in the order of ``names``.

        Raises
        ------
        FactorError
            A name is not a factor of this set.
        """
        by = {f.name: f for f in self.factors}
        missing = [n for n in names if n not in by]
        if missing:
            raise FactorError(f"unknown factor(s) {missing}: the factors file has {self.names}")
        return FactorSet(tuple(by[n] for n in names))

    def apply(self, spec: StudySpec, x: Sequence[float]) -> StudySpec:
        """``spec`` with every factor set to its value in the design row ``x``.

        Parameters
        ----------
        spec : StudySpec
            The base spec; fields no factor sets keep their values.
        x : sequence of float
            One design row: a value per factor, in factor order, in the unit of each
            factor's spec field (the dummy's value is ignored).

        Returns
        -------
        StudySpec
            A new, validated spec (``spec`` is not changed).

        Raises
        ------
        FactorError
            ``x`` does not have one value per factor, or the spec refuses the combination
            (a rule between fields); the message names the factors and values.
        """
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != len(self.factors):
            raise FactorError(
                f"a design row needs {len(self.factors)} values ({self.names}); got {x.size}"
            )
        data = _dump(spec)
        for f, v in zip(self.factors, x):
            if not f.is_dummy:
                set_path(data, f.path.split("."), f.value(v))
        try:
            return StudySpec(**data)
        except SpecError as exc:
            shown = ", ".join(
                f"{f.name} = {v:.6g}" for f, v in zip(self.factors, x) if not f.is_dummy
            )
            raise FactorError(f"the spec refuses the factor values ({shown}): {exc}") from None

    def base_values(self, spec: StudySpec) -> dict[str, float]:
        """Each factor's value in ``spec`` (NaN for the dummy).

        Parameters
        ----------
        spec : StudySpec
            The spec to read the factors' fields from.

        Returns
        -------
        dict of str to float
            Factor name -> the value of its field in ``spec``, in the field's unit; NaN for
            the dummy and for a field left unset (``None``), except a plate ``mass``, which
            gives the plate's resolved ``mass_kg``.
        """
        out = {}
        for f in self.factors:
            if f.is_dummy:
                out[f.name] = math.nan
                continue
            node: Any = spec
            parts = f.path.split(".")
            for part in parts:
                parent, node = node, getattr(node, part)
            if node is None and parts[-1] == "mass":
                node = parent.mass_kg  # PlateSpec: mass from the default or the density
            out[f.name] = float(node) if node is not None else math.nan
        return out

    def check(self, spec: StudySpec) -> None:
        """Each factor at its low and its high end, the others at the spec's values, must be
        a valid spec (the pydantic bounds of the field and the rules between fields).

        Parameters
        ----------
        spec : StudySpec
            The base spec the ranges are checked against.

        Raises
        ------
        FactorError
            A factor's ``low`` or ``high`` end makes an invalid spec (names the factor, the
            end and the spec's reason).
        """
        for f in self.factors:
            if f.is_dummy:
                continue
            parts = f.path.split(".")
            for end, v in (("low", f.low), ("high", f.high)):
                data = _dump(spec)
                set_path(data, parts, f.value(v))
                try:
                    StudySpec(**data)
                except SpecError as exc:
                    raise FactorError(
                        f"factor {f.name!r} ({f.path}): {end} = {v:g} is outside what the spec allows: {exc}"
                    ) from None

    def to_toml(self) -> str:
        """The set as a factors TOML text that :func:`loads_factors` reads back.

        Returns
        -------
        str
            One ``[factors.NAME]`` table per factor, in order, with ``path``, ``low``,
            ``high`` and (when not empty) ``description``.
        """
        import tomli_w

        body = {}
        for f in self.factors:
            d = {"path": f.path, "low": f.low, "high": f.high}
            if f.description:
                d["description"] = f.description
            body[f.name] = d
        return tomli_w.dumps({"factors": body})


def _number(factor: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise FactorError(f"factor {factor!r}: {key} = {value!r} must be a finite number")
    return float(value)


def loads_factors(text: str, spec: StudySpec | None = None) -> FactorSet:
    """Parse a factors TOML text and check every range against a spec
    (:meth:`FactorSet.check`).

    Parameters
    ----------
    text : str
        The TOML text: one ``[factors.NAME]`` table per factor with ``path``, ``low``,
        ``high`` and optionally ``description`` and ``unit`` (at most 64 factors).
    spec : StudySpec, optional
        The spec the ranges are checked against (default: ``StudySpec()``).

    Returns
    -------
    FactorSet
        The factors in file order.

    Raises
    ------
    FactorError
        The text is not valid TOML, a factor is malformed (missing or unknown key, a path
        naming no numeric spec field, ``low >= high``) or its range does not fit ``spec``.
    """
    if not isinstance(text, str):
        raise FactorError(f"a factors file must be text, not {type(text).__name__}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise FactorError(f"factors file is not valid TOML: {exc}") from None
    table = data.get("factors")
    if not isinstance(table, dict) or not table:
        raise FactorError(
            "a factors file needs a [factors.NAME] table per factor (path, low, high); found none"
        )
    if len(table) > MAX_FACTORS:
        raise FactorError(f"{len(table)} factors: the limit is {MAX_FACTORS}")
    factors = []
    for name, body in table.items():
        if not isinstance(body, dict):
            raise FactorError(f"factor {name!r}: must be a table with path, low, high")
        unknown = sorted(set(body) - _KEYS)
        if unknown:
            raise FactorError(
                f"factor {name!r}: unknown key(s) {unknown}; allowed: {sorted(_KEYS)}"
            )
        for key in ("path", "low", "high"):
            if key not in body:
                raise FactorError(f"factor {name!r}: missing {key!r}")
        path = body["path"]
        if not isinstance(path, str) or not path:
            raise FactorError(
                f"factor {name!r}: path must be a dotted field name such as 'plate.k_dm'"
            )
        low, high = _number(name, "low", body["low"]), _number(name, "high", body["high"])
        if not low < high:
            raise FactorError(f"factor {name!r}: low = {low:g} must be < high = {high:g}")
        integer = False
        if path != DUMMY:
            _, integer = _resolve(path, name)
        factors.append(
            Factor(str(name), path, low, high, str(body.get("description", "")), integer)
        )
    fs = FactorSet(tuple(factors))
    fs.check(spec if spec is not None else StudySpec())
    return fs


def load_factors(path: str | Path, spec: StudySpec | None = None) -> FactorSet:
    """Read and check a factors TOML file (see :func:`loads_factors`).

    Parameters
    ----------
    path : str or path-like
        The factors file (UTF-8 TOML).
    spec : StudySpec, optional
        The spec the ranges are checked against (default: ``StudySpec()``).

    Returns
    -------
    FactorSet
        The factors in file order.

    Raises
    ------
    FactorError
        The file cannot be read, is not UTF-8, or is not a valid factors file for ``spec``.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise FactorError(f"cannot read factors file {str(p)!r}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise FactorError(f"factors file {str(p)!r} is not UTF-8 text") from None
    return loads_factors(text, spec)


def default_factors_path() -> Path:
    """The documented default factor set shipped with icecore (``default_factors.toml``).

    Returns
    -------
    pathlib.Path
        The path of ``default_factors.toml`` in the installed package.
    """
    return Path(str(resources.files("icecore.sensitivity") / "default_factors.toml"))


def default_factors(spec: StudySpec | None = None) -> FactorSet:
    """The documented default factor set (:func:`default_factors_path`), read and checked.

    Parameters
    ----------
    spec : StudySpec, optional
        The spec the ranges are checked against (default: ``StudySpec()``).

    Returns
    -------
    FactorSet
        The default factors.

    Raises
    ------
    FactorError
        A default range does not fit ``spec``.

    Notes
    -----
    A spec that sheds along a line (``shed.line``, an aircraft study's default) places
    its pieces along the span by the line's distribution, so the span jitter is left out.
    """
    fs = load_factors(default_factors_path())
    if spec is not None and spec.shed.line is not None:
        fs = fs.subset([f.name for f in fs.factors if f.path != "sampling.span_jitter"])
    fs.check(spec if spec is not None else StudySpec())
    return fs

"""TOML load and save of any spec: :func:`save_toml`, :func:`dumps_toml`,
:func:`loads_toml`, :func:`load_toml`."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import tomli_w

from icecore.specs.aircraft import AircraftSpec
from icecore.specs.base import SpecError, _Spec
from icecore.specs.components import FuselageSpec, NacelleSpec, SurfaceSpec
from icecore.specs.flow import FlowSpec
from icecore.specs.piece import ChunkSpec, DiscSpec, PlateSpec, RodSpec
from icecore.specs.shed import ShedLineSpec, ShedSpec
from icecore.specs.study import InletSpec, SamplingSpec, SizeSpec, StudySpec
from icecore.specs.wing import WingSpec


def _drop_none(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _drop_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_drop_none(v) for v in obj]
    return obj


def save_toml(spec: _Spec, path: str | Path) -> None:
    """Write a spec as TOML (floats written with full precision: it round-trips exactly).

    Parameters
    ----------
    spec : spec
        Any spec (:class:`StudySpec`, :class:`WingSpec`, ...): written as one table
        named after its class, fields in SI units and degrees as in the spec.
    path : str or Path
        The file, written atomically.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import icecore as ic
    >>> path = Path(tempfile.mkdtemp()) / "study.toml"
    >>> ic.save_toml(ic.StudySpec(n_trajectories=20), path)
    >>> ic.load_toml(path) == ic.StudySpec(n_trajectories=20)
    True
    """
    from icecore.store import atomic_write_bytes

    atomic_write_bytes(Path(path), dumps_toml(spec).encode())


def dumps_toml(spec: _Spec) -> str:
    """A spec as TOML text, one table named after its class (what :func:`save_toml` writes).

    Parameters
    ----------
    spec : spec
        Any spec.

    Returns
    -------
    str
        TOML; unset optional fields (None) are left out; :func:`loads_toml` reads it
        back to an equal spec.
    """
    return tomli_w.dumps({type(spec).__name__: _drop_none(spec.model_dump())})


MAX_TOML_BYTES = 1_000_000


def loads_toml(text: str, kind: type[_Spec] | None = None) -> _Spec:
    """Parse TOML text made by :func:`save_toml` (or written by hand) into a spec.

    Parameters
    ----------
    text : str
        TOML, at most ``MAX_TOML_BYTES`` long.
    kind : type, optional
        The spec class to read (e.g. ``StudySpec``); the TOML may then hold its table
        or its fields bare.  Default: the one table the TOML holds names it.

    Returns
    -------
    spec
        The validated spec.

    Raises
    ------
    SpecError
        Text that is not TOML, not one known table, or a field out of range.
    """
    if not isinstance(text, str):
        raise SpecError(f"TOML must be text (str), not {type(text).__name__}")
    if len(text) > MAX_TOML_BYTES:
        raise SpecError(f"TOML text is {len(text)} bytes: the limit is {MAX_TOML_BYTES}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"not valid TOML: {exc}") from None
    except RecursionError:
        raise SpecError("not valid TOML for a spec: nested too deeply") from None
    kinds = {
        k.__name__: k
        for k in (
            WingSpec,
            FlowSpec,
            PlateSpec,
            ChunkSpec,
            RodSpec,
            DiscSpec,
            SizeSpec,
            ShedSpec,
            ShedLineSpec,
            SamplingSpec,
            InletSpec,
            StudySpec,
            SurfaceSpec,
            FuselageSpec,
            NacelleSpec,
            AircraftSpec,
        )
    }
    if kind is None:
        names = [k for k in data if k in kinds]
        if len(names) != 1:
            raise SpecError(
                f"TOML must hold exactly one table named one of {sorted(kinds)}; found {sorted(data)}"
            )
        kind = kinds[names[0]]
        body = data[names[0]]
    else:
        body = data.get(kind.__name__, data)
    if not isinstance(body, dict):
        raise SpecError(f"TOML table {kind.__name__} must be a table")
    return kind(**body)


def load_toml(path: str | Path, kind: type[_Spec] | None = None) -> _Spec:
    """Read a spec from a TOML file (:func:`save_toml`'s, or written by hand).

    Parameters
    ----------
    path : str or Path
        The file, UTF-8, at most ``MAX_TOML_BYTES`` long.
    kind : type, optional
        The spec class to read (e.g. ``StudySpec``); the TOML may then hold its table
        or its fields bare.  Default: the one table the TOML holds names it.

    Returns
    -------
    spec
        The validated spec.

    Raises
    ------
    SpecError
        As :func:`loads_toml`, or a file over the size limit.
    """
    p = Path(path)
    if p.stat().st_size > MAX_TOML_BYTES:
        raise SpecError(f"{p}: {p.stat().st_size} bytes, the limit is {MAX_TOML_BYTES}")
    return loads_toml(p.read_text(encoding="utf-8", errors="strict"), kind)

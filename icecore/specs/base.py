"""The base of every spec: :class:`_Spec` (frozen, errors as :class:`SpecError`), the
shared validators and the limits the specs enforce."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError

from icecore import _hooks

MAX_TRAJECTORIES = 10_000_000
#: What the iterative solver handles (bench/bench_solver.py); the dense limit is
#: icecore.flow.linear.MAX_DENSE (FlowSpec.solver = "auto").
MAX_PANELS = 40_000
#: Above this Mach number the linearised compressibility rule warns (FlowSpec.mach).
MACH_LINEAR_LIMIT = 0.7


class SpecError(ValueError):
    """A spec field is out of range; the message names the field and the allowed range."""


def _describe(err: dict[str, Any]) -> str:
    ctx = err.get("ctx") or {}
    kind = err.get("type", "")
    bounds = {
        "greater_than": "must be > {gt}",
        "greater_than_equal": "must be >= {ge}",
        "less_than": "must be < {lt}",
        "less_than_equal": "must be <= {le}",
    }
    if kind in bounds:
        return bounds[kind].format(**ctx)
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')}"
    if kind == "extra_forbidden":
        return "is not a known field"
    if kind == "finite_number":
        return "must be a finite number"
    msg = err.get("msg", "is invalid")
    return msg[0].lower() + msg[1:] if msg else "is invalid"


class _Spec(BaseModel):
    """Frozen pydantic model that reports errors as :class:`SpecError`."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def __init__(self, /, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            lines = []
            for err in exc.errors():
                if err.get("type") == "value_error" and "error" in (err.get("ctx") or {}):
                    lines.append(str(err["ctx"]["error"]))
                    continue
                loc = ".".join(str(p) for p in err.get("loc", ())) or "(model)"
                value = err.get("input")
                shown = "" if isinstance(value, dict) else f" = {value!r}"
                lines.append(f"{type(self).__name__}.{loc}{shown}: {_describe(err)}")
            raise SpecError("; ".join(lines)) from None

    def replace(self, **changes: Any):
        """A copy with some fields changed (validated again)."""
        data = self.model_dump()
        data.update(changes)
        return type(self)(**data)

    # notebook display: renderers that icecore.display registers in icecore._hooks (it sits
    # above the specs, which never import it); __repr__ stays pydantic's
    def _repr_pretty_(self, p, cycle: bool) -> None:
        p.text(repr(self) if cycle else _hooks.render("spec_text", self, repr))

    def _repr_html_(self) -> str | None:
        return _hooks.render("spec_html", self, lambda _: None)


def _fail(model: str, field: str, value: Any, rule: str) -> None:
    raise ValueError(f"{model}.{field} = {value!r}: {rule}")


#: A point or a direction, m (the aircraft frame unless said otherwise).
Vec3 = tuple[float, float, float]
#: A component's or a lifting surface's name.
_NAME = r"^[A-Za-z][A-Za-z0-9_]{0,39}$"

"""Which component's mesh moves the T-tail's load of the aft-engine jet.

Starting from the default :meth:`AircraftSpec.aft_engine_jet`, one component family at a
time has one panel count doubled (the wing's chordwise and spanwise counts separately, the
fuselage's axial and around counts separately; the nacelles, pylons and fin both of
theirs; the htail both, and each alone).  Printed per case: panels, the htail's CL and the total CM at 5 and 0 degrees,
the htail's share of the lift-curve slope, and the change from the default.  Written to
``tail_convergence.json``.

    python bench/tail_convergence.py [case ...]   # default wing_chord wing_span ...
"""

from __future__ import annotations

import json
import sys
import time

from _probe import probed
from preset_convergence import _even, loads

import icecore as ic


def _surface(name, chord=1.0, span=1.0):
    def f(c):
        if isinstance(c, ic.SurfaceSpec) and c.name == name:
            w = c.wing
            return c.replace(
                wing=w.replace(n_chord=_even(w.n_chord * chord), n_span=round(w.n_span * span))
            )
        return c

    return f


def _body(kind, axial=1.0, around=1.0):
    def f(c):
        if isinstance(c, ic.FuselageSpec) and kind is ic.FuselageSpec:
            return c.replace(
                n_axial=_even(c.n_axial * axial), n_around=_even(c.n_around * around, 4)
            )
        if isinstance(c, ic.NacelleSpec) and kind is ic.NacelleSpec:
            return c.replace(
                n_meridian=_even(c.n_meridian * axial), n_around=_even(c.n_around * around, 4)
            )
        return c

    return f


CASES = {
    "default": lambda c: c,
    "wing_chord": _surface("wing", chord=2.0),
    "wing_span": _surface("wing", span=2.0),
    "fuselage_axial": _body(ic.FuselageSpec, axial=2.0),
    "fuselage_around": _body(ic.FuselageSpec, around=2.0),
    "nacelle": _body(ic.NacelleSpec, axial=2.0, around=2.0),
    "pylon": _surface("pylon", chord=2.0, span=2.0),
    "fin": _surface("fin", chord=2.0, span=2.0),
    "htail": _surface("htail", chord=2.0, span=2.0),
    "htail_chord": _surface("htail", chord=2.0),
    "htail_span": _surface("htail", span=2.0),
}


def case(name: str) -> dict:
    base = ic.AircraftSpec.aft_engine_jet()
    ac = base.replace(components=[CASES[name](c) for c in base.components])
    flow = ic.FlowSpec()
    t = time.perf_counter()
    sol = ic.solve_flow(ac, flow)
    solve_s = time.perf_counter() - t
    a5 = loads(sol)
    a0 = loads(ic.solve_flow(ac, flow.replace(aoa_deg=0.0)))
    tot5 = sol.component_loads().loc["total", "CL"]
    tot0 = ic.solve_flow(ac, flow.replace(aoa_deg=0.0)).component_loads().loc["total", "CL"]
    return {
        "case": name,
        "panels": int(sol.mesh.n_panels),
        "solve_s": solve_s,
        "htail_CL5": a5["htail"]["CL"],
        "htail_CL0": a0["htail"]["CL"],
        "CM5": a5["total"]["CM"],
        "CM0": a0["total"]["CM"],
        "tail_share": (a5["htail"]["CL"] - a0["htail"]["CL"]) / (tot5 - tot0),
        "loads5": a5,
    }


def table(rows: list[dict]) -> str:
    d = rows[0] if rows[0]["case"] == "default" else None
    lines = [
        "| case | panels | solve s | htail CL 5° | htail CL 0° | CM 5° | CM 0° | tail share of CLa | d htail CL 5° | d CM 5° |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        dh = f"{r['htail_CL5'] - d['htail_CL5']:+.4f}" if d else ""
        dm = f"{r['CM5'] - d['CM5']:+.4f}" if d else ""
        lines.append(
            f"| {r['case']} | {r['panels']} | {r['solve_s']:.0f} | {r['htail_CL5']:.4f} | "
            f"{r['htail_CL0']:.4f} | {r['CM5']:.4f} | {r['CM0']:.4f} | "
            f"{100 * r['tail_share']:.2f} % | {dh} | {dm} |"
        )
    return "\n".join(lines)


def main() -> None:
    names = sys.argv[1:] or list(CASES)
    rows = []
    for name in names:
        rows.append(case(name))
        print(f"{name}: {rows[-1]['panels']} panels, {rows[-1]['solve_s']:.0f} s", flush=True)
        with open("tail_convergence.json", "w") as fh:
            json.dump(rows, fh, indent=1)
    print(table(rows), flush=True)


if __name__ == "__main__":
    with probed():
        main()

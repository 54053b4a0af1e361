"""Mesh convergence of the aircraft presets: loads per component and the flow where the
pieces start, at the default mesh and on refined ones.

Each level scales every component's panel counts (chordwise and spanwise on the lifting
surfaces, axial and around on the fuselage and nacelles) by a factor; the finest level is
the reference.  Printed per level: panels, the solve (a flow basis), CL and CM per
component at 5 degrees and the lift-curve slope, and the near-nose velocity at the shed
stations (1 cm ahead of the leading edge, and 5 mm, 1 cm, 3 cm above and below it), as the
largest difference from the finest level in % of U.  Written to ``preset_convergence.json``.

    python bench/preset_convergence.py [preset ...]   # aft_engine_jet thesis_wing_body
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np
from _probe import probed

import icecore as ic
from icecore.montecarlo.sampling import shed_point

LEVELS = (1.0, 1.5, 2.0)
STATIONS = {"aft_engine_jet": (1.2, 1.6, 2.0, 3.0, 5.0), "thesis_wing_body": (1.5, 2.5, 3.0, 3.5)}


def _even(n: float, multiple: int = 2) -> int:
    return int(multiple * max(1, round(n / multiple)))


def refined(ac: ic.AircraftSpec, r: float) -> ic.AircraftSpec:
    """The aircraft with every panel count scaled by ``r`` (even counts; around a body a
    multiple of 4, so its mesh keeps a line of panel edges at the top, bottom and sides)."""
    if r == 1.0:
        return ac
    comps = []
    for c in ac.components:
        if isinstance(c, ic.SurfaceSpec):
            w = c.wing
            comps.append(
                c.replace(wing=w.replace(n_chord=_even(w.n_chord * r), n_span=round(w.n_span * r)))
            )
        elif isinstance(c, ic.FuselageSpec):
            comps.append(c.replace(n_axial=_even(c.n_axial * r), n_around=_even(c.n_around * r, 4)))
        else:
            comps.append(
                c.replace(n_meridian=_even(c.n_meridian * r), n_around=_even(c.n_around * r, 4))
            )
    return ac.replace(components=comps)


def probes(ac: ic.AircraftSpec, stations) -> np.ndarray:
    """Release points 1 cm ahead of the wing's leading edge at ``stations`` and points 5, 10
    and 30 mm above and below them, (n, 3) m."""
    pts = []
    for y in stations:
        p = shed_point(ic.StudySpec(aircraft=ac, shed=ic.ShedSpec(span_y=y)))
        pts.append(p)
        pts += [p + (0.0, 0.0, s * d) for s in (1.0, -1.0) for d in (0.005, 0.01, 0.03)]
    return np.array(pts)


def loads(sol) -> dict:
    table = sol.component_loads()
    out = {}
    for name in table.index:
        key = name[:-2] if name.endswith(("_r", "_l")) else name
        row = out.setdefault(key, {"CL": 0.0, "CM": 0.0})
        row["CL"] += float(table.loc[name, "CL"])
        row["CM"] += float(table.loc[name, "CM"])
    return out


def study(name: str) -> dict:
    base = getattr(ic.AircraftSpec, name)()
    flow = ic.FlowSpec()
    pts = probes(base, STATIONS[name])
    levels = []
    for r in LEVELS:
        ac = refined(base, r)
        t = time.perf_counter()
        sol = ic.solve_flow(ac, flow)
        solve_s = time.perf_counter() - t
        lo = ic.solve_flow(ac, flow.replace(aoa_deg=0.0)).component_loads().loc["total", "CL"]
        levels.append(
            {
                "factor": r,
                "panels": sol.mesh.n_panels,
                "solve_s": solve_s,
                "loads": loads(sol),
                "cl_alpha": float(
                    (sol.component_loads().loc["total", "CL"] - lo) / math.radians(flow.aoa_deg)
                ),
                "velocity": sol.velocity(pts).tolist(),
            }
        )
        print(f"{name} x{r:g}: {sol.mesh.n_panels} panels, {solve_s:.0f} s", flush=True)
    finest = levels[-1]
    v_ref = np.asarray(finest["velocity"])
    n = len(STATIONS[name])
    for lv in levels:
        err = np.linalg.norm(np.asarray(lv["velocity"]) - v_ref, axis=1) / flow.speed
        lv["velocity_error_pct"] = [float(100 * e) for e in err.reshape(n, -1).max(axis=1)]
        lv["load_change"] = {
            comp: {k: lv["loads"][comp][k] - finest["loads"][comp][k] for k in ("CL", "CM")}
            for comp in lv["loads"]
        }
    return {"preset": name, "stations": list(STATIONS[name]), "levels": levels}


def table(res: dict) -> str:
    comps = list(res["levels"][0]["loads"])
    head = "| factor | panels | solve s | CLa /rad | " + " | ".join(
        f"{c} CL | {c} CM" for c in comps
    )
    head += " | " + " | ".join(f"v y={y:g} (% U)" for y in res["stations"]) + " |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for lv in res["levels"]:
        cells = [f"{lv['factor']:g}", str(lv["panels"]), f"{lv['solve_s']:.0f}"]
        cells.append(f"{lv['cl_alpha']:.3f}")
        for c in comps:
            cells += [f"{lv['loads'][c]['CL']:.4f}", f"{lv['loads'][c]['CM']:.4f}"]
        cells += [f"{e:.2f}" for e in lv["velocity_error_pct"]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    names = sys.argv[1:] or list(STATIONS)
    out = {}
    for name in names:
        out[name] = study(name)
        print(table(out[name]), flush=True)
    with open("preset_convergence.json", "w") as fh:
        json.dump(out, fh, indent=1)


if __name__ == "__main__":
    with probed():
        main()

"""The app's two interactive targets of issue 19, timed through the app itself.

``streamlit.testing.v1.AppTest`` runs ``streamlit_app.py`` in this process, as a browser
session would drive it (no browser; the page scripts, widgets, caches and figures are
the app's own):

1. Footprint page, N pieces (default 500): the first click on a wing (flow solve and
   fast-field tables, then the flights); then, for each of a few new angles of attack,
   "change AOA and click" (target 1.5 s on a quiet machine at 500 pieces).
2. Sweep page: 5 new angles x N pieces in one click (target 5 s).

Each click's time runs from the click to the script run's end (figures built).  The
probe (``_probe.py``) prints before and after::

    python bench/app_click.py [--n 500]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from _probe import probed

ROOT = Path(__file__).resolve().parents[1]


def _click(at, key: str) -> float:
    t0 = time.perf_counter()
    at.button(key=key).click().run()
    dt = time.perf_counter() - t0
    if at.exception:
        raise RuntimeError([e.value for e in at.exception])
    return dt


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=500, help="pieces per study")
    args = ap.parse_args()

    from streamlit.testing.v1 import AppTest

    import icecore as ic

    t0 = time.perf_counter()
    ic.warmup()
    print(f"kernels loaded or compiled: {time.perf_counter() - t0:.1f} s")
    at = AppTest.from_file(str(ROOT / "streamlit_app.py"), default_timeout=900).run()
    at.switch_page("pages/3_footprint.py").run()
    at.number_input(key="in_study_n_trajectories").set_value(args.n).run()
    rows = [
        ("footprint, first click (solve, tables, flights)", None, _click(at, "btn_run_footprint"))
    ]
    for aoa in (3.0, 7.0, 9.0):
        at.number_input(key="in_flow_aoa_deg").set_value(aoa).run()
        rows.append((f"footprint, AOA -> {aoa:g} and click", 1.5, _click(at, "btn_run_footprint")))
    # the same AOA again: the app's study cache
    rows.append(("footprint, click again (cached study)", None, _click(at, "btn_run_footprint")))

    at.number_input(key="in_flow_aoa_deg").set_value(5.0).run()
    at.switch_page("pages/5_sweep.py").run()
    at.text_input(key="sweep_values_aoa_deg").set_value("1, 2, 4, 6, 8").run()
    rows.append(("sweep, 5 new AOAs in one click", 5.0, _click(at, "btn_run_sweep")))

    print(f"\n{args.n} pieces a study; load {os.getloadavg()[0]:.2f}")
    print(f"{'click':<52} {'wall s':>8} {'target (quiet) s':>17}")
    for name, target, dt in rows:
        print(f"{name:<52} {dt:8.2f} {'' if target is None else f'{target:g}':>17}")


if __name__ == "__main__":
    with probed():
        main()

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

``--browser``: the Footprint page's clicks in a real browser instead (Debian's chromium
through ``tests/app/browser.py``, a fresh server): the first study, then for each new
angle of attack typed into the sidebar, click to idle (the run's toast shown, the
script run over and the figures drawn), and the same study again (cached).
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


def _browser_clicks(n: int) -> list:
    """(what, target s, click-to-idle s) of the Footprint page in a real browser."""
    import sys

    sys.path.insert(0, str(ROOT / "tests" / "app"))
    import browser as B

    toast = "[...document.querySelectorAll('[data-testid=\"stToast\"]')].map(t => t.innerText).join('|')"
    aoa = (
        f"[...{B.SIDEBAR}.querySelectorAll('input')].find(i => "
        "(i.getAttribute('aria-label') || '').startsWith('Angle of attack'))"
    )

    def click_run(browser) -> float:
        browser.evaluate(
            "document.querySelectorAll('[data-testid=\"stToast\"]').forEach(t => t.remove())"
        )
        t0 = time.perf_counter()
        browser.click(B.BUTTON.format(label="Run study"))
        browser.wait_for(toast + ".includes('pieces')", timeout=600, interval=0.02, what="toast")
        t_toast = time.perf_counter() - t0
        browser.wait_for(f"!({B.RUNNING})", timeout=600, interval=0.02, what="idle")
        browser.evaluate("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
        dt = time.perf_counter() - t0
        print(
            f"  click -> the run's toast {t_toast:.2f} s, -> idle {dt:.2f} s: {browser.evaluate(toast)}"
        )
        return dt

    rows = []
    with (
        B.AppServer(log=ROOT / "artifacts" / "streamlit_click.log") as srv,
        B.Browser(1400, 2200) as br,
    ):
        B.run_footprint(srv, br, n=n, timeout=600)  # the first study: solve, tables, flights
        br.click(
            f"[...{B.SIDEBAR}.querySelectorAll('summary')].find(s => s.textContent.includes('Flight condition'))"
        )
        br.wait_for("!!" + aoa, timeout=60, what="the AOA input")
        for value in (3.0, 7.0, 9.0):
            br.evaluate(f"{aoa}.focus(), {aoa}.select()")
            br.send("Input.insertText", {"text": f"{value:g}"})
            for kind in ("keyDown", "keyUp"):
                br.send(
                    "Input.dispatchKeyEvent",
                    {"type": kind, "key": "Enter", "code": "Enter", "windowsVirtualKeyCode": 13},
                )
            br.wait_for(f"!({B.RUNNING})", timeout=120, what="the rerun")
            time.sleep(0.3)
            br.wait_for(f"!({B.RUNNING})", timeout=120, what="the rerun")
            rows.append((f"browser: AOA -> {value:g} and click Run", 1.5, click_run(br)))
        rows.append(("browser: click Run again (cached study)", 0.5, click_run(br)))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=500, help="pieces per study")
    ap.add_argument("--browser", action="store_true", help="in a real browser (chromium)")
    args = ap.parse_args()
    if args.browser:
        rows = _browser_clicks(args.n)
        print(f"\n{args.n} pieces a study; load {os.getloadavg()[0]:.2f}")
        for name, target, dt in rows:
            print(f"{name:<52} {dt:8.2f} {target:>17g}")
        return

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

"""Drive the real app in Debian's chromium, with nothing but the standard library and the
``websockets`` package: the Chrome DevTools protocol over a websocket (no playwright, no
downloaded browser).

* :class:`AppServer` runs ``streamlit run streamlit_app.py`` on 127.0.0.1 and a free port
  and waits for ``/_stcore/health`` to answer ``ok``.
* :class:`Browser` starts ``chromium --headless`` (the first of ``chromium`` and
  ``chromium-browser`` on ``PATH``, :func:`find_chromium`) with a private profile and a
  DevTools port, and talks to its page: navigate, evaluate JavaScript, wait for a
  condition, click an element with real mouse events (``Input.dispatchMouseEvent`` at the
  element's centre) and take screenshots.

Used by ``tests/app/test_browser.py``; ``python tests/app/browser.py`` runs the same
check by hand and prints its timings.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM_NAMES = ("chromium", "chromium-browser")


def find_chromium() -> str | None:
    """The system browser: the first of :data:`CHROMIUM_NAMES` on ``PATH`` (or None)."""
    for name in CHROMIUM_NAMES:
        exe = shutil.which(name)
        if exe:
            return exe
    return None


CHROMIUM = find_chromium()
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-dev-shm-usage",
    "--mute-audio",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",  # software WebGL for the 3D plots
]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _get(url: str, timeout: float = 2.0) -> str:
    with urllib.request.urlopen(url, timeout=timeout) as r:  # noqa: S310 - loopback only
        return r.read().decode()


class AppServer:
    """``streamlit run`` on loopback; a context manager.  ``env`` adds variables."""

    def __init__(
        self, script: str = "streamlit_app.py", env: dict | None = None, log: Path | None = None
    ):
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.script = script
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        self.log = log
        self.proc: subprocess.Popen | None = None
        self.started_s = 0.0

    def __enter__(self) -> AppServer:
        cmd = [
            sys.executable,
            "-m",
            "streamlit",
            "run",
            self.script,
            "--server.headless",
            "true",
            "--server.address",
            "127.0.0.1",
            "--server.port",
            str(self.port),
            "--browser.gatherUsageStats",
            "false",
            "--server.fileWatcherType",
            "none",
        ]
        out = open(self.log, "wb") if self.log else subprocess.DEVNULL
        t0 = time.perf_counter()
        self.proc = subprocess.Popen(
            cmd,
            cwd=ROOT,
            env=self.env,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(
                    f"streamlit exited with {self.proc.returncode} (log: {self.log})"
                )
            try:
                if _get(self.url + "/_stcore/health").strip() == "ok":
                    self.started_s = time.perf_counter() - t0
                    return self
            except OSError:
                pass
            time.sleep(0.2)
        self.__exit__(None, None, None)
        raise TimeoutError("streamlit did not answer /_stcore/health within 60 s")

    def __exit__(self, *exc) -> None:
        if self.proc and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)


class Browser:
    """Headless chromium driven over the DevTools protocol; a context manager."""

    def __init__(self, width: int = 1400, height: int = 1000):
        self.width, self.height = width, height
        self.profile = tempfile.mkdtemp(prefix="icecore-chromium-")
        self.proc: subprocess.Popen | None = None
        self.ws = None
        self._id = 0

    def __enter__(self) -> Browser:
        from websockets.sync.client import connect

        if CHROMIUM is None:
            raise FileNotFoundError(
                f"no browser on PATH (looked for {', '.join(CHROMIUM_NAMES)}): apt-get install chromium"
            )
        cmd = [
            CHROMIUM,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={self.profile}",
            "--remote-debugging-port=0",
            "--remote-debugging-address=127.0.0.1",
            f"--window-size={self.width},{self.height}",
            "about:blank",
        ]
        self.proc = subprocess.Popen(
            cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
        )
        port_file = Path(self.profile) / "DevToolsActivePort"
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not (
            port_file.exists() and port_file.read_text().strip()
        ):
            if self.proc.poll() is not None:
                raise RuntimeError(f"chromium exited with {self.proc.returncode}")
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        pages = []
        while time.monotonic() < deadline and not pages:
            pages = [
                t
                for t in json.loads(_get(f"http://127.0.0.1:{port}/json/list"))
                if t.get("type") == "page"
            ]
            time.sleep(0.1)
        self.ws = connect(
            pages[0]["webSocketDebuggerUrl"], max_size=64 * 2**20, open_timeout=10
        ).__enter__()
        self.send("Page.enable")
        self.send("Runtime.enable")
        self.send("DOM.enable")
        self.resize(self.width, self.height)
        return self

    def __exit__(self, *exc) -> None:
        try:
            if self.ws is not None:
                self.ws.close()
        finally:
            if self.proc and self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGTERM)
                try:
                    self.proc.wait(10)
                except subprocess.TimeoutExpired:
                    os.killpg(self.proc.pid, signal.SIGKILL)
            shutil.rmtree(self.profile, ignore_errors=True)

    # -- protocol ---------------------------------------------------------------------
    def send(self, method: str, params: dict | None = None, timeout: float = 30.0) -> dict:
        self._id += 1
        mid = self._id
        self.ws.send(json.dumps({"id": mid, "method": method, "params": params or {}}))
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no answer to {method} in {timeout} s")
            msg = json.loads(self.ws.recv(timeout=left))
            if msg.get("id") == mid:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})

    def resize(self, width: int, height: int) -> None:
        self.send(
            "Emulation.setDeviceMetricsOverride",
            {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
        )

    def navigate(self, url: str) -> None:
        self.send("Page.navigate", {"url": url})

    def evaluate(self, js: str):
        r = self.send(
            "Runtime.evaluate", {"expression": js, "returnByValue": True, "awaitPromise": True}
        )
        if "exceptionDetails" in r:
            raise RuntimeError(f"JavaScript error: {r['exceptionDetails'].get('text')}: {js[:80]}")
        return r.get("result", {}).get("value")

    def wait_for(self, js: str, timeout: float = 60.0, interval: float = 0.05, what: str = ""):
        """Poll a JavaScript expression until it is truthy; returns its value."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            v = self.evaluate(js)
            if v:
                return v
            time.sleep(interval)
        raise TimeoutError(f"timed out after {timeout} s waiting for {what or js[:80]}")

    def click(self, js_element: str) -> None:
        """Real mouse click (press + release) at the centre of the element ``js_element``
        (a JavaScript expression giving one element), scrolled into view first."""
        box = self.evaluate(
            f"(() => {{ const e = {js_element}; if (!e) return null; e.scrollIntoView({{block: 'center'}});"
            "const r = e.getBoundingClientRect(); return [r.left + r.width / 2, r.top + r.height / 2]; })()"
        )
        if not box:
            raise RuntimeError(f"no element for {js_element}")
        x, y = box
        self.send("Input.dispatchMouseEvent", {"type": "mouseMoved", "x": x, "y": y})
        self.send(
            "Input.dispatchMouseEvent",
            {"type": "mousePressed", "x": x, "y": y, "button": "left", "clickCount": 1},
        )
        self.send(
            "Input.dispatchMouseEvent",
            {"type": "mouseReleased", "x": x, "y": y, "button": "left", "clickCount": 1},
        )

    def set_file(self, js_input: str, path: Path) -> None:
        """Put a file into an ``<input type=file>`` (the JavaScript expression
        ``js_input``), as a user picking it would: ``DOM.setFileInputFiles``, which fires
        the input's change event."""
        r = self.send("Runtime.evaluate", {"expression": js_input, "returnByValue": False})
        obj = r.get("result", {}).get("objectId")
        if not obj:
            raise RuntimeError(f"no file input for {js_input}")
        self.send("DOM.setFileInputFiles", {"files": [str(Path(path).resolve())], "objectId": obj})

    def screenshot(self, path: Path) -> Path:
        data = self.send("Page.captureScreenshot", {"format": "png"}, timeout=60)["data"]
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(base64.b64decode(data))
        return path


# JavaScript snippets for the Streamlit page
BUTTON = (
    "[...document.querySelectorAll('button')].find(b => b.innerText.trim().endsWith({label!r}))"
)
PLOT_TITLED = "[...document.querySelectorAll('.js-plotly-plot .gtitle')].some(t => t.textContent.startsWith({prefix!r}))"
NAV_LINK = "document.querySelector('a[href$=\"/{path}\"]')"
RUNNING = "!!document.querySelector('[data-testid=\"stStatusWidget\"]')"
EXCEPTIONS = "document.querySelectorAll('[data-testid=\"stException\"]').length"


def run_footprint(
    server: AppServer, browser: Browser, n: int, shot: Path | None = None, timeout: float = 180.0
) -> dict:
    """Open the app with ``?n=<n>``, go to the footprint page with a real click on its
    navigation link, click "Run study" for real and wait for the footprint figure; returns
    timings (s) and what the page showed.

    The app is opened at its root, not at ``/footprints``: with a ``pages/`` folder next to
    the entry point, Streamlit 1.68 answers the very first request of a fresh server on a
    deep link with a spurious "Page not found" dialog (it still shows the right page).
    """
    t0 = time.perf_counter()
    browser.navigate(f"{server.url}/?n={n}")
    browser.wait_for(
        "!!" + NAV_LINK.format(path="footprints"), timeout=timeout, what="the footprint page's link"
    )
    browser.wait_for(
        f"!({RUNNING}) && document.querySelectorAll('.js-plotly-plot').length >= 1",
        timeout=timeout,
        what="the first page (kernels compiled, flow solved)",
    )
    t_loaded = time.perf_counter() - t0
    browser.click(NAV_LINK.format(path="footprints"))
    browser.wait_for(
        "!!" + BUTTON.format(label="Run study"), timeout=timeout, what="the Run study button"
    )
    browser.wait_for(f"!({RUNNING})", timeout=timeout, what="the footprint page to settle")
    t1 = time.perf_counter()
    browser.click(BUTTON.format(label="Run study"))
    browser.wait_for(
        PLOT_TITLED.format(prefix="Footprint at x"),
        timeout=timeout,
        interval=0.02,
        what="the footprint figure",
    )
    t_footprint = time.perf_counter() - t1
    browser.wait_for(
        f"!({RUNNING}) && document.querySelectorAll('.js-plotly-plot').length >= 2",
        timeout=timeout,
        what="all figures",
    )
    time.sleep(1.0)  # let plotly finish drawing before the screenshot
    titles = browser.evaluate(
        "[...document.querySelectorAll('.js-plotly-plot .gtitle')].map(t => t.textContent)"
    )
    metrics = browser.evaluate(
        "[...document.querySelectorAll('[data-testid=\"stMetric\"]')].map(m => m.innerText.replace(/\\n/g, ' '))"
    )
    dialogs = browser.evaluate(
        "[...document.querySelectorAll('[role=\"dialog\"]')].map(d => d.innerText)"
    )
    errors = browser.evaluate(EXCEPTIONS)
    if shot is not None:
        browser.screenshot(shot)
    return {
        "page_load_s": t_loaded,
        "click_to_footprint_s": t_footprint,
        "titles": titles,
        "metrics": metrics,
        "exceptions": errors,
        "dialogs": dialogs,
    }


CAPTIONS = (
    "[...document.querySelectorAll('[data-testid=\"stCaptionContainer\"]')].map(c => c.innerText)"
)
ALERTS = "[...document.querySelectorAll('[data-testid=\"stAlert\"]')].map(a => a.innerText)"
TITLES = "[...document.querySelectorAll('.js-plotly-plot .gtitle')].map(t => t.textContent)"


def run_aircraft_default(
    server: AppServer, browser: Browser, shot: Path | None = None, timeout: float = 300.0
) -> dict:
    """Open the app, go to the Aircraft page with a real click, click **Solve** on its
    default preset, then **Run study** with the form as it opens; returns the click-to-idle
    times (s), the projection shown before the click, any refusal, the figures' titles
    and the page's exceptions.

    ``timeout`` bounds each step: the solve and the study each take well under a minute on
    a quiet machine, so a page that never draws its figures (a flow dropped from the
    cache, say) fails within minutes, not after a long wait per step."""
    browser.navigate(f"{server.url}/")
    browser.wait_for("!!" + NAV_LINK.format(path="airplane"), timeout=timeout, what="the nav")
    browser.wait_for(f"!({RUNNING})", timeout=timeout, what="the first page")
    browser.click(NAV_LINK.format(path="airplane"))
    browser.wait_for("!!" + BUTTON.format(label="Solve"), timeout=timeout, what="Solve")
    browser.wait_for(f"!({RUNNING})", timeout=timeout, what="the mesh")
    t0 = time.perf_counter()
    browser.click(BUTTON.format(label="Solve"))
    browser.wait_for(
        "!!"
        + BUTTON.format(label="Run study")
        + " || document.body.innerText.includes('Not started')",
        timeout=timeout,
        what="the study form (or the solve's refusal)",
    )
    browser.wait_for(f"!({RUNNING})", timeout=timeout, what="the solve")
    solve_s = time.perf_counter() - t0
    projected = [c for c in browser.evaluate(CAPTIONS) if c.startswith("Releases")]
    study_s = float("nan")
    if projected:
        t0 = time.perf_counter()
        browser.click(BUTTON.format(label="Run study"))
        # the end: the coloured leading edge drawn, or the refusal (the status widget can
        # be missing for a moment while the run's flight is polled)
        browser.wait_for(
            PLOT_TITLED.format(prefix="Shed line coloured by")
            + " || document.body.innerText.includes('Not started')",
            timeout=timeout,
            interval=0.1,
            what="the study's figures or its refusal",
        )
        browser.wait_for(f"!({RUNNING})", timeout=timeout, interval=0.1, what="the page")
        study_s = time.perf_counter() - t0
    time.sleep(2.0)  # let plotly draw the 3D figures before the screenshot
    out = {
        "solve_s": solve_s,
        "study_s": study_s,
        "projected": projected,
        "refused": [a for a in browser.evaluate(ALERTS) if "Not started" in a],
        "titles": browser.evaluate(TITLES),
        "exceptions": browser.evaluate(EXCEPTIONS),
    }
    if shot is not None:
        browser.screenshot(shot)
    return out


SIDEBAR = "document.querySelector('[data-testid=\"stSidebar\"]')"
FILE_INPUTS = f"[...{SIDEBAR}.querySelectorAll('input[type=file]')]"


def hostile_files(folder: Path) -> dict[str, list[tuple[Path, str]]]:
    """Files a careless or hostile user might upload, with the message each must give:
    for the spec uploader (TOML) and for the airfoil uploader (.dat).  (Streamlit's
    markdown shows a message's ``<=`` as ``≤``, so the bounds' messages are matched up to
    "must be".)"""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    foil = (ROOT / "tests" / "data" / "airfoils" / "naca0012_open_te_selig.dat").read_text()
    lines = foil.splitlines()

    def dat(line: str) -> str:
        out = list(lines)
        out[5] = line
        return "\n".join(out) + "\n"

    spec = {
        "binary.toml": (bytes(range(256)) * 8, "not UTF-8 text"),
        "nested.toml": (("x = " + "[" * 5000 + "]" * 5000 + "\n").encode(), "nested too deeply"),
        "nan.toml": (b"[flow]\nspeed = nan\n", "FlowSpec.speed = nan: must be a finite number"),
        "huge.toml": (b"[flow]\nspeed = 1e308\n", "FlowSpec.speed = 1e+308: must be"),
        "hugeint.toml": (
            b"n_trajectories = 100000000000000000000000000\n",
            "StudySpec.n_trajectories = 100000000000000000000000000: must be",
        ),
        "unknown.toml": (b"bogus_field = 1\n", "StudySpec.bogus_field = 1: is not a known field"),
    }
    airfoil = {
        "binary.dat": (bytes(range(256)) * 8, "not UTF-8 text"),
        "nested.dat": (("[" * 5000 + "]" * 5000 + "\n").encode(), "no coordinates found"),
        "nan.dat": (dat("nan 0.01").encode(), "non-finite coordinate 'nan'"),
        "huge.dat": (dat("0.5 1e300").encode(), "coordinate '1e300' is out of range"),
        "unknown.dat": (dat("chord = 1").encode(), "cannot read 'chord' as a number"),
        "big.dat": (b"0 0\n" * 60_000, "the limit is 200,000 bytes"),
    }
    out: dict[str, list[tuple[Path, str]]] = {"spec": [], "airfoil": []}
    for kind, files in (("spec", spec), ("airfoil", airfoil)):
        for name, (data, message) in files.items():
            path = folder / name
            path.write_bytes(data)
            out[kind].append((path, message))
    return out


def try_uploads(server: AppServer, browser: Browser, files: dict, timeout: float = 60.0) -> list:
    """Open the app, upload each hostile file into its uploader in the sidebar (the spec
    uploader, then the airfoil uploader after picking "Uploaded .dat"), and record the
    message the sidebar shows and whether a traceback appeared."""
    browser.navigate(f"{server.url}/")
    browser.wait_for(
        f"!!{SIDEBAR} && {FILE_INPUTS}.length >= 1", timeout=timeout, what="the sidebar"
    )
    browser.wait_for(f"!({RUNNING})", timeout=timeout, what="the first page")
    # on the footprint page (nothing run) every upload's rerun draws little but the sidebar
    browser.click(NAV_LINK.format(path="footprints"))
    browser.wait_for(
        "!!" + BUTTON.format(label="Run study"), timeout=timeout, what="the Run study button"
    )
    browser.wait_for(f"!({RUNNING})", timeout=timeout, what="the footprint page")
    rows = []

    def upload(path: Path, message: str, index: str) -> None:
        browser.set_file(f"{FILE_INPUTS}.{index}", path)
        try:
            browser.wait_for(
                f"[...{SIDEBAR}.querySelectorAll('[data-testid=\"stAlert\"]')]"
                f".some(a => a.textContent.includes({path.name + ':'!r}) && a.textContent.includes({message!r}))",
                timeout=timeout,
                what=f"the message for {path.name}",
            )
            shown = True
        except TimeoutError:
            shown = False
        browser.wait_for(f"!({RUNNING})", timeout=timeout, what="the rerun")
        alerts = browser.evaluate(
            f"[...{SIDEBAR}.querySelectorAll('[data-testid=\"stAlert\"]')].map(a => a.textContent)"
        )
        rows.append(
            {
                "file": path.name,
                "expected": message,
                "shown": shown,
                "alerts": [a for a in alerts if path.name in a or message in a],
                "exceptions": browser.evaluate(EXCEPTIONS),
                "traceback": browser.evaluate("document.body.innerText.includes('Traceback')"),
            }
        )

    browser.click(
        f"[...{SIDEBAR}.querySelectorAll('summary')].find(s => s.textContent.includes('Spec file'))"
    )
    for path, message in files["spec"]:
        upload(path, message, "at(-1)")  # the spec uploader is the last in the sidebar
    # the airfoil uploader appears once "Uploaded .dat" is picked
    browser.click(
        f"[...{SIDEBAR}.querySelectorAll('summary')].find(s => s.textContent.includes('Wing'))"
    )
    radio = f"[...{SIDEBAR}.querySelectorAll('label')].find(l => l.textContent.trim() === 'Uploaded .dat')"
    browser.wait_for(f"!!({radio})", timeout=timeout, what="the airfoil source radio")
    browser.click(radio)
    browser.wait_for(f"{FILE_INPUTS}.length >= 2", timeout=timeout, what="the airfoil uploader")
    for path, message in files["airfoil"]:
        upload(path, message, "at(0)")
    return rows


if __name__ == "__main__":  # pragma: no cover - a manual check with timings
    import argparse

    p = argparse.ArgumentParser(
        description="serve the app, run the footprint page in chromium, print timings"
    )
    p.add_argument("-n", type=int, default=500)
    p.add_argument("--shot", default=str(ROOT / "artifacts" / "footprint_page.png"))
    p.add_argument("--height", type=int, default=2200)
    p.add_argument(
        "--cold",
        action="store_true",
        help="serve with an empty NUMBA_CACHE_DIR (kernels compile on first load)",
    )
    a = p.parse_args()
    env = {"NUMBA_CACHE_DIR": tempfile.mkdtemp(prefix="numba-cold-")} if a.cold else {}
    with (
        AppServer(env=env, log=ROOT / "artifacts" / "streamlit.log") as srv,
        Browser(1400, a.height) as br,
    ):
        print(
            f"server up in {srv.started_s:.1f} s"
            + (f" (cold numba cache {env['NUMBA_CACHE_DIR']})" if a.cold else "")
        )
        r = run_footprint(srv, br, a.n, Path(a.shot))
        print(
            f"1. fresh server, N = {a.n}: first page {r['page_load_s']:.1f} s; click -> footprint {r['click_to_footprint_s']:.2f} s "
            "(flow-field tabulation + trajectories)"
        )
        print("   ", r["titles"][0], "|", " | ".join(r["metrics"]))
        r = run_footprint(srv, br, a.n, None)
        print(
            f"2. new session, same spec (cached study): first page {r['page_load_s']:.1f} s; click -> footprint {r['click_to_footprint_s']:.2f} s"
        )
        r = run_footprint(srv, br, a.n + 1, None)
        print(
            f"3. new session, N = {a.n + 1} (new study, warm kernels and field): click -> footprint {r['click_to_footprint_s']:.2f} s"
        )
        print("   ", " | ".join(r["metrics"]))

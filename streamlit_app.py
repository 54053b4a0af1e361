"""icecore in the browser: ``streamlit run streamlit_app.py``.

A parametric ice-shedding study (the thesis's chapter 3) in seven pages: wing & flow,
trajectories, footprint, statistics, sweeps, sensitivity and the whole aircraft's flow.  This entry point draws the shared sidebar
(the StudySpec, same on every page), compiles the kernels once per process behind a
spinner, and hands over to the page the user picked.  The pages are in ``pages/`` and
are the ``st.Page`` entries below (``st.navigation`` runs only those).  The helper modules
they share are named with a leading underscore, so Streamlit never lists them as pages:

* ``pages/_spec_form.py``: which widget sets which spec field; widget values -> StudySpec;
* ``pages/_session.py``: this session's state (defaults, URL, uploads) and its spec;
* ``pages/_sidebar.py``: the shared sidebar's widgets;
* ``pages/_cache.py``: kernels, flow solutions, studies and statistics cached per process,
  bounded in bytes; the run budget, the run gate and shared runs (``icecore.ui.serve``);
* ``pages/_run.py``: the Run button, its budget check, queue place, progress and Cancel,
  which result a page shows;
* ``pages/_display.py``: figures, downloads and messages.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import streamlit as st  # noqa: E402

from pages import _cache as cache  # noqa: E402
from pages import _display as display  # noqa: E402
from pages import _sidebar as sidebar  # noqa: E402

st.set_page_config(
    page_title="icecore: where shed ice goes", page_icon=":material/ac_unit:", layout="wide"
)

# URL paths differ on purpose from the names Streamlit derives from the file names
# ("footprint" for 3_footprint.py): where they coincide, a fresh session opened on that URL
# (and AppTest.switch_page) runs the page file by itself, without this entry point and
# its sidebar (Streamlit 1.68).
PAGES = [
    st.Page(
        "pages/1_wing_flow.py",
        title="Wing & flow",
        icon=":material/flight:",
        url_path="wing",
        default=True,
    ),
    st.Page(
        "pages/2_trajectories.py",
        title="Trajectories",
        icon=":material/timeline:",
        url_path="paths",
    ),
    st.Page(
        "pages/3_footprint.py",
        title="Footprint",
        icon=":material/scatter_plot:",
        url_path="footprints",
    ),
    st.Page(
        "pages/4_statistics.py", title="Statistics", icon=":material/bar_chart:", url_path="stats"
    ),
    st.Page(
        "pages/5_sweep.py", title="Sweep", icon=":material/stacked_line_chart:", url_path="sweeps"
    ),
    st.Page(
        "pages/6_sensitivity.py", title="Sensitivity", icon=":material/tune:", url_path="screening"
    ),
    st.Page(
        "pages/7_aircraft.py",
        title="Aircraft",
        icon=":material/airplanemode_active:",
        url_path="airplane",
    ),
]

page = st.navigation(PAGES)
try:
    sidebar.sidebar()
    cache.ensure_kernels()
    page.run()
except (
    Exception
) as exc:  # a bug, not an input problem (those are shown by the widgets): no traceback in the page
    logging.getLogger("icecore.app").exception("page %r failed", page.title)
    st.error(f"{display.UNEXPECTED} {type(exc).__name__}: {exc}", icon=":material/bug_report:")

"""icecore in the browser: ``streamlit run streamlit_app.py``.

A parametric ice-shedding study (the thesis's chapter 3) in five pages: wing & flow,
trajectories, footprint, statistics and sweeps.  This entry point draws the shared sidebar
(the StudySpec, same on every page), compiles the kernels once per process behind a
spinner, and hands over to the page the user picked.  The pages are in ``pages/``; the
code they share is ``pages/_common.py``.
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import streamlit as st  # noqa: E402

from pages import _common as common  # noqa: E402

st.set_page_config(page_title="icecore: where shed ice goes", page_icon=":material/ac_unit:", layout="wide")

# URL paths differ on purpose from the names Streamlit derives from the file names
# ("footprint" for 3_footprint.py): where they coincide, a fresh session opened on that URL
# (and AppTest.switch_page) runs the page file by itself, without this entry point and
# its sidebar (Streamlit 1.68).
PAGES = [
    st.Page("pages/1_wing_flow.py", title="Wing & flow", icon=":material/flight:", url_path="wing", default=True),
    st.Page("pages/2_trajectories.py", title="Trajectories", icon=":material/timeline:", url_path="paths"),
    st.Page("pages/3_footprint.py", title="Footprint", icon=":material/scatter_plot:", url_path="footprints"),
    st.Page("pages/4_statistics.py", title="Statistics", icon=":material/bar_chart:", url_path="stats"),
    st.Page("pages/5_sweep.py", title="Sweep", icon=":material/stacked_line_chart:", url_path="sweeps"),
]

page = st.navigation(PAGES)
try:
    common.sidebar()
    common.ensure_kernels()
    page.run()
except Exception as exc:  # a bug, not an input problem (those are shown by the widgets): no traceback in the page
    logging.getLogger("icecore.app").exception("page %r failed", page.title)
    st.error(f"{common.UNEXPECTED} {type(exc).__name__}: {exc}", icon=":material/bug_report:")

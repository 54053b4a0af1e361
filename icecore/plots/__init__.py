"""Plotly figure builders shared by the Streamlit app, the CLI and the report writer.

Every builder takes icecore objects (a :class:`~icecore.flow.solution.FlowSolution`, a
:class:`~icecore.particle.trajectory.BatchResult`, a
:class:`~icecore.montecarlo.runner.StudyResult`, arrays, statistics tables) and returns a
``plotly.graph_objects.Figure``; none of them runs a flow solve or a trajectory.  Figures
follow the thesis's chapter 3 (figure numbers in each docstring) and the same rules:

* axes are titled with their units (SI, angles in degrees);
* footprint plots use y across and z up at equal scale, with the wing drawn red at the
  plane (as the thesis draws it) and an engine inlet as a circle;
* outcomes always have the same colours (:data:`OUTCOME_COLORS`): crossed blue, struck
  orange (dashed paths), time-out grey, diverged purple, ingested (by an engine) green;
* series (several N, several AOA) cycle through :data:`SERIES_COLORS`, which holds no red.

:func:`save_figure` writes HTML (plotly.js shared once per folder) and, where the
``kaleido`` exporter works, PNG.

The builders live in one module per figure family, re-exported here (``from icecore import
plots``; ``plots.<builder>(...)`` is the public API):

* :mod:`icecore.plots.flow`: the wing, section Cp, CL against AOA;
* :mod:`icecore.plots.aircraft`: Cp on a whole aircraft, loads per component, impacts;
* :mod:`icecore.plots.trajectories`: the paths of a batch of plates;
* :mod:`icecore.plots.footprint`: footprints on the plane and their density;
* :mod:`icecore.plots.risk`: the risk along a shed line against station, and the line
  on the aircraft in 3D coloured by it;
* :mod:`icecore.plots.stats`: fitted PDFs, ECDFs with KS checks, convergence against N;
* :mod:`icecore.plots.export`: HTML and PNG files (the kaleido exporter and its thread);
* :mod:`icecore.plots._common`: the colours, the layout and the helpers they share.
"""

from __future__ import annotations

from icecore.plots._common import _FONT as _FONT
from icecore.plots._common import _TEMPLATE as _TEMPLATE
from icecore.plots._common import FIT_COLOR as FIT_COLOR
from icecore.plots._common import INLET_COLOR as INLET_COLOR
from icecore.plots._common import OUTCOME_COLORS as OUTCOME_COLORS
from icecore.plots._common import OUTCOME_DASH as OUTCOME_DASH
from icecore.plots._common import SERIES_COLORS as SERIES_COLORS
from icecore.plots._common import WING_COLOR as WING_COLOR
from icecore.plots._common import _add_inlet as _add_inlet
from icecore.plots._common import _add_wing_outline as _add_wing_outline
from icecore.plots._common import _counts as _counts
from icecore.plots._common import _edge_lines as _edge_lines
from icecore.plots._common import _edge_trace as _edge_trace
from icecore.plots._common import _equal_axes as _equal_axes
from icecore.plots._common import _equal_scene as _equal_scene
from icecore.plots._common import _footprints as _footprints
from icecore.plots._common import _layout as _layout
from icecore.plots._common import _mesh_triangles as _mesh_triangles
from icecore.plots._common import _plane_x as _plane_x
from icecore.plots._common import _results_mapping as _results_mapping
from icecore.plots._common import _series_color as _series_color
from icecore.plots._common import _wing_mesh3d as _wing_mesh3d
from icecore.plots._common import _wing_plane_outline as _wing_plane_outline
from icecore.plots._common import _wing_spec_of as _wing_spec_of
from icecore.plots.aircraft import _cp_limits as _cp_limits
from icecore.plots.aircraft import _diverging_scale as _diverging_scale
from icecore.plots.aircraft import _panel_triangles as _panel_triangles
from icecore.plots.aircraft import aircraft_cp_figure as aircraft_cp_figure
from icecore.plots.aircraft import component_loads_figure as component_loads_figure
from icecore.plots.aircraft import impact_figure as impact_figure
from icecore.plots.export import _EXPORTERS as _EXPORTERS
from icecore.plots.export import PNG_FIGURE_S as PNG_FIGURE_S
from icecore.plots.export import PNG_START_S as PNG_START_S
from icecore.plots.export import SavedFigures as SavedFigures
from icecore.plots.export import _Exporters as _Exporters
from icecore.plots.export import _figure_png as _figure_png
from icecore.plots.export import _png_failure as _png_failure
from icecore.plots.export import _PngExporter as _PngExporter
from icecore.plots.export import _start_png_exporter as _start_png_exporter
from icecore.plots.export import figure_html as figure_html
from icecore.plots.export import png_exporter as png_exporter
from icecore.plots.export import save_figure as save_figure
from icecore.plots.flow import cl_alpha_figure as cl_alpha_figure
from icecore.plots.flow import section_cp_figure as section_cp_figure
from icecore.plots.flow import wing_figure as wing_figure
from icecore.plots.footprint import density_figure as density_figure
from icecore.plots.footprint import footprint_figure as footprint_figure
from icecore.plots.risk import leading_edge_risk_figure as leading_edge_risk_figure
from icecore.plots.risk import risk_map_figure as risk_map_figure
from icecore.plots.stats import _as_samples as _as_samples
from icecore.plots.stats import _ks_lines as _ks_lines
from icecore.plots.stats import convergence_figure as convergence_figure
from icecore.plots.stats import ecdf_figure as ecdf_figure
from icecore.plots.stats import pdf_figure as pdf_figure
from icecore.plots.trajectories import _section_outline_xz as _section_outline_xz
from icecore.plots.trajectories import trajectories_figure as trajectories_figure

__all__ = [
    "OUTCOME_COLORS",
    "SERIES_COLORS",
    "WING_COLOR",
    "INLET_COLOR",
    "wing_figure",
    "section_cp_figure",
    "cl_alpha_figure",
    "aircraft_cp_figure",
    "component_loads_figure",
    "impact_figure",
    "risk_map_figure",
    "leading_edge_risk_figure",
    "trajectories_figure",
    "footprint_figure",
    "density_figure",
    "pdf_figure",
    "ecdf_figure",
    "convergence_figure",
    "figure_html",
    "save_figure",
    "SavedFigures",
    "png_exporter",
    "PNG_START_S",
    "PNG_FIGURE_S",
]

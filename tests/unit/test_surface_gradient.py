"""The least-squares surface gradient (icecore.geometry.gradient) on flat panel strips."""

from __future__ import annotations

import numpy as np

from icecore.geometry.gradient import surface_gradient
from icecore.geometry.mesh import PanelMesh


def _strip_mesh(n_rows: int = 8, n_cols: int = 3, shear: float = 0.0, cut: bool = False):
    """A flat n_rows x n_cols grid of unit quads in the plane z = 0 (rows along y); the
    middle column's vertices sheared along x by ``shear * y**2``, and with ``cut`` the two
    edge lines on its sides made cuts (as body lines are)."""
    xs = np.arange(n_cols + 1, dtype=float)
    ys = np.arange(n_rows + 1, dtype=float)
    verts = np.array([[x, y, 0.0] for y in ys for x in xs])
    for k, (x, y, _) in enumerate(verts):
        if 0 < x < n_cols:
            verts[k, 0] += shear * y**2
    idx = lambda i, j: j * (n_cols + 1) + i  # noqa: E731
    quads = np.array(
        [
            [idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]
            for j in range(n_rows)
            for i in range(n_cols)
        ]
    )
    cuts = []
    if cut:
        for j in range(n_rows):
            for i in (1, 2):
                cuts.append((idx(i, j), idx(i, j + 1)))
    return PanelMesh.from_quads(verts, quads, cut_edges=cuts, require_closed=False)


def test_linear_values_have_their_exact_gradient():
    mesh = _strip_mesh()
    c = mesh.centroids
    g = surface_gradient(mesh, 2.0 * c[:, 0] - 3.0 * c[:, 1])
    assert np.allclose(g[:, :2], [2.0, -3.0], atol=1e-12)


def test_a_strip_between_two_cuts_has_no_gradient_across_it():
    # the middle column's panels see only their neighbours along the strip, a hair off
    # its axis (the shear): the value's change along the strip (here y^2, whose central
    # difference is 2 y) must not be read as a gradient across it, divided by that hair
    mesh = _strip_mesh(shear=1e-5, cut=True)
    c = mesh.centroids
    g = surface_gradient(mesh, c[:, 1] ** 2)
    middle = np.flatnonzero((c[:, 0] > 1.0) & (c[:, 0] < 2.0))
    inner = middle[(c[middle, 1] > 1.0) & (c[middle, 1] < 7.0)]  # two neighbours each
    assert np.allclose(g[inner, 1], 2.0 * c[inner, 1], rtol=1e-3)
    assert np.abs(g[inner, 0]).max() < 1e-3 * np.abs(g[inner, 1]).min()

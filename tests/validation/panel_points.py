"""Points just off a mesh's panels, for the fast field's error-contract tests."""

import numpy as np


def off_panel_points(mesh, rng, n, h_min=2e-3, h_max=5e-2, sel=None):
    """``n`` points off random panels (of ``sel``, a panel mask; all by default), at a
    random point of each panel (bilinear in its corners), ``h_min`` (the default contact
    distance, 2 mm) to ``h_max`` m out along the normal, log-spaced."""
    if sel is None:
        idx = rng.integers(0, mesh.n_panels, n)
    else:
        idx = rng.choice(np.flatnonzero(sel), n)
    s, t = rng.random(n), rng.random(n)
    c = mesh.corners[idx]
    base = (
        ((1 - s) * (1 - t))[:, None] * c[:, 0]
        + (s * (1 - t))[:, None] * c[:, 1]
        + (s * t)[:, None] * c[:, 2]
        + ((1 - s) * t)[:, None] * c[:, 3]
    )
    h = np.exp(rng.uniform(np.log(h_min), np.log(h_max), n))
    return base + h[:, None] * mesh.normals[idx]


def near_wake_points(wake, rng, n, r_min=2e-3, r_max=1e-1):
    """``n`` points near the Kutta wake's vortex segments (``FastField.wake``, its edge
    tables): at a random point of a random edge, ``r_min`` to ``r_max`` m away in a random
    direction, log-spaced (where its trailing lines make the tabulated wake fail)."""
    ed = wake.edges[rng.integers(0, len(wake.edges), n)]
    t = rng.random(n)[:, None]
    base = wake.verts[ed[:, 0]] * (1 - t) + wake.verts[ed[:, 1]] * t
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    r = np.exp(rng.uniform(np.log(r_min), np.log(r_max), n))
    return base + r[:, None] * d


def served_flags(grid, lev: int) -> np.ndarray:
    """The flags of level ``lev``'s cells that have their whole stencil in the level (the
    cells a point can read; the others are flagged 1, never tabulated)."""
    n = grid.shape[lev] - 1
    start = grid.cell_off[lev]
    f = grid.flags[start : start + int(np.prod(n))].reshape(tuple(n))
    return f[1:-1, 1:-1, 1:-1]

"""The panel method's linear system: dense LU, or GMRES with a matrix-free operator.

The Dirichlet system (docs/physics.md section 2) is

    C_eff mu = -B sigma,    C_eff = C + W (E_upper - E_lower),

with C, B the doublet and source potential influence of the body panels at their
collocation points (:func:`icecore.flow.kernels.influence.influence_matrices`), W (N, S) the doublet
influence of the S Kutta-wake panels and ``E_upper``, ``E_lower`` (S, N) the selections
that make each wake panel's strength ``mu[upper] - mu[lower]``.

``method="direct"`` assembles C and B densely (16 N² bytes) and LU-solves: the result is
bit for bit what :func:`icecore.flow.solver.solve_flow` always gave.

``method="iterative"`` never forms C or B.  Every entry of either matrix is, by the far-field
switch, either a point-panel potential (beyond ``far_factor`` sizes of panel j) or the
exact quad potential.  So

    C mu = P_C mu + (C - P_C)_near mu,

where ``P_C mu`` is the point-doublet potential of *every* other panel, summed on the fly
(:func:`icecore.flow.kernels.influence.point_potential_sum`, no storage), and the correction
``C - P_C`` is non-zero only on the near pairs (within ``far_factor`` sizes of panel j, and
the panel itself), stored as a scipy sparse matrix.  The sum reproduces each dense entry
to round-off: the iterative solution differs from the direct one only by the GMRES
tolerance, never by an approximation of the operator.  The right-hand sides go through
the same split, all in the one pass that builds the correction.  The wake's W is stored
dense (N × S, S is a few hundred at most).

GMRES is preconditioned by block-Jacobi: the panels are grouped by k-means on the
centroids (as :mod:`icecore.flow.fastfield` groups its clusters) and each cluster's block
of the exact near-field C_eff is LU-factorised.  Several right-hand sides are solved by
one GMRES on their block-diagonal system, each product applying the operator to all of
them at once.

``method="auto"`` takes the direct solve up to ``max_dense`` panels and the iterative one
beyond (see ``bench/bench_solver.py`` and ``docs/solver.md`` for the measurements behind
the default).
"""

from __future__ import annotations

import time
import tracemalloc
from typing import Literal

import numpy as np
import scipy.cluster.vq
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from icecore.flow.kernels.influence import (
    influence_matrices,
    near_pattern,
    near_potential_entries,
    point_potential_sum,
    sparse_columns_product,
)

__all__ = [
    "MAX_DENSE",
    "NearField",
    "cluster_labels",
    "dense_matrices",
    "near_field",
    "solve_doublets",
    "solve_doublets_many",
]

#: Above this many body panels ``method="auto"`` solves iteratively (bench/bench_solver.py).
MAX_DENSE = 5000

#: Panels per block of the block-Jacobi preconditioner (k-means clusters).
BLOCK_PANELS = 200


def _near_pattern(centroids: np.ndarray, sizes: np.ndarray, far_factor: float):
    """CSC pattern (``indptr`` int64, ``indices`` int32) of the pairs (i, j) with
    ``|x_i - c_j| <= far_factor * size_j``: rows are collocation points (the centroids),
    columns panels; the diagonal is always in (distance 0)."""
    # a hair wider than the kernels' own test so that no pair they treat as near is lost
    radius = np.ascontiguousarray(far_factor * sizes * (1.0 + 1e-9))
    lo = centroids.min(axis=0)
    extent = float(np.ptp(centroids, axis=0).max()) or 1.0
    # cells about a typical ball radius; at most 128 per axis (2M cells)
    h = max(float(np.median(radius)), extent / 128.0, 1e-12)
    dims = np.minimum(np.floor(np.ptp(centroids, axis=0) / h).astype(np.int64) + 1, 129)
    cell = np.minimum(np.floor((centroids - lo) / h).astype(np.int64), dims - 1)
    ids = (cell[:, 0] * dims[1] + cell[:, 1]) * dims[2] + cell[:, 2]
    cell_points = np.argsort(ids, kind="stable").astype(np.int64)
    cell_start = np.searchsorted(ids[cell_points], np.arange(int(np.prod(dims)) + 1)).astype(
        np.int64
    )
    return near_pattern(
        np.ascontiguousarray(centroids), centroids, radius, lo, h, dims, cell_start, cell_points
    )


def _point_doublet_block(x: np.ndarray, c: np.ndarray, an: np.ndarray) -> np.ndarray:
    """Point-doublet potentials (R, K) of panels with centroids ``c`` (K, 3) and area times
    normal ``an`` (K, 3) at points ``x`` (R, 3), 0 at coincident points: the part of C
    that :func:`icecore.flow.kernels.influence.point_potential_sum` gives."""
    r = x[:, None, :] - c[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", r, r)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = -np.einsum("ijk,jk->ij", r, an) / (4.0 * np.pi * r2 * np.sqrt(r2))
    p[r2 == 0.0] = 0.0
    return p


def cluster_labels(centroids: np.ndarray, panels_per_cluster: int) -> np.ndarray:
    """k-means clusters of the centroids (N,) int64, as :mod:`icecore.flow.fastfield`
    groups its panels (seeded: the same mesh always gives the same clusters)."""
    n = centroids.shape[0]
    k = int(max(1, round(n / panels_per_cluster)))
    if k == 1:
        return np.zeros(n, dtype=np.int64)
    _, labels = scipy.cluster.vq.kmeans2(centroids, k, seed=0, minit="++")
    return np.unique(labels, return_inverse=True)[1].reshape(-1).astype(np.int64)


class NearField:
    """The near-field correction of a panel mesh and its matrix-free system operator.

    Attributes
    ----------
    dc : scipy.sparse.csc_matrix (N, N)
        ``C - P_C`` on the near pairs (dimensionless), P_C the point-doublet potentials.
    b_sigma : (N, K) float64
        ``(B - P_B) sigma`` on the near pairs for each of the K source distributions, m²/s.
    wake : (N, S) float64
        Doublet potential influence of the wake panels at the collocation points.
    """

    def __init__(self, mesh, wake, te_upper, te_lower, sigma, far_factor: float):
        n = mesh.n_panels
        self.n = n
        self.centroids = np.ascontiguousarray(mesh.centroids)
        self.self_index = np.arange(n, dtype=np.int64)
        self.areas = np.ascontiguousarray(mesh.areas)
        self.normals = np.ascontiguousarray(mesh.normals)
        self.te_upper = np.asarray(te_upper, dtype=np.int64)
        self.te_lower = np.asarray(te_lower, dtype=np.int64)
        sigma = np.asarray(sigma, dtype=np.float64)
        self._rhs_shape = sigma.shape
        # every source distribution rides on the one pass over the near pairs
        self.sigma = np.ascontiguousarray(sigma.reshape(n, -1))
        indptr, indices = _near_pattern(self.centroids, mesh.sizes, far_factor)
        # column ranges of about equal work, several per thread (the columns' lengths vary)
        parts = 64
        col_bounds = np.searchsorted(indptr, np.linspace(0, indptr[-1], parts + 1)).astype(np.int64)
        col_bounds[0], col_bounds[-1] = 0, n
        dc, self.b_sigma = near_potential_entries(
            self.centroids,
            self.self_index,
            indptr,
            indices,
            mesh.corners,
            self.centroids,
            self.normals,
            self.areas,
            mesh.sizes,
            float(far_factor),
            self.sigma,
            np.maximum.accumulate(col_bounds),
        )
        if indptr[-1] < 2**31:
            indptr = indptr.astype(np.int32)
        self.dc = scipy.sparse.csc_matrix((dc, indices, indptr), shape=(n, n))
        # the product's column ranges: a fixed number, so its sums are the same on any
        # number of threads
        self._col_bounds = np.maximum.accumulate(
            np.searchsorted(self.dc.indptr, np.linspace(0, self.dc.nnz, 17)).astype(np.int64)
        )
        self._col_bounds[0], self._col_bounds[-1] = 0, n
        if wake.n:
            # the wake panels are long (many spans): exact everywhere, as in the dense solve
            self.wake, _ = influence_matrices(
                self.centroids,
                -np.ones(n, dtype=np.int64),
                wake.corners,
                wake.centroids,
                wake.normals,
                wake.areas,
                wake.sizes,
                0.0,
            )
        else:
            self.wake = np.zeros((n, 0))

    @property
    def nbytes(self) -> int:
        """Bytes held by the operator's arrays."""
        m = self.dc
        return int(self.wake.nbytes + m.data.nbytes + m.indices.nbytes + m.indptr.nbytes)

    def point_part(self, q: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Point-panel potentials of every other panel at each collocation point, (K, N)
        m²/s, for K sets of point sources ``q`` (K, N) and doublets ``a`` (K, N, 3)."""
        return point_potential_sum(self.centroids, self.self_index, self.centroids, q, a)

    def matvec(self, mu: np.ndarray) -> np.ndarray:
        """``C_eff mu``, the wake folded in: ``mu`` (N,) or K columns (N, K)."""
        mu = np.asarray(mu, dtype=np.float64)
        cols = np.ascontiguousarray(mu.reshape(self.n, -1))
        k = cols.shape[1]
        a = np.ascontiguousarray((cols.T * self.areas)[:, :, None] * self.normals[None, :, :])
        y = np.ascontiguousarray(self.point_part(np.zeros((k, self.n)), a).T)
        d = self.dc
        y += sparse_columns_product(d.indptr, d.indices, d.data, self.n, cols, self._col_bounds)
        if self.wake.shape[1]:
            y += self.wake @ (cols[self.te_upper] - cols[self.te_lower])
        return y.reshape(mu.shape)

    def rhs(self) -> np.ndarray:
        """``-B sigma``, in the shape ``sigma`` was given: (N,) or (N, K)."""
        q = np.ascontiguousarray(self.sigma.T * self.areas)
        point = self.point_part(q, np.zeros((q.shape[0], self.n, 3))).T
        return -(point + self.b_sigma).reshape(self._rhs_shape)

    def block(self, rows: np.ndarray) -> np.ndarray:
        """The exact ``C_eff[rows][:, rows]`` (dense), wake folded in."""
        an = self.areas[rows, None] * self.normals[rows]
        block = _point_doublet_block(self.centroids[rows], self.centroids[rows], an)
        block += self.dc[:, rows][rows, :].toarray()
        if self.wake.shape[1]:
            local = np.full(self.n, -1, dtype=np.int64)
            local[rows] = np.arange(rows.size)
            for sel, sign in ((self.te_upper, 1.0), (self.te_lower, -1.0)):
                pos = local[sel]
                keep = np.flatnonzero(pos >= 0)
                if keep.size:
                    np.add.at(block.T, pos[keep], sign * self.wake[rows][:, keep].T)
        return block

    def block_jacobi(self, block_panels: int = BLOCK_PANELS):
        """Block-Jacobi preconditioner: LU of C_eff's diagonal blocks over k-means clusters
        of the centroids (as :mod:`icecore.flow.fastfield` groups its clusters).

        Returns the preconditioner, a function of residuals (N, K), and the number of
        blocks.
        """
        labels = cluster_labels(self.centroids, block_panels)
        order = np.argsort(labels, kind="stable")
        bounds = np.searchsorted(labels[order], np.arange(labels.max() + 2))
        inverses = []
        for b in range(len(bounds) - 1):
            rows = np.sort(order[bounds[b] : bounds[b + 1]])
            # the blocks are small and well conditioned (1/2 on the diagonal): their
            # inverses apply in one product, where a LU solve per block costs its overhead
            inverses.append((rows, scipy.linalg.inv(self.block(rows), check_finite=False)))

        def apply(r):
            out = np.empty_like(r)
            for rows, inv in inverses:
                out[rows] = inv @ r[rows]
            return out

        return apply, len(inverses)


def near_field(mesh, wake, te_upper, te_lower, sigma, far_factor: float) -> NearField:
    """The matrix-free operator of :func:`solve_doublets`'s iterative method (for tests)."""
    return NearField(mesh, wake, te_upper, te_lower, sigma, far_factor)


def dense_matrices(mesh, wake, te_upper, te_lower, far_factor):
    """The dense ``C_eff`` (the wake's doublet columns folded in) and ``B``, (N, N) each."""
    n = mesh.n_panels
    C, B = influence_matrices(
        mesh.centroids,
        np.arange(n, dtype=np.int64),
        mesh.corners,
        mesh.centroids,
        mesh.normals,
        mesh.areas,
        mesh.sizes,
        far_factor,
    )
    if wake.n:
        Cw, _ = influence_matrices(
            mesh.centroids,
            -np.ones(n, dtype=np.int64),
            wake.corners,
            wake.centroids,
            wake.normals,
            wake.areas,
            wake.sizes,
            0.0,
        )
        np.add.at(C, (slice(None), te_upper), Cw)
        np.subtract.at(C, (slice(None), te_lower), Cw)
    return C, B


def _direct(mesh, wake, te_upper, te_lower, sigma, far_factor):
    # exactly the dense path solve_flow always had (same calls, same order of operations)
    t0 = time.perf_counter()
    C, B = dense_matrices(mesh, wake, te_upper, te_lower, far_factor)
    t_assemble = time.perf_counter() - t0
    rhs = -(B @ sigma)
    peak = C.nbytes + B.nbytes
    del B
    t1 = time.perf_counter()
    mu = scipy.linalg.solve(C, rhs, overwrite_a=True, overwrite_b=True, check_finite=False)
    t_solve = time.perf_counter() - t1
    info = {
        "method": "direct",
        "iterations": 0,
        "residual": float("nan"),
        "assemble_s": t_assemble,
        "solve_s": t_solve,
        "matrix_bytes": int(peak),
    }
    return mu, info


def _gmres(nf: NearField, precond, rhs, tol, restart, maxiter) -> tuple[np.ndarray, int, float]:
    """One preconditioned GMRES for every right-hand side (the columns of ``rhs``, (N, K)):
    ``(mu (N, K), inner iterations, largest relative residual)``.

    The K systems share the operator, so they are solved as one block-diagonal system of
    size N K: each iteration applies the operator to K columns at once, which costs little
    more than one (:func:`~icecore.flow.kernels.influence.point_potential_sum` takes a
    pair's geometry once for all), and the Krylov space converges about as fast as the
    slowest column alone.  Each column is scaled to unit norm and the block's tolerance is
    ``tol / sqrt(K)``, so every column meets ``tol`` on its own.
    """
    n, k = rhs.shape
    scale = np.linalg.norm(rhs, axis=0)
    scale[scale == 0.0] = 1.0  # a zero right-hand side: its column stays 0

    def stacked(apply):
        def f(x):
            cols = np.ascontiguousarray(x.reshape(k, n).T)
            return np.ascontiguousarray(apply(cols).T).reshape(-1)

        return scipy.sparse.linalg.LinearOperator((n * k, n * k), matvec=f, dtype=np.float64)

    op, pre = stacked(nf.matvec), stacked(precond)
    b = np.ascontiguousarray((rhs / scale).T).reshape(-1)
    count = [0]

    def callback(_):
        count[0] += 1

    # start from the block-Jacobi solution: it already holds most of the answer
    x, status = scipy.sparse.linalg.gmres(
        op,
        b,
        x0=pre.matvec(b),
        rtol=tol / np.sqrt(k),
        atol=0.0,
        restart=restart,
        maxiter=maxiter,
        M=pre,
        callback=callback,
        callback_type="pr_norm",
    )
    mu = x.reshape(k, n).T * scale
    norms = np.linalg.norm(rhs, axis=0)
    misfit = np.linalg.norm(nf.matvec(mu) - rhs, axis=0)
    residual = float(np.max(misfit / np.maximum(norms, 1e-300)))
    if status != 0:
        raise RuntimeError(
            f"GMRES did not converge to rtol {tol:g} in {count[0]} iterations "
            f"(relative residual {residual:.3g}); try method='direct'"
        )
    return np.ascontiguousarray(mu), count[0], residual


def _iterative(mesh, wake, te_upper, te_lower, sigma, far_factor, tol, restart, maxiter):
    # sigma (N,) or (N, k): k right-hand sides share the operator and the preconditioner
    if far_factor <= 0.0:
        raise ValueError(
            "the iterative solver needs far_factor > 0 (far_factor = 0 asks for the exact "
            "quad influence of every pair: a dense operator); use method='direct'"
        )
    t0 = time.perf_counter()
    nf = NearField(mesh, wake, te_upper, te_lower, sigma, far_factor)
    rhs = nf.rhs().reshape(mesh.n_panels, -1)
    nbytes = nf.nbytes
    precond, n_blocks = nf.block_jacobi()
    t_assemble = time.perf_counter() - t0
    t1 = time.perf_counter()
    mu, iterations, residual = _gmres(nf, precond, rhs, tol, restart, maxiter)
    t_solve = time.perf_counter() - t1
    info = {
        "method": "iterative",
        "iterations": int(iterations),
        "residual": residual,
        "assemble_s": t_assemble,
        "solve_s": t_solve,
        "matrix_bytes": int(nbytes),
        "near_nnz": int(nf.dc.nnz),
        "blocks": n_blocks,
    }
    return mu.reshape(sigma.shape), info


def solve_doublets_many(
    mesh,
    wake,
    te_upper,
    te_lower,
    sigmas,
    *,
    far_factor: float,
    method: Literal["auto", "direct", "iterative"] = "auto",
    tol: float = 1e-10,
    max_dense: int = MAX_DENSE,
    restart: int = 60,
    maxiter: int = 20,
) -> tuple[np.ndarray, dict]:
    """Doublet strengths for several source distributions at once (the columns of
    ``sigmas``, (N, k) m/s): :func:`solve_doublets` with k right-hand sides.

    The direct method assembles and LU-factorises once and back-substitutes every column;
    the iterative one builds the near field (every column's right-hand side in the same
    pass over the near pairs) and the block-Jacobi preconditioner once, and runs one GMRES
    on the k systems together (:func:`_gmres`).  Returns ``mu`` (N, k) m²/s and
    :func:`solve_doublets`'s ``info`` (``iterations``: of that one GMRES, ``residual``:
    the largest column's), with ``rhs`` = k.
    """
    sigmas = np.ascontiguousarray(sigmas, dtype=np.float64)
    if sigmas.ndim != 2 or sigmas.shape[0] != mesh.n_panels or sigmas.shape[1] < 1:
        raise ValueError(f"sigmas must have shape ({mesh.n_panels}, k >= 1); got {sigmas.shape}")
    mu, info = solve_doublets(
        mesh,
        wake,
        te_upper,
        te_lower,
        sigmas,
        far_factor=far_factor,
        method=method,
        tol=tol,
        max_dense=max_dense,
        restart=restart,
        maxiter=maxiter,
    )
    info["rhs"] = int(sigmas.shape[1])
    return mu, info


def solve_doublets(
    mesh,
    wake,
    te_upper,
    te_lower,
    sigma,
    *,
    far_factor: float,
    method: Literal["auto", "direct", "iterative"] = "auto",
    tol: float = 1e-10,
    max_dense: int = MAX_DENSE,
    restart: int = 60,
    maxiter: int = 20,
) -> tuple[np.ndarray, dict]:
    """Doublet strengths of the body panels from the Dirichlet condition with Kutta wakes.

    Parameters
    ----------
    mesh : PanelMesh
        Body panels (N); their centroids are the collocation points.
    wake : PanelSet
        Wake panels (S >= 0), of any number of lifting surfaces concatenated.
    te_upper, te_lower : (S,) int64
        Body panels whose doublet difference ``mu[upper] - mu[lower]`` each wake panel
        carries (Kutta condition).
    sigma : (N,) float64
        Source strengths, m/s (``-n . Q_inf`` on a wall; faces with transpiration differ);
        (N, k) solves k right-hand sides (:func:`solve_doublets_many`).
    far_factor : float
        Point-panel switch of the influence, panel sizes (FlowSpec.far_factor).
    method : {"auto", "direct", "iterative"}
        ``auto``: direct up to ``max_dense`` panels (and always when ``far_factor`` is 0),
        iterative beyond.
    tol : float
        GMRES relative residual (iterative only).
    max_dense : int
        The ``auto`` switch, panels.
    restart, maxiter : int
        GMRES restart length and number of restart cycles.

    Returns
    -------
    mu : (N,) float64
        Doublet strengths, m²/s ((N, k) for k right-hand sides).
    info : dict
        ``method``, ``iterations`` (GMRES inner iterations; 0 for direct), ``residual``
        (final relative residual; NaN for direct), ``assemble_s``, ``solve_s``,
        ``matrix_bytes`` (the matrices held at the peak), ``peak_bytes`` (numpy's traced
        peak when tracemalloc is on, else ``matrix_bytes``).
    """
    n = mesh.n_panels
    sigma = np.ascontiguousarray(sigma, dtype=np.float64)
    if sigma.shape[:1] != (n,) or sigma.ndim > 2:
        raise ValueError(f"sigma must have one value per panel ({n},); got {sigma.shape}")
    te_upper = np.asarray(te_upper, dtype=np.int64)
    te_lower = np.asarray(te_lower, dtype=np.int64)
    if te_upper.shape != (wake.n,) or te_lower.shape != (wake.n,):
        raise ValueError(
            f"te_upper and te_lower need one body panel per wake panel ({wake.n}); "
            f"got {te_upper.shape} and {te_lower.shape}"
        )
    if method not in ("auto", "direct", "iterative"):
        raise ValueError(f"method must be 'auto', 'direct' or 'iterative'; got {method!r}")
    if method == "auto":
        method = "direct" if n <= max_dense or far_factor <= 0.0 else "iterative"
    tracing = tracemalloc.is_tracing()
    if tracing:
        tracemalloc.reset_peak()
    if method == "direct":
        mu, info = _direct(mesh, wake, te_upper, te_lower, sigma, far_factor)
    else:
        mu, info = _iterative(
            mesh, wake, te_upper, te_lower, sigma, far_factor, tol, restart, maxiter
        )
    info["peak_bytes"] = (
        int(tracemalloc.get_traced_memory()[1]) if tracing else info["matrix_bytes"]
    )
    info["n_panels"] = n
    return mu, info

"""Closed reference bodies for validating the panel method against exact potential flow."""

from __future__ import annotations

import numpy as np

from icecore.geometry.mesh import PanelMesh

__all__ = ["sphere", "spheroid"]


def spheroid(
    a: float = 2.0,
    b: float = 1.0,
    n_theta: int = 24,
    n_phi: int = 48,
    spacing: str = "cosine",
    *,
    name: str = "spheroid",
) -> PanelMesh:
    """Prolate (a > b) or oblate spheroid with its axis of revolution along x.

    Parameters
    ----------
    a : float
        Semi-axis along x, m.
    b : float
        Equatorial semi-axis (y and z), m.
    n_theta, n_phi : int
        Panels from nose to tail and around the axis.
    spacing : {"cosine", "uniform"}
        Distribution of the meridian nodes in the axial coordinate ("cosine" is uniform in
        the polar angle, which clusters nodes at the poles in x).
    name : str
        The body's name and component tag.

    Returns
    -------
    PanelMesh
        ``n_theta * n_phi`` quadrilateral panels, normals outward, closed.

    Raises
    ------
    ValueError
        A semi-axis <= 0, fewer than 3 panels either way, or an unknown spacing.
    """
    if a <= 0 or b <= 0:
        raise ValueError(f"spheroid semi-axes must be > 0; got a={a}, b={b}")
    if n_theta < 3 or n_phi < 3:
        raise ValueError(f"spheroid needs n_theta >= 3 and n_phi >= 3; got {n_theta}, {n_phi}")
    if spacing == "cosine":
        theta = np.linspace(0.0, np.pi, n_theta + 1)
    elif spacing == "uniform":
        theta = np.arccos(np.linspace(1.0, -1.0, n_theta + 1))
    else:
        raise ValueError(f"spacing must be 'cosine' or 'uniform'; got {spacing!r}")
    phi = np.linspace(0.0, 2.0 * np.pi, n_phi + 1)[:-1]
    T, P = np.meshgrid(theta, phi, indexing="ij")
    verts = np.stack(
        [a * np.cos(T), b * np.sin(T) * np.cos(P), b * np.sin(T) * np.sin(P)], axis=-1
    ).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_theta), np.arange(n_phi), indexing="ij")
    jp = (j + 1) % n_phi

    def node(ii, jj):
        return ii * n_phi + jj

    # theta then phi: e_theta x e_phi is the outward normal
    quads = np.stack([node(i, j), node(i + 1, j), node(i + 1, jp), node(i, jp)], axis=-1).reshape(
        -1, 4
    )
    return PanelMesh.from_quads(verts, quads, info={"body": name, "a": a, "b": b})


def sphere(radius: float = 1.0, n_theta: int = 24, n_phi: int = 48) -> PanelMesh:
    """Sphere centred at the origin, poles on the x axis (so theta is the angle from the
    free stream of a flow along x).

    Parameters
    ----------
    radius : float, default 1.0
        Radius, m.
    n_theta, n_phi : int
        Panels from pole to pole (cosine spacing in x) and around the axis.

    Returns
    -------
    PanelMesh
        A closed body, ``info["radius"]`` set; ``ic.solve_flow`` solves it as a
        non-lifting body.

    Examples
    --------
    >>> import icecore as ic
    >>> mesh = ic.bodies.sphere(0.5, n_theta=12, n_phi=24)
    >>> mesh.n_panels
    288
    """
    m = spheroid(radius, radius, n_theta, n_phi, name="sphere")
    m.info.update(radius=radius)
    return m

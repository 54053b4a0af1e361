"""The strike surface's panels: their bounding boxes, the panel nearest a point, and the
panels inside an engine's inlet (where a strike is an ingestion).

Helpers of :mod:`icecore.particle.trajectory` (which re-exports them) for the event
records of struck and ingested pieces; units m.
"""

from __future__ import annotations

import numpy as np

from icecore.particle.kernels.events import PANEL_GROUP, nearest_panel

__all__ = ["panel_boxes", "nearest_panels", "inlet_faces", "intake_panels"]


def panel_boxes(body: np.ndarray) -> np.ndarray:
    """(Nb + G + S, 6) float64: each panel's axis-aligned bounding box ``(xmin, ymin,
    zmin, xmax, ymax, zmax)`` m of ``body`` (Nb, 4, 3) m, then the box of each group of
    :data:`~icecore.particle.kernels.events.PANEL_GROUP` consecutive panels, then the box
    of each group of as many consecutive groups, all grown by a rounding margin (1e-9 of
    the body's size), so that a triangle distance computed in floating point is never
    below its box's (:func:`~icecore.particle.kernels.events.nearest_panel` skips by
    them)."""
    body = np.asarray(body, dtype=np.float64)
    if body.shape[0] == 0:
        return np.zeros((0, 6))
    pad = 1e-9 * max(float(np.ptp(body.reshape(-1, 3), axis=0).max()), 1.0)
    lo, hi = body.min(axis=1) - pad, body.max(axis=1) + pad
    boxes = [np.concatenate([lo, hi], axis=1)]
    for _ in range(2):
        starts = np.arange(0, len(lo), PANEL_GROUP)
        lo, hi = np.minimum.reduceat(lo, starts, axis=0), np.maximum.reduceat(hi, starts, axis=0)
        boxes.append(np.concatenate([lo, hi], axis=1))
    return np.ascontiguousarray(np.vstack(boxes))


def nearest_panels(points, body: np.ndarray, pbox: np.ndarray) -> np.ndarray:
    """The panel of ``body`` (Nb, 4, 3) m nearest each point (n, 3) m, by the strike test's
    own distance (:func:`~icecore.particle.kernels.events.nearest_panel`; ties go to the
    lower index); ``pbox`` (Nb + G + S, 6) m: the panels' and their groups' bounding boxes
    (:func:`panel_boxes`).
    Returns (n,) int64 (-1 for no panels)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    body = np.ascontiguousarray(body, dtype=np.float64)
    pbox = np.ascontiguousarray(pbox, dtype=np.float64)
    return np.array([nearest_panel(p[0], p[1], p[2], body, pbox)[1] for p in pts], dtype=np.int64)


def inlet_faces(mesh) -> np.ndarray:
    """(N,) bool: the panels of the engines' inlet (fan) faces: ``info["face"] == 1`` (kept
    by the union even at mfr = 0), or ``info["vn_per_speed"] < 0`` on a mesh without face
    tags; none on a mesh with neither."""
    tags = mesh.info.get("face")
    if tags is not None:
        return np.asarray(tags) == 1
    vn = mesh.info.get("vn_per_speed")
    if vn is not None:
        return np.asarray(vn) < 0.0
    return np.zeros(mesh.n_panels, dtype=bool)


def intake_panels(mesh) -> np.ndarray:
    """(N,) bool: the panels inside an engine's inlet -- its fan face and the inner lip from
    the highlight back to it -- where a strike is an ingestion.

    Found from the mesh alone, per component with inlet-face panels (``info["face"] == 1``,
    or ``info["vn_per_speed"] < 0`` on a mesh without face tags): that face's
    area-weighted centre and its inward normal give
    the engine axis; the inner lip is the component's panels ahead of the face whose
    outward normal points towards the axis (the outer cowl's point away from it)."""
    face = inlet_faces(mesh)
    out = face.copy()
    for c in np.unique(mesh.component[face]):
        own = mesh.component == c
        f = face & own
        a = mesh.areas[f]
        centre = (mesh.centroids[f] * a[:, None]).sum(axis=0) / a.sum()
        d = -(mesh.normals[f] * a[:, None]).sum(axis=0)
        d /= np.linalg.norm(d)  # along the axis, into the engine
        rel = mesh.centroids - centre
        axial = rel @ d
        radial = rel - axial[:, None] * d
        r = np.linalg.norm(radial, axis=1)
        towards_axis = np.einsum("ij,ij->i", mesh.normals, radial) < 0.0
        out |= own & ~face & (axial < 0.0) & (r > 0.0) & towards_axis
    return out

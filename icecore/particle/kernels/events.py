"""Jitted event tests of a piece's step: plane crossing and strike on the body.

Both are located on the step's cubic Hermite interpolant of the state (:func:`hermite_state`,
from the states and derivatives at both ends of the step).  The outcome codes of a
finished piece are here too.  State layout: :mod:`icecore.particle.kernels.aero`.

Body ``body`` (Nb, 4, 3) m : the closed wing surface used by the strike test (no wake),
``pbox`` (Nb + G + S, 6) m : each panel's bounding box ``(xmin, ymin, zmin, xmax, ymax,
zmax)``, then each group of :data:`PANEL_GROUP` consecutive panels', then each group of
:data:`PANEL_GROUP` consecutive groups', grown by a rounding margin
(``trajectory.panel_boxes``), and
``box`` (6,) m : its axis-aligned bounding box ``(xmin, ymin, zmin, xmax, ymax, zmax)``
already grown by the contact distance (an empty box, min > max, disables strikes).
"""

from __future__ import annotations

import math

import numpy as np

from icecore._jit import jit
from icecore.flow.kernels.influence import FOUR_PI, quad_solid_angle
from icecore.particle.kernels.aero import N_STATE, _normalise_quaternion

# Outcome codes (int8).  0 is never returned for a finished piece.
OUTCOME_NONE = 0
OUTCOME_CROSSED = 1
OUTCOME_STRUCK = 2
OUTCOME_TIMEOUT = 3
OUTCOME_DIVERGED = 4

# Bisection steps that locate a strike inside its sub-interval (2^-20 of it).
_STRIKE_BISECT = 20
# Smallest advance (fraction of a step) of the strike search: a path that dips into the
# contact shell and out again within 1/256 of one step's travel can be missed.
_STRIKE_MIN_ADVANCE = 1.0 / 256.0
_STRIKE_MAX_SAMPLES = 400


# --------------------------------------------------------------------------- interpolation
@jit(refcount=False)
def _hermite_basis(s):
    s2 = s * s
    s3 = s2 * s
    return 2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2


@jit(refcount=False)
def hermite_state(y0, f0, y1, f1, s, dt, out):
    """Cubic Hermite interpolation of the state inside a step at fraction ``s`` in [0, 1].

    Each component uses its own value and derivative at both ends, so the position is
    interpolated from position and velocity and the velocity from velocity and
    acceleration (fourth-order local error, like the RK4 step itself); the quaternion is
    renormalised.  ``y0, f0, y1, f1`` (13,), ``dt`` s, ``out`` (>= 13,).
    """
    h00, h10, h01, h11 = _hermite_basis(s)
    for j in range(N_STATE):
        out[j] = h00 * y0[j] + h10 * dt * f0[j] + h01 * y1[j] + h11 * dt * f1[j]
    _normalise_quaternion(out)


@jit(refcount=False)
def _hermite_component(y0, f0, y1, f1, s, dt, j):
    h00, h10, h01, h11 = _hermite_basis(s)
    return h00 * y0[j] + h10 * dt * f0[j] + h01 * y1[j] + h11 * dt * f1[j]


@jit(refcount=False)
def plane_crossing_fraction(y0, f0, y1, f1, dt, plane_x):
    """Fraction s in [0, 1] of the step at which the Hermite path crosses x = plane_x,
    given ``y0[0] < plane_x <= y1[0]`` (safeguarded Newton on the bracketing cubic)."""
    lo = 0.0
    hi = 1.0
    flo = y0[0] - plane_x
    fhi = y1[0] - plane_x
    if fhi == 0.0:
        return 1.0
    s = flo / (flo - fhi)
    for _ in range(60):
        h00, h10, h01, h11 = _hermite_basis(s)
        fs = h00 * y0[0] + h10 * dt * f0[0] + h01 * y1[0] + h11 * dt * f1[0] - plane_x
        if fs == 0.0:
            return s
        if fs < 0.0:
            lo = s
        else:
            hi = s
        d00 = 6.0 * s * s - 6.0 * s
        d10 = 3.0 * s * s - 4.0 * s + 1.0
        d11 = 3.0 * s * s - 2.0 * s
        dfs = d00 * (y0[0] - y1[0]) + d10 * dt * f0[0] + d11 * dt * f1[0]
        sn = s - fs / dfs if dfs != 0.0 else 0.5 * (lo + hi)
        if not (lo < sn < hi):
            sn = 0.5 * (lo + hi)
        if abs(sn - s) <= 1e-15:
            return sn
        s = sn
    return s


# --------------------------------------------------------------------------- strike test
@jit(refcount=False)
def _segment_distance2(px, py, pz, ax, ay, az, bx, by, bz):
    ex = bx - ax
    ey = by - ay
    ez = bz - az
    wx = px - ax
    wy = py - ay
    wz = pz - az
    ee = ex * ex + ey * ey + ez * ez
    t = 0.0
    if ee > 0.0:
        t = min(1.0, max(0.0, (wx * ex + wy * ey + wz * ez) / ee))
    dx = wx - t * ex
    dy = wy - t * ey
    dz = wz - t * ez
    return dx * dx + dy * dy + dz * dz


@jit(refcount=False)
def _edge_side(px, py, pz, ax, ay, az, bx, by, bz, nx, ny, nz):
    """n·((b - a) x (P - a)): >= 0 where P projects on the inner side of the edge a -> b of
    a counter-clockwise face of normal n."""
    ex = bx - ax
    ey = by - ay
    ez = bz - az
    wx = px - ax
    wy = py - ay
    wz = pz - az
    return (ey * wz - ez * wy) * nx + (ez * wx - ex * wz) * ny + (ex * wy - ey * wx) * nz


@jit(refcount=False)
def _triangle_projection(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """P against the triangle (a, b, c): (nn, h, s1, s2, s3, scale) with n = (b - a) x (c - a),
    nn = |n|², h = (P - a)·n, s1..s3 the edge tests (:func:`_edge_side`) of the edges a->b,
    b->c, c->a (all >= 0 where P projects into the triangle), scale = |b - a|² + |c - a|²."""
    e1x = bx - ax
    e1y = by - ay
    e1z = bz - az
    e2x = cx - ax
    e2y = cy - ay
    e2z = cz - az
    nx = e1y * e2z - e1z * e2y
    ny = e1z * e2x - e1x * e2z
    nz = e1x * e2y - e1y * e2x
    nn = nx * nx + ny * ny + nz * nz
    scale = e1x * e1x + e1y * e1y + e1z * e1z + e2x * e2x + e2y * e2y + e2z * e2z
    h = (px - ax) * nx + (py - ay) * ny + (pz - az) * nz
    s1 = _edge_side(px, py, pz, ax, ay, az, bx, by, bz, nx, ny, nz)
    s2 = _edge_side(px, py, pz, bx, by, bz, cx, cy, cz, nx, ny, nz)
    s3 = _edge_side(px, py, pz, cx, cy, cz, ax, ay, az, nx, ny, nz)
    return nn, h, s1, s2, s3, scale


@jit(refcount=False)
def triangle_distance2(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """Squared distance (m²) from P to the triangle (a, b, c); a degenerate triangle (a
    repeated corner of a quad) is treated as its edges."""
    nn, h, s1, s2, s3, scale = _triangle_projection(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz)
    if nn > 1e-24 * scale * scale and s1 >= 0.0 and s2 >= 0.0 and s3 >= 0.0:
        return h * h / nn
    d = _segment_distance2(px, py, pz, ax, ay, az, bx, by, bz)
    d = min(d, _segment_distance2(px, py, pz, bx, by, bz, cx, cy, cz))
    return min(d, _segment_distance2(px, py, pz, cx, cy, cz, ax, ay, az))


@jit(refcount=False)
def _quad_distance2(px, py, pz, c):
    """Squared distance (m²) from P to the quad ``c`` (4, 3) m as its triangles (c0, c1, c2),
    (c0, c2, c3)."""
    d1 = triangle_distance2(
        px,
        py,
        pz,
        c[0, 0],
        c[0, 1],
        c[0, 2],
        c[1, 0],
        c[1, 1],
        c[1, 2],
        c[2, 0],
        c[2, 1],
        c[2, 2],
    )
    d2 = triangle_distance2(
        px,
        py,
        pz,
        c[0, 0],
        c[0, 1],
        c[0, 2],
        c[2, 0],
        c[2, 1],
        c[2, 2],
        c[3, 0],
        c[3, 1],
        c[3, 2],
    )
    return min(d1, d2)


@jit(refcount=False)
def _box_distance2(px, py, pz, pbox, j):
    """Squared distance (m²) from P to panel j's bounding box: no point of the panel is
    nearer."""
    dx = max(pbox[j, 0] - px, 0.0, px - pbox[j, 3])
    dy = max(pbox[j, 1] - py, 0.0, py - pbox[j, 4])
    dz = max(pbox[j, 2] - pz, 0.0, pz - pbox[j, 5])
    return dx * dx + dy * dy + dz * dz


#: panels per group box in ``pbox`` (consecutive indices, neighbours on a structured mesh),
#: and groups per box of the level above
PANEL_GROUP = 16


@jit(refcount=False)
def n_groups(n):
    """The group boxes in ``pbox`` above ``n`` panels' boxes."""
    return (n + PANEL_GROUP - 1) // PANEL_GROUP


@jit(refcount=False)
def _nearest_box(px, py, pz, pbox, start, lo, hi):
    """The index in lo .. hi-1 of the box ``pbox[start + k]`` nearest P (the first of
    equals)."""
    near2 = np.inf
    best = lo
    for k in range(lo, hi):
        b2 = _box_distance2(px, py, pz, pbox, start + k)
        if b2 < near2:
            near2 = b2
            best = k
    return best


@jit(refcount=False)
def nearest_panel(px, py, pz, body, pbox):
    """The panel of ``body`` (Nb, 4, 3) m nearest P: (squared distance m², index), each
    quad split into the triangles (c0, c1, c2), (c0, c2, c3) as the doublet kernel splits
    it; ties go to the lower index; (inf, -1) for no panels.

    ``pbox`` (Nb + G + S, 6) m: the panels' bounding boxes, then those of each group of
    :data:`PANEL_GROUP` consecutive panels, then those of each :data:`PANEL_GROUP`
    consecutive groups (``trajectory.panel_boxes``).  A box farther than the best panel so
    far is skipped with all it holds, and the scan starts from the nearest panel box of
    the nearest group of the nearest of the top boxes, so that about two panels a call
    take the triangle test.  (Spheres scanned in index order left most of the default
    wing's long spanwise panels to it: 35 us a call next to the wing; one level of group
    boxes left an aircraft's 585 of them to scan twice a call.)"""
    n = body.shape[0]
    if n == 0:
        return np.inf, -1
    ng = n_groups(n)
    top = n + ng
    s0 = _nearest_box(px, py, pz, pbox, top, 0, pbox.shape[0] - top)
    g0 = _nearest_box(px, py, pz, pbox, n, s0 * PANEL_GROUP, min(ng, (s0 + 1) * PANEL_GROUP))
    first = _nearest_box(px, py, pz, pbox, 0, g0 * PANEL_GROUP, min(n, (g0 + 1) * PANEL_GROUP))
    best = _quad_distance2(px, py, pz, body[first])
    nearest = first
    for t in range(pbox.shape[0] - top):
        # strictly beyond: a panel that may tie is tested, for the lower index
        if _box_distance2(px, py, pz, pbox, top + t) > best:
            continue
        for g in range(t * PANEL_GROUP, min(ng, (t + 1) * PANEL_GROUP)):
            if _box_distance2(px, py, pz, pbox, n + g) > best:
                continue
            for j in range(g * PANEL_GROUP, min(n, (g + 1) * PANEL_GROUP)):
                if j == first or _box_distance2(px, py, pz, pbox, j) > best:
                    continue
                d = _quad_distance2(px, py, pz, body[j])
                if d < best or (d == best and j < nearest):
                    best = d
                    nearest = j
    return best, nearest


@jit(refcount=False)
def surface_distance(px, py, pz, body, pbox):
    """Distance (m) from P to the panel surface ``body`` (Nb, 4, 3) m (inf for no panels);
    see :func:`nearest_panel`."""
    return math.sqrt(nearest_panel(px, py, pz, body, pbox)[0])


@jit(refcount=False)
def inside_body(px, py, pz, body):
    """True when P lies inside the closed outward surface ``body`` (Nb, 4, 3) m: the sum of
    unit doublet potentials, -sum(Omega) / 4 pi, is +1 inside and 0 outside."""
    acc = 0.0
    for j in range(body.shape[0]):
        acc += quad_solid_angle(px, py, pz, body[j])
    return -acc / FOUR_PI > 0.5


@jit(refcount=False)
def _in_box(px, py, pz, box):
    return box[0] <= px <= box[3] and box[1] <= py <= box[4] and box[2] <= pz <= box[5]


@jit(refcount=False)
def _triangle_side(px, py, pz, c, i0, i1, i2, d2):
    """-1 (inside) or +1 (outside) when the point of the triangle (c[i0], c[i1], c[i2]) of
    the quad ``c`` (4, 3) nearest P lies inside the triangle, at squared distance ``d2``
    (the surface's nearest distance), and P is off its plane; 0 otherwise.

    The nearest surface point then lies inside this face, the segment from it to P meets
    no other part of the surface (that part would be nearer), and the side of the face's
    plane is the side of the closed surface (outward normal: corners counter-clockwise)."""
    nn, h, s1, s2, s3, _ = _triangle_projection(
        px,
        py,
        pz,
        c[i0, 0],
        c[i0, 1],
        c[i0, 2],
        c[i1, 0],
        c[i1, 1],
        c[i1, 2],
        c[i2, 0],
        c[i2, 1],
        c[i2, 2],
    )
    # the same arithmetic as triangle_distance2, so h² / nn is d2 to the bit when this
    # face holds the nearest point; strictly inside its edges by a margin far above round-off
    if not nn > 0.0 or h == 0.0 or h * h / nn != d2:
        return 0
    margin = 1e-9 * nn
    if s1 > margin and s2 > margin and s3 > margin:
        return -1 if h < 0.0 else 1
    return 0


@jit(refcount=False)
def _inside_near(px, py, pz, body, j, d2):
    """Whether P lies inside the closed surface ``body``, given its nearest panel j at
    squared distance d2 (:func:`nearest_panel`): the side of that face where the nearest
    point lies inside one of its triangles (:func:`_triangle_side`), the solid-angle sum
    over every panel (:func:`inside_body`) only where it lies on an edge or a corner."""
    side = _triangle_side(px, py, pz, body[j], 0, 1, 2, d2)
    if side == 0:
        side = _triangle_side(px, py, pz, body[j], 0, 2, 3, d2)
    if side != 0:
        return side < 0
    return inside_body(px, py, pz, body)


@jit(refcount=False)
def _hit(px, py, pz, body, pbox, contact, depth_limit):
    """Within ``contact`` of the surface, or inside it.  The inside test is run only where
    the point is within ``depth_limit`` of the surface: a point reached from outside in one
    step cannot be deeper than that step's travel.  It is the side of the nearest face
    where the nearest surface point lies inside one (:func:`_triangle_side`), and the
    solid-angle sum over every panel (:func:`inside_body`, 896 on the default wing) only
    where it lies on an edge or a corner: the same answer, for a fraction of the cost."""
    d2, j = nearest_panel(px, py, pz, body, pbox)
    d = math.sqrt(d2)
    if d <= contact:
        return True
    if d <= depth_limit:
        return _inside_near(px, py, pz, body, j, d2)
    return False


@jit(refcount=False)
def strike_fraction(y0, f0, y1, f1, dt, body, pbox, contact, path_speed, tmp):
    """First fraction s in [0, 1] of the step at which the Hermite path comes within
    ``contact`` (m) of ``body`` or enters it; -1 if it stays clear.

    Conservative advancement: from a point at distance d the path cannot reach the contact
    shell before it has moved d - contact, and it moves at most ``path_speed`` (m per unit
    s; a bound on |dp/ds|) so the next sample is (d - contact) / path_speed further on
    (at least ``_STRIKE_MIN_ADVANCE``).  Far from the body one distance evaluation clears
    the whole step.  The hit is then located by bisection; the point returned is the one
    just within the shell (outside the body unless ``contact`` is 0).
    ``y0, f0, y1, f1`` (13,): the step's ends and their derivatives; ``tmp`` (>= 13,) scratch.
    """
    d = surface_distance(y0[0], y0[1], y0[2], body, pbox)
    if d <= contact:
        return 0.0
    if not path_speed > 0.0:
        return -1.0
    s_lo = 0.0
    for _ in range(_STRIKE_MAX_SAMPLES):
        ds = (d - contact) / path_speed
        guaranteed = ds >= _STRIKE_MIN_ADVANCE
        if not guaranteed:
            ds = _STRIKE_MIN_ADVANCE
        if s_lo + ds >= 1.0:
            if guaranteed:
                return -1.0
            s = 1.0
        else:
            s = s_lo + ds
        hermite_state(y0, f0, y1, f1, s, dt, tmp)
        d2, j = nearest_panel(tmp[0], tmp[1], tmp[2], body, pbox)
        d = math.sqrt(d2)
        hit = d <= contact
        if not hit and not guaranteed and d <= (s - s_lo) * path_speed + contact:
            # a floored advance may have jumped through the shell: check for inside
            hit = _inside_near(tmp[0], tmp[1], tmp[2], body, j, d2)
        if hit:
            s_hi = s
            for _ in range(_STRIKE_BISECT):
                sm = 0.5 * (s_lo + s_hi)
                hermite_state(y0, f0, y1, f1, sm, dt, tmp)
                if _hit(
                    tmp[0],
                    tmp[1],
                    tmp[2],
                    body,
                    pbox,
                    contact,
                    (s_hi - s_lo) * path_speed + contact,
                ):
                    s_hi = sm
                else:
                    s_lo = sm
            return s_hi
        if s >= 1.0:
            return -1.0
        s_lo = s
    return -1.0

"""Re-panelling a section on shared x stations (:func:`resample`), on the contour spline
(cubic x(s), z(s) through all nodes) that :mod:`.section` defines beside the thickness it
also serves."""

from __future__ import annotations

from .section import Airfoil, AirfoilError, Spacing, _assemble, _ContourSpline, stations


def resample(airfoil: Airfoil, n_per_side: int, spacing: Spacing = "cosine") -> Airfoil:
    """Re-panel a section with both surfaces on the same x stations.

    Parameters
    ----------
    airfoil : Airfoil
        Any closed Selig contour whose surfaces are each monotonic in x.
    n_per_side : int
        Panels per surface; the result has ``2 * n_per_side + 1`` nodes.
    spacing : {"cosine", "uniform"}
        Station distribution, see :func:`stations`.

    Returns
    -------
    Airfoil
        Same name; LE node (shared) at index ``n_per_side``, TE closed at (1, 0); upper node
        ``n - i`` and lower node ``n + i`` have x exactly equal to station i.

    Notes
    -----
    The contour is interpolated by not-a-knot cubic splines x(s), z(s) in cumulative chord
    length s through all nodes; the LE is the minimum of x(s) (between nodes if need be)
    and each station is solved for on each surface by bisection.  The result is translated
    and scaled (not rotated) so that this LE is at x = 0 and the TE at (1, 0); for a section
    from this module the change is at round-off level.
    """
    xs = stations(n_per_side, spacing)
    spl = _ContourSpline(airfoil.x, airfoil.z, airfoil.name)
    span = spl.x_te - spl.x_le
    if span <= 0.0:
        raise AirfoilError(f"{airfoil.name}: TE is not aft of the LE")
    target = spl.x_le + xs * span
    zu = (spl.z_upper(target) - spl.z_te) / span
    zl = (spl.z_lower(target) - spl.z_te) / span
    zu[0] = zl[0] = (spl.z_le - spl.z_te) / span
    zu[-1] = zl[-1] = 0.0
    x, z = _assemble(xs, zu, zl)
    return Airfoil(airfoil.name, x, z)

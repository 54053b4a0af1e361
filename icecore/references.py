"""Independent reference results the panel method is checked against (used by the tests
and by ``icecore validate``).  Each is a published closed form or classical method, not
a result of this code."""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "thick_airfoil_lift_slope",
    "lifting_line_cl",
    "helmbold_lift_slope",
    "naca0012_speed_ratio_sq",
    "KATZ_PLOTKIN_PROGRAM14_CL",
    "VLM_CL_ALPHA5",
    "thickness_lift_factor",
    "vlm_thick_wing_cl",
]

#: Katz & Plotkin (2001), program 14 (3D constant-strength source/doublet, Dirichlet),
#: printed case: rectangular AR 10 wing with symmetry, alpha = 5 deg, 18 x 3 semispan panels.
KATZ_PLOTKIN_PROGRAM14_CL = 0.4486

#: Vortex-lattice CL at alpha = 5 deg of flat (zero-thickness) untapered wings, chord 1,
#: keyed by (aspect ratio, leading-edge sweep in degrees): AeroSandbox 4.2.10
#: ``VortexLatticeMethod``, 30 chordwise x 60 semispan cosine-spaced rings (the 20 x 40
#: lattice differs by 0.3 %).  Made by tests/validation/references/make_vlm_refs.py, which
#: commits the same numbers as vlm_cl.json (a test checks they agree).
VLM_CL_ALPHA5 = {
    (5.0, 0.0): 0.34612,
    (10.0, 0.0): 0.42322,
    (5.0, 15.0): 0.33995,
    (5.0, 30.0): 0.31922,
    (5.0, 45.0): 0.27916,
}

#: Abbott & von Doenhoff (1959), Appendix I, NACA 0012 at zero lift: x/c and (v/V)^2.
NACA0012_VV2 = np.array(
    [
        [0.0, 0.0],
        [0.005, 0.640],
        [0.0125, 1.010],
        [0.025, 1.241],
        [0.05, 1.378],
        [0.075, 1.402],
        [0.10, 1.411],
        [0.15, 1.411],
        [0.20, 1.399],
        [0.25, 1.378],
        [0.30, 1.350],
        [0.40, 1.288],
        [0.50, 1.228],
        [0.60, 1.166],
        [0.70, 1.109],
        [0.80, 1.044],
        [0.90, 0.956],
        [0.95, 0.906],
        [1.0, 0.0],
    ]
)


def naca0012_speed_ratio_sq(x_over_c):
    """(v/V)^2 on NACA 0012 at zero lift, interpolated in Abbott & von Doenhoff's table."""
    return np.interp(x_over_c, NACA0012_VV2[:, 0], NACA0012_VV2[:, 1])


def thick_airfoil_lift_slope(thickness_ratio: float) -> float:
    """2D inviscid lift slope per radian, 2 pi (1 + 0.77 t/c) (Abbott & von Doenhoff 4.3,
    the thickness correction of thin-airfoil theory)."""
    return 2.0 * math.pi * (1.0 + 0.77 * thickness_ratio)


def lifting_line_cl(
    aspect_ratio: float, alpha_deg: float, a0: float = 2 * math.pi, n_terms: int = 40
) -> float:
    """CL of a rectangular untwisted wing by Prandtl's lifting line, solved with Glauert's
    Fourier series (odd terms, collocation at n_terms stations of the half span)."""
    alpha = math.radians(alpha_deg)
    theta = (np.arange(1, n_terms + 1) - 0.5) * math.pi / (2 * n_terms)  # 0 < theta <= pi/2
    n = 2 * np.arange(n_terms) + 1
    mu = a0 / (4.0 * aspect_ratio)  # a0 c / (4 b) for a rectangular wing, c/b = 1/AR
    A = np.sin(np.outer(theta, n)) * (mu * n[None, :] + np.sin(theta)[:, None])
    rhs = mu * alpha * np.sin(theta)
    coef = np.linalg.solve(A, rhs)
    return float(math.pi * aspect_ratio * coef[0])


def helmbold_lift_slope(
    aspect_ratio: float, sweep_half_chord_deg: float, a0: float = 2 * math.pi, mach: float = 0.0
) -> float:
    """Lift slope per radian of a swept wing by the Helmbold-Diederich formula (DATCOM 4.1.3.2):
    2 pi A / (2 + sqrt(A^2 beta^2 / k^2 (1 + tan^2 L / beta^2) + 4)), k = a0 / (2 pi) with a0
    the incompressible section slope, beta = sqrt(1 - M^2) (M = 0: the incompressible form
    2 pi A / (2 + sqrt(A^2 / k^2 (1 + tan^2 L) + 4)))."""
    k = a0 / (2.0 * math.pi)
    t = math.tan(math.radians(sweep_half_chord_deg))
    b2 = 1.0 - mach * mach
    return (
        2
        * math.pi
        * aspect_ratio
        / (2 + math.sqrt(aspect_ratio**2 * b2 / k**2 * (1 + t * t / b2) + 4))
    )


def thickness_lift_factor(
    aspect_ratio: float, sweep_half_chord_deg: float, thickness_ratio: float
) -> float:
    """How much thickness raises a finite wing's lift slope over that of a flat plate of
    the same planform: the Helmbold-Diederich slope with the thick section's a0 over the
    same with a0 = 2 pi.

    The section is the one normal to the sweep line (simple sweep theory): its thickness
    ratio is (t/c) / cos(sweep), and a0 = 2 pi (1 + 0.77 (t/c) / cos(sweep)).  The factor
    tends to 1 + 0.77 t/c for a straight wing of infinite span and to 1 at zero aspect
    ratio (slender-wing theory, where thickness adds no lift)."""
    t_normal = thickness_ratio / math.cos(math.radians(sweep_half_chord_deg))
    a0 = thick_airfoil_lift_slope(t_normal)
    return helmbold_lift_slope(aspect_ratio, sweep_half_chord_deg, a0) / helmbold_lift_slope(
        aspect_ratio, sweep_half_chord_deg
    )


def vlm_thick_wing_cl(
    aspect_ratio: float, sweep_deg: float = 0.0, thickness_ratio: float = 0.12
) -> float:
    """Reference CL at alpha = 5 deg of an untapered wing of thickness ratio t/c:
    :data:`VLM_CL_ALPHA5` times :func:`thickness_lift_factor` (for an untapered wing every
    chord line has the same sweep)."""
    key = (float(aspect_ratio), float(sweep_deg))
    if key not in VLM_CL_ALPHA5:
        raise KeyError(
            f"no vortex-lattice reference for aspect ratio {aspect_ratio}, sweep {sweep_deg} deg; have {sorted(VLM_CL_ALPHA5)}"
        )
    return VLM_CL_ALPHA5[key] * thickness_lift_factor(aspect_ratio, sweep_deg, thickness_ratio)

"""Plate model: aerodynamic laws, centre of pressure, force direction, spec checks.

Sources of the reference values are given test by test (docs/physics.md section 3 unless said).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from icecore.particle.kernels import aero, integrator
from icecore.particle.plate import (
    THICKNESS_RATIO_LIMIT,
    centre_of_pressure,
    check_plate_for_flow,
    cn_table_arrays,
    normal_force_coefficient,
    parse_cn_table,
    plate_params,
)
from icecore.particle.trajectory import _empty_field, euler_to_quaternion, quaternion_to_euler
from icecore.specs import FlowSpec, PlateSpec, SpecError

SQUARE = PlateSpec(length=0.1, width=0.1, thickness=0.002, mass=0.01)


def test_inertia_of_a_homogeneous_plate():
    # closed form I = m (a² + b²) / 12 about the centroid (docs/physics.md section 3)
    p = plate_params(PlateSpec(), FlowSpec())[0]
    m, L, l, e = 0.0076, 0.2122, 0.1061, 0.002
    assert p[aero.P_IX] == pytest.approx(m * (l * l + e * e) / 12, rel=1e-14)
    assert p[aero.P_IY] == pytest.approx(m * (L * L + e * e) / 12, rel=1e-14)
    assert p[aero.P_IZ] == pytest.approx(m * (L * L + l * l) / 12, rel=1e-14)
    assert np.allclose(p[[aero.P_IX, aero.P_IY, aero.P_IZ]], PlateSpec().inertia, rtol=1e-14)


def test_lindenburg_square_plate_at_90_deg_is_1_18():
    # docs/physics.md section 3: 2 (1 - 0.41 (1 - exp(-17))) = 1.18 for AR = 1 (Lindenburg 2001)
    cn = normal_force_coefficient(SQUARE, 90.0, 0.0)
    assert float(cn) == pytest.approx(2.0 * (1.0 - 0.41 * (1.0 - math.exp(-17.0))), abs=1e-12)
    assert float(cn) == pytest.approx(1.18, abs=1e-6)


def test_lindenburg_formula_and_effective_aspect_ratio():
    # c = L for a wind along the length, c = l across it (eq. 2.45 with the slip corrected)
    plate = PlateSpec()  # L = 2 l
    L, l = plate.length, plate.width
    for beta, c in ((0.0, L), (90.0, l)):
        for a in (5.0, 30.0, 60.0, 89.0):
            sa = math.sin(math.radians(a))
            ar = L * l / c**2
            want = 2 * sa * (1 / (0.56 + 0.44 * sa) - 0.41 * (1 - math.exp(-17 / ar)))
            assert float(normal_force_coefficient(plate, a, beta)) == pytest.approx(want, rel=1e-12)
    assert aero.wind_chord(1.0, 0.0, L, l) == pytest.approx(L, rel=1e-15)
    assert aero.wind_chord(0.0, 1.0, L, l) == pytest.approx(l, rel=1e-15)
    assert aero.wind_chord(0.0, 0.0, L, l) == L  # no in-plane wind: the documented convention


def test_sin_law():
    # Hoerner's C_N = C_N90 sin(alpha), exactly
    plate = PlateSpec(cn_law="sin", cn90=1.3)
    a = np.linspace(0.0, 90.0, 19)
    assert np.allclose(
        normal_force_coefficient(plate, a, 20.0), 1.3 * np.sin(np.radians(a)), rtol=0, atol=1e-14
    )


def _sin_table_csv(cn90: float, alphas, betas) -> str:
    lines = ["alpha\\beta," + ",".join(f"{b:g}" for b in betas)]
    for a in alphas:
        lines.append(
            f"{a:g}," + ",".join(f"{cn90 * math.sin(math.radians(a)):.17g}" for _ in betas)
        )
    return "\n".join(lines) + "\n"


def test_table_law_reproduces_the_sin_law_it_was_tabulated_from():
    # bilinear on a 1-deg grid: error <= h²/8 max|f''| = (pi/180)² / 8 * 1.2 = 4.6e-5
    text = _sin_table_csv(1.2, np.arange(0.0, 90.1, 1.0), np.arange(-90.0, 90.1, 30.0))
    table = PlateSpec(cn_law="table", cn_table=text)
    sin = PlateSpec(cn_law="sin", cn90=1.2)
    rng = np.random.default_rng(3)
    a = rng.uniform(-90, 90, 200)
    b = rng.uniform(-89, 89, 200)
    assert np.allclose(
        normal_force_coefficient(table, a, b),
        normal_force_coefficient(sin, a, b),
        rtol=0,
        atol=5e-5,
    )
    # on the grid points it is exact
    g = np.arange(0.0, 90.1, 5.0)
    assert np.allclose(
        normal_force_coefficient(table, g, 10.0), 1.2 * np.sin(np.radians(g)), rtol=0, atol=1e-13
    )


def test_table_with_only_positive_beta_is_read_at_abs_beta():
    text = "a\\b,0,90\n0,0,0\n90,1,2\n"
    plate = PlateSpec(cn_law="table", cn_table=text)
    assert float(normal_force_coefficient(plate, 90.0, -45.0)) == pytest.approx(1.5, abs=1e-12)
    assert float(normal_force_coefficient(plate, 90.0, 45.0)) == pytest.approx(1.5, abs=1e-12)
    ta, tb, tcn = cn_table_arrays(plate)
    assert (
        np.allclose(np.degrees(ta), [0, 90])
        and np.allclose(np.degrees(tb), [0, 90])
        and tcn.shape == (2, 2)
    )


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "empty"),
        ("a,0\n", "header row"),
        ("a,0,x\n0,1,2\n", "numeric"),
        ("a,0,10\n0,1\n", "C_N values"),
        ("a,0\n0,1\n100,1\n", "alpha"),
        ("a,10,0\n0,1,1\n", "increasing"),
        ("a,0\n0,-1\n", ">= 0"),
    ],
)
def test_bad_tables_raise_spec_errors_naming_the_field(text, words):
    with pytest.raises(SpecError) as err:
        parse_cn_table(text)
    assert "PlateSpec.cn_table" in str(err.value) and words in str(err.value)


def test_centre_of_pressure_moves_from_quarter_chord_to_centroid():
    # eq. 2.44: d = (c/4)(90 - |alpha|)/90, toward the upwind edge
    plate = PlateSpec()
    L, l = plate.length, plate.width
    a = np.linspace(0.0, 90.0, 91)
    cp = centre_of_pressure(plate, a, 0.0)  # wind from -x: upwind edge at -x
    assert cp[0, 0] == pytest.approx(-L / 4, rel=1e-14) and cp[0, 1] == 0.0
    assert np.allclose(cp[:, 0], -(L / 4) * (90.0 - a) / 90.0, rtol=0, atol=1e-14)
    assert abs(cp[-1, 0]) < 1e-15 and abs(cp[-1, 1]) < 1e-15
    assert np.all(np.diff(np.abs(cp[:, 0])) < 0)
    # across the plate (beta = 90, wind from -y): c = l, offset toward -y
    side = centre_of_pressure(plate, 0.0, 90.0)
    assert side[1] == pytest.approx(-l / 4, rel=1e-12) and abs(side[0]) < 1e-15
    # tan(zeta) = tan(beta) / (L / l) for an oblique wind, with the in-plane magnitude c/4
    b = 30.0
    ob = centre_of_pressure(plate, 0.0, b)
    zeta = math.atan2(ob[1], ob[0]) + math.pi  # the offset points against the wind
    assert math.tan(zeta) == pytest.approx(math.tan(math.radians(b)) / (L / l), rel=1e-12)
    c = L * l / (L * math.sin(math.radians(b)) + l * math.cos(math.radians(b)))
    assert math.hypot(*ob) == pytest.approx(c / 4, rel=1e-12)


def test_normal_force_pushes_with_the_wind_for_any_orientation():
    # eq. 2.39: F along the normal with sign(w_r), C_N >= 0  =>  F . V_rel >= 0
    flow = FlowSpec(speed=30.0, aoa_deg=7.0, density=1.2, gravity=0.0)
    field = _empty_field(flow)
    scratch = np.zeros((0, 5))
    ta, tb, tcn = np.zeros(1), np.zeros(1), np.zeros((1, 1))
    rng = np.random.default_rng(11)
    for law in ("lindenburg", "sin"):
        p = plate_params(PlateSpec(cn_law=law), flow)[0]
        q = euler_to_quaternion(rng.uniform(-180, 180, (300, 3)))
        v = rng.normal(0.0, 20.0, (300, 3))
        w = rng.normal(0.0, 50.0, (300, 3))
        dy = np.zeros(13)
        n_pos = 0
        for i in range(300):
            y = np.concatenate([[0.0, 0.0, 0.0], v[i], q[i], w[i]])
            integrator.plate_rhs(y, dy, p, ta, tb, tcn, field, scratch, flow.density, flow.gravity)
            vrel = np.asarray(flow.freestream) - v[i]
            fv = float(dy[3:6] @ vrel)
            assert fv >= -1e-12 * np.linalg.norm(dy[3:6]) * np.linalg.norm(vrel)
            n_pos += fv > 0
        assert n_pos > 250  # and it is not trivially zero


def test_angles_and_loads_are_finite_in_degenerate_winds():
    p = plate_params(PlateSpec(), FlowSpec())[0]
    ta, tb, tcn = np.zeros(1), np.zeros(1), np.zeros((1, 1))
    for u, v, w in (
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 5.0),
        (0.0, 0.0, -5.0),
        (1e-300, 0.0, 0.0),
        (0.0, 3.0, 0.0),
    ):
        out = aero.aero_loads(u, v, w, 10.0, -3.0, 1.0, p, ta, tb, tcn, 1.2)
        assert all(math.isfinite(x) for x in out)
    assert aero.aero_loads(0.0, 0.0, 0.0, 10.0, 10.0, 0.0, p, ta, tb, tcn, 1.2) == (0.0,) * 6
    # alpha = 90: beta is 0 by convention, and the centre of pressure is at the centroid
    assert aero.relative_angles(0.0, 0.0, 2.0) == (pytest.approx(math.pi / 2), 0.0)
    assert aero.centre_of_pressure(0.0, 0.0, 2.0, 0.2, 0.1) == (0.0, 0.0)


def test_rotational_moment_laws():
    # eq. 2.48-2.50: linear law vanishes at P0, drives below, brakes above; damping opposes
    plate = PlateSpec()
    L, l, e = plate.length, plate.width, plate.thickness
    rho, V = 1.2, 20.0
    p0 = 2 * (0.516 - 1.25 * e / l) * V / l
    p = plate_params(plate, FlowSpec())[0]
    pd = plate_params(PlateSpec(moment_law="damping", k_damp=0.3), FlowSpec())[0]
    ta, tb, tcn = np.zeros(1), np.zeros(1), np.zeros((1, 1))
    wind = (V, 0.0, 0.0)  # alpha = 0: no normal force, only the rotational moment

    def mx(params, P):
        return aero.aero_loads(*wind, P, 0.0, 0.0, params, ta, tb, tcn, rho)[1]

    q = 0.5 * rho * V * V * l * l * L
    assert mx(p, p0) == pytest.approx(0.0, abs=1e-15)
    assert mx(p, 0.5 * p0) == pytest.approx(q * 0.1 * 0.5, rel=1e-12)
    assert mx(p, -0.5 * p0) == pytest.approx(-q * 0.1 * 0.5, rel=1e-12)
    assert mx(p, 2.0 * p0) == pytest.approx(-q * 0.1, rel=1e-12)
    assert mx(pd, 0.5 * p0) == pytest.approx(-q * 0.3 * 0.5, rel=1e-12)
    q0 = 0.8 * V / L
    my = aero.aero_loads(*wind, 0.0, 0.25 * q0, 0.0, p, ta, tb, tcn, rho)[2]
    assert my == pytest.approx(0.5 * rho * V * V * L * L * l * 0.1 * 0.75, rel=1e-12)


def test_thick_plate_with_linear_spin_law_in_air_is_refused():
    thick = PlateSpec(length=0.1, width=0.1, thickness=0.045)  # e/l = 0.45
    with pytest.raises(SpecError) as err:
        check_plate_for_flow(thick, FlowSpec())
    msg = str(err.value)
    assert "PlateSpec.thickness" in msg and str(THICKNESS_RATIO_LIMIT) in msg
    with pytest.raises(SpecError):
        plate_params(PlateSpec(length=0.1, width=0.1, thickness=0.041), FlowSpec())  # exactly 0.41
    # fine in vacuum, or with the damping law
    check_plate_for_flow(thick, FlowSpec(density=0.0))
    p = plate_params(thick.replace(moment_law="damping"), FlowSpec())
    assert p[0, aero.P_P0_FACTOR] > 0
    # per-piece sizes are checked too
    with pytest.raises(SpecError):
        plate_params(PlateSpec(), FlowSpec(), n=2, sizes=[[0.2, 0.1, 0.002], [0.1, 0.1, 0.05]])


def test_per_piece_sizes_keep_the_density():
    plate = PlateSpec()
    p = plate_params(
        plate,
        FlowSpec(),
        n=2,
        sizes=[[plate.length, plate.width, plate.thickness], [0.1, 0.05, 0.001]],
    )
    assert p[0, aero.P_MASS] == pytest.approx(plate.mass_kg, rel=1e-14)
    assert p[1, aero.P_MASS] == pytest.approx(
        plate.mass_kg / plate.volume * 0.1 * 0.05 * 0.001, rel=1e-14
    )
    with pytest.raises(SpecError):
        plate_params(plate, FlowSpec(), n=1, sizes=[[0.1, 0.2, 0.001]])  # width > length


def test_euler_quaternion_round_trip_and_convention():
    rng = np.random.default_rng(5)
    e = np.column_stack(
        [rng.uniform(-179, 179, 50), rng.uniform(-89, 89, 50), rng.uniform(-179, 179, 50)]
    )
    assert np.allclose(quaternion_to_euler(euler_to_quaternion(e)), e, atol=1e-9)
    # a pure pitch of +90 deg turns the body z axis (the normal) onto inertial +x
    q = euler_to_quaternion([0.0, 90.0, 0.0])
    r = aero.rotation_matrix(*q)
    assert np.allclose([r[2], r[5], r[8]], [1.0, 0.0, 0.0], atol=1e-15)
    # kernel and NumPy conversions agree
    assert np.allclose(
        aero.quat_from_euler(*np.radians(e[0])), euler_to_quaternion(e[0]), atol=1e-15
    )

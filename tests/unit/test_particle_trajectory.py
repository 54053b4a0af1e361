"""Trajectories in a uniform free stream or in vacuum (no body): closed forms and invariants."""

from __future__ import annotations

import numpy as np
import pytest

from icecore.particle import OUTCOME_CODES, simulate_batch, simulate_trajectory
from icecore.particle.kernels.aero import rotation_matrix
from icecore.specs import FlowSpec, PlateSpec

VACUUM = FlowSpec(speed=50.0, aoa_deg=0.0, density=0.0, gravity=9.81)


def test_vacuum_path_is_the_exact_ballistic_parabola():
    # x = x0 + v0 t, z = z0 + w0 t - g t²/2; RK4 and the cubic Hermite crossing are exact for
    # polynomials of this degree, so only round-off remains (tolerance 1e-10 m).
    p0 = np.array([0.1, -0.2, 0.3])
    v0 = np.array([12.0, 1.5, 4.0])
    tr = simulate_trajectory(
        VACUUM,
        PlateSpec(),
        p0,
        v0,
        (30.0, -20.0, 50.0),
        omega=(3.0, -2.0, 5.0),
        dt=1e-3,
        t_end=1.0,
        plane_x=5.0,
    )
    g = VACUUM.gravity
    want = p0 + np.outer(tr.t, v0) + np.outer(tr.t**2, [0.0, 0.0, -0.5 * g])
    assert np.allclose(tr.position, want, rtol=0, atol=1e-10)
    assert tr.outcome == "crossed"
    tc = (5.0 - p0[0]) / v0[0]
    c = tr.crossing
    assert c.t == pytest.approx(tc, abs=1e-12)
    assert c.y == pytest.approx(p0[1] + v0[1] * tc, abs=1e-10)
    assert c.z == pytest.approx(p0[2] + v0[2] * tc - 0.5 * g * tc * tc, abs=1e-10)
    assert np.allclose(c.velocity, v0 + [0.0, 0.0, -g * tc], rtol=0, atol=1e-10)
    assert tr.position[-1, 0] == 5.0 and tr.t[-1] == pytest.approx(tc, abs=1e-12)


def test_vacuum_spin_conserves_energy_and_angular_momentum():
    # torque-free rigid body: T = w.Iw/2 and the inertial H = R(q) I w are invariants;
    # RK4 with |w| dt = 0.01 keeps both to ~1e-10 relative over 2000 steps.
    plate = PlateSpec()
    inertia = np.array(plate.inertia)
    tr = simulate_trajectory(
        VACUUM,
        plate,
        (0, 0, 0),
        (1, 0, 0),
        (10, 20, 30),
        omega=(4.0, 7.0, -5.0),
        dt=1e-3,
        t_end=2.0,
        plane_x=1e3,
    )
    assert tr.outcome == "timeout" and tr.t[-1] == pytest.approx(2.0)
    w = tr.omega
    energy = 0.5 * np.sum(inertia * w * w, axis=1)
    q = tr.quaternion
    h = np.array([_rot(qi) @ (inertia * wi) for qi, wi in zip(q, w)])
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-9
    assert np.max(np.linalg.norm(h - h[0], axis=1)) / np.linalg.norm(h[0]) < 1e-9
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-14)
    assert np.ptp(w[:, 0]) > 0.1  # it really tumbles (the intermediate axis is excited)


def _rot(q):
    r = rotation_matrix(*q)
    return np.array(r).reshape(3, 3)


def test_relative_speed_never_grows_without_gravity():
    # with g = 0 the only force is F along the normal with F . V_rel >= 0 (eq. 2.39), so
    # d|V_rel|²/dt = -2 V_rel . F / m <= 0 in a uniform stream; allow RK4 round-off 1e-9 U.
    flow = FlowSpec(speed=40.0, aoa_deg=3.0, density=1.2, gravity=0.0)
    rng = np.random.default_rng(7)
    n = 6
    res = simulate_batch(
        flow,
        PlateSpec(),
        np.zeros((n, 3)),
        rng.uniform(-3, 3, (n, 3)),
        rng.uniform(-90, 90, (n, 3)),
        rng.uniform(-20, 20, (n, 3)),
        dt=2e-4,
        t_end=0.15,
        plane_x=1e3,
        paths=True,
        record_every=1,
    )
    u = np.asarray(flow.freestream)
    for i in range(n):
        path = res.path(i)
        vrel = np.linalg.norm(u - path[:, 4:7], axis=1)
        assert np.all(np.diff(vrel) <= 1e-9 * flow.speed)
        assert vrel[-1] < 0.5 * vrel[0]  # and the wind does carry it along


def test_broadside_plate_without_spin_stays_in_its_symmetry_plane():
    # normal along the wind (pitch 90 deg in a stream along +x: alpha = 90 deg), gravity in
    # the x-z plane: by symmetry y, v, P, R and beta stay zero (bitwise: every term that
    # could move them is an exact zero product); the fall tilts the wind, so it pitches.
    flow = FlowSpec(speed=30.0, aoa_deg=0.0, density=1.2, gravity=9.81)
    tr = simulate_trajectory(
        flow, PlateSpec(), (0, 1.5, 0), (0, 0, 0), (0, 90, 0), dt=2e-4, t_end=0.3, plane_x=1e3
    )
    assert tr.alpha[0] == pytest.approx(90.0, abs=1e-6)
    assert np.all(tr.position[:, 1] == 1.5)
    assert np.all(tr.velocity[:, 1] == 0.0)
    assert np.all(tr.omega[:, 0] == 0.0) and np.all(tr.omega[:, 2] == 0.0)
    assert np.all(tr.beta == 0.0)
    assert np.ptp(tr.omega[:, 1]) > 1.0  # it pitches in the plane once it falls
    # the same in a stream tilted 5 deg (alpha starts at 85 deg)
    tilted = simulate_trajectory(
        flow.replace(aoa_deg=5.0),
        PlateSpec(),
        (0, 1.5, 0),
        (0, 0, 0),
        (0, 90, 0),
        dt=2e-4,
        t_end=0.3,
        plane_x=1e3,
    )
    assert tilted.alpha[0] == pytest.approx(85.0, abs=1e-9)
    assert np.all(tilted.position[:, 1] == 1.5) and np.all(tilted.omega[:, [0, 2]] == 0.0)


def test_batch_is_independent_of_threads_and_matches_single_trajectories():
    flow = FlowSpec(speed=25.0, density=1.0, gravity=9.81)
    rng = np.random.default_rng(1)
    n = 8
    args = (
        np.zeros((n, 3)),
        rng.uniform(0, 0.7, (n, 3)),
        rng.uniform(-90, 90, (n, 3)),
        np.zeros((n, 3)),
    )
    a = simulate_batch(flow, PlateSpec(), *args, dt=5e-4, t_end=0.5, plane_x=2.0, threads=1)
    b = simulate_batch(flow, PlateSpec(), *args, dt=5e-4, t_end=0.5, plane_x=2.0, threads=2)
    for name in (
        "outcome",
        "t",
        "y",
        "z",
        "velocity",
        "quaternion",
        "omega",
        "final_state",
        "steps",
    ):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert np.all(a.outcome == OUTCOME_CODES["crossed"])
    one = simulate_trajectory(
        flow, PlateSpec(), args[0][3], args[1][3], args[2][3], dt=5e-4, t_end=0.5, plane_x=2.0
    )
    assert one.crossing.t == a.t[3] and one.crossing.y == a.y[3] and one.crossing.z == a.z[3]
    d = a.as_dict()
    assert (
        set(d) >= {"outcome", "t", "y", "z", "u", "v", "w", "final_x", "steps"} and len(d["y"]) == n
    )
    assert a.fractions()["crossed"] == 1.0 and list(a.outcome_names) == ["crossed"] * n


def test_timeout_and_nan_columns_when_not_crossed():
    res = simulate_batch(
        VACUUM, PlateSpec(), [[0, 0, 0]], [[1, 0, 0]], [[0, 0, 0]], dt=1e-3, t_end=0.1, plane_x=5.0
    )
    assert res.outcome_names[0] == "timeout" and res.steps[0] == 100
    assert np.isnan(res.y[0]) and np.isnan(res.t[0]) and np.all(np.isnan(res.velocity[0]))
    assert res.final_t[0] == pytest.approx(0.1) and res.final_position[0, 0] == pytest.approx(0.1)


def test_divergence_is_flagged_not_dropped():
    # a spin of more than half a turn per step is 'diverged' (docs/physics.md section 4)
    res = simulate_batch(
        VACUUM,
        PlateSpec(),
        [[0, 0, 0], [0, 0, 0]],
        [[1, 0, 0]] * 2,
        [[0, 0, 0]] * 2,
        [[0, 0, 4000.0], [0, 0, 1.0]],
        dt=1e-3,
        t_end=0.01,
        plane_x=5.0,
    )
    assert list(res.outcome_names) == ["diverged", "timeout"]
    assert res.steps[0] == 0 and np.all(np.isfinite(res.final_state[0]))


def test_per_piece_plate_sizes():
    flow = FlowSpec(speed=25.0, density=1.0, gravity=9.81)
    plate = PlateSpec()
    pos, vel, eul = np.zeros((2, 3)), np.zeros((2, 3)), np.full((2, 3), 20.0)
    same = simulate_batch(
        flow,
        plate,
        pos,
        vel,
        eul,
        dt=5e-4,
        t_end=0.5,
        plane_x=2.0,
        sizes=[[plate.length, plate.width, plate.thickness]] * 2,
    )
    base = simulate_batch(flow, plate, pos, vel, eul, dt=5e-4, t_end=0.5, plane_x=2.0)
    assert np.array_equal(same.final_state, base.final_state)
    small = simulate_batch(
        flow,
        plate,
        pos,
        vel,
        eul,
        dt=5e-4,
        t_end=0.5,
        plane_x=2.0,
        sizes=[[plate.length, plate.width, plate.thickness], [0.1, 0.05, 0.002]],
    )
    assert small.t[1] != small.t[0]


@pytest.mark.parametrize(
    "kw, words",
    [
        (dict(dt=0.0), "dt"),
        (dict(t_end=-1.0), "t_end"),
        (dict(contact_distance=-1.0), "contact_distance"),
        (dict(record_every=0), "record_every"),
        (dict(dt=1e-9, t_end=1.0), "limit"),
    ],
)
def test_bad_settings_are_refused(kw, words):
    args = dict(dt=1e-3, t_end=0.1, plane_x=1.0)
    args.update(kw)
    with pytest.raises(ValueError, match=words):
        simulate_trajectory(VACUUM, PlateSpec(), (0, 0, 0), (0, 0, 0), (0, 0, 0), **args)


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="velocities"):
        simulate_batch(VACUUM, PlateSpec(), np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="finite"):
        simulate_batch(VACUUM, PlateSpec(), [[np.nan, 0, 0]], np.zeros((1, 3)), np.zeros((1, 3)))
    with pytest.raises(TypeError):
        simulate_batch(object(), PlateSpec(), np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)))

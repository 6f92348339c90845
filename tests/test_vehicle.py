"""Rigid-body dynamics, RK4 and the PD controller (paper eqs 1-15) against exact physics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexavoid.frames import C_bn
from hexavoid.params import ControllerParams, VehicleParams
from hexavoid.sim.inner_loop import fly
from hexavoid.vehicle.control import control, pack_controller
from hexavoid.vehicle.dynamics import N_STATE, dynamics, pack_vehicle, rk4_step, velocity_ned
from hexavoid.vehicle.mixer import allocation_matrix, allocation_pinv, mix

VP = VehicleParams()
CP = ControllerParams()
VEH = pack_vehicle(VP)
M_KG, G = VP.mass_kg, VP.gravity_mps2
DT = 0.01


def _state(r_ned=(0.0, 0.0, -3.0), v_body=(0.0, 0.0, 0.0), euler=(0.0, 0.0, 0.0), w=(0, 0, 0)):
    return np.array([*r_ned, *v_body, *euler, *w], dtype=float)


def _propagate(x: np.ndarray, u: np.ndarray, veh: np.ndarray, n: int) -> np.ndarray:
    """States after 0..n RK4 steps of DT with the wrench u held, shape (n + 1, 12)."""
    out = np.empty((n + 1, N_STATE))
    out[0] = x
    for k in range(n):
        out[k + 1] = rk4_step(out[k], u, veh, DT)
    return out


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.5])
def test_hover_trim_is_an_equilibrium(psi: float) -> None:
    x = _state(euler=(0.0, 0.0, psi))
    u = np.array([M_KG * G, 0.0, 0.0, 0.0])
    # thrust m g cancels gravity term by term: the derivative is zero up to rounding of m g / m
    assert np.max(np.abs(dynamics(x, u, VEH))) < 1e-12
    np.testing.assert_allclose(rk4_step(x, u, VEH, DT), x, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.5])
def test_control_at_the_goal_commands_the_trim_and_the_mixer_realises_it(psi: float) -> None:
    x = _state(r_ned=(4.0, -2.0, -3.0), euler=(0.0, 0.0, psi))
    u = np.array(control(x, x[0:3].copy(), psi, pack_controller(CP, None), VEH))
    assert u[0] == pytest.approx(M_KG * G, rel=1e-15)  # eq 7 with zero errors, cos = 1
    assert np.all(u[1:] == 0.0)  # eqs 13-15 with zero errors and rates
    B, B_pinv = allocation_matrix(VP), allocation_pinv(VP)
    w2, u_real = mix(u, B, B_pinv)
    # six equal rotors, each carrying m g / 6 (pinv to ~1e-15 relative)
    np.testing.assert_allclose(w2, M_KG * G / (6 * VP.thrust_coeff_Ns2), rtol=1e-13)
    np.testing.assert_allclose(u_real, u, rtol=0.0, atol=1e-12 * M_KG * G)


def test_free_fall_from_rest() -> None:
    # zero wrench, level, at rest: w_dot = g exactly; RK4 is exact for this quadratic z(t)
    traj = _propagate(_state(), np.zeros(4), VEH, 100)
    t = 100 * DT
    assert traj[-1, 2] - traj[0, 2] == pytest.approx(0.5 * G * t**2, abs=1e-9)
    assert traj[-1, 5] == pytest.approx(G * t, abs=1e-9)
    np.testing.assert_array_equal(traj[-1, [0, 1, 3, 4, 6, 7, 8, 9, 10, 11]], 0.0)


@pytest.mark.parametrize(
    "inertia",
    [VP.inertia_kgm2, (0.1, 0.2, 0.3)],  # the hexacopter (symmetric top) and a triaxial body
    ids=["hexacopter", "triaxial"],
)
def test_torque_free_rigid_body_conserves_energy_and_momentum(inertia) -> None:
    veh = pack_vehicle(VehicleParams(inertia_kgm2=inertia))
    J = np.array(inertia)
    x0 = _state(euler=(0.1, -0.2, 0.3), w=(0.4, -0.3, 1.2))
    traj = _propagate(x0, np.zeros(4), veh, 300)  # 3 s of zero moments
    w = traj[:, 9:12]
    energy = 0.5 * np.sum(J * w * w, axis=1)
    h_body_norm = np.linalg.norm(J * w, axis=1)
    # inertial angular momentum C_bn^T J w: checks the Euler kinematics against eq 3 as well
    h_ned = np.array([C_bn(*s[6:9]).T @ (J * s[9:12]) for s in traj])
    assert np.max(np.abs(traj[:, 7])) < 1.2  # far from the 3-2-1 singularity
    # RK4 at |w| dt ~ 0.013 rad: local error ~ (|w| dt)^5 ~ 1e-10, 300 steps -> ~1e-8 relative
    np.testing.assert_allclose(energy, energy[0], rtol=1e-8)
    np.testing.assert_allclose(h_body_norm, h_body_norm[0], rtol=1e-8)
    np.testing.assert_allclose(h_ned, np.tile(h_ned[0], (len(traj), 1)), atol=1e-8 * h_body_norm[0])


def test_constant_yaw_rate_advances_yaw_linearly() -> None:
    r = 0.5  # rad/s about z_body, level: w x J w = 0, so r stays constant and psi = psi0 + r t
    x0 = _state(euler=(0.0, 0.0, 0.2), w=(0.0, 0.0, r))
    traj = _propagate(x0, np.array([M_KG * G, 0.0, 0.0, 0.0]), VEH, 400)
    t = np.arange(401) * DT
    np.testing.assert_allclose(traj[:, 8], 0.2 + r * t, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(traj[:, 11], r, rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(traj[:, 6:8], 0.0, atol=1e-15)


def test_velocity_ned_rotates_body_velocity() -> None:
    # nose east, 2 m/s forward in the body is 2 m/s east
    x = _state(v_body=(2.0, 0.0, 0.0), euler=(0.0, 0.0, math.pi / 2))
    np.testing.assert_allclose(velocity_ned(x), [0.0, 2.0, 0.0], atol=1e-15)


TILT = math.radians(CP.tilt_limit_deg)
WPHI2, WTH2 = CP.omega_phi_radps**2, CP.omega_theta_radps**2
JX, JY = VP.inertia_kgm2[0], VP.inertia_kgm2[1]


@pytest.mark.parametrize(
    ("psi", "step_ned", "moments"),
    [
        (0.0, (100.0, 0.0), (0.0, -JY * WTH2 * TILT)),  # ahead: nose down to the limit
        (0.0, (0.0, 100.0), (JX * WPHI2 * TILT, 0.0)),  # east, nose north: right wing down
        (math.pi / 2, (100.0, 0.0), (-JX * WPHI2 * TILT, 0.0)),  # north, nose east: roll left
    ],
)
def test_desired_tilt_is_clipped_at_the_limit(psi, step_ned, moments) -> None:
    """A 100 m position error at rest asks for ~20 m/s^2, far above g tan 20 deg: eqs 11-12
    are clipped to the tilt limit, so eqs 13-14 give exactly J omega^2 (+-limit)."""
    x = _state(euler=(0.0, 0.0, psi))
    r_cmd = x[0:3] + np.array([*step_ned, 0.0])
    u = np.array(control(x, r_cmd, psi, pack_controller(CP, None), VEH))
    assert u[0] == pytest.approx(M_KG * G, rel=1e-15)
    assert u[1] == pytest.approx(moments[0], rel=1e-12, abs=1e-12)
    assert u[2] == pytest.approx(moments[1], rel=1e-12, abs=1e-12)
    assert u[3] == 0.0


def _fly_step(speed_limit_mps: float | None, n: int) -> np.ndarray:
    """States of a 100 m step north from hover, nose north, through control, mixer, RK4."""
    return _fly_step_recorded(speed_limit_mps, n)[0]


def _fly_step_recorded(speed_limit_mps: float | None, n: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_fly_step`'s states and the NED velocities the flight recorded."""
    states, wrenches, v_ned = np.empty((n, N_STATE)), np.empty((n, 4)), np.empty((n, 3))
    B, B_pinv = allocation_matrix(VP), allocation_pinv(VP)
    _, ok = fly(
        _state(),
        np.array([100.0, 0.0, -3.0]),
        0.0,
        pack_controller(CP, speed_limit_mps),
        VEH,
        B,
        B_pinv,
        DT,
        states,
        wrenches,
        v_ned,
    )
    assert ok
    return states, v_ned


def test_the_flight_records_each_states_ned_velocity() -> None:
    """Eq 1 for every step: the velocity the RK4's first stage used is the state's."""
    states, v_ned = _fly_step_recorded(None, 300)
    expected = np.array([velocity_ned(x) for x in states])
    assert np.array_equal(v_ned, expected) and np.abs(v_ned[:, 0]).max() > 1.0


def test_closed_loop_pitch_stays_within_the_tilt_limit_and_its_overshoot() -> None:
    """For a pure north step the pitch loop is exactly linear: q_dot = w^2 (theta_d - theta)
    - 2 zeta w q. With |theta_d| <= 20 deg, |theta| <= 20 deg times the L1 norm of the loop's
    impulse response, (1 + Mp) / (1 - Mp) with Mp = exp(-zeta pi / sqrt(1 - zeta^2))."""
    states = _fly_step(None, 2000)
    zeta = CP.zeta_theta
    mp = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    bound = TILT * (1 + mp) / (1 - mp)  # 21.93 deg for zeta = 0.7
    assert np.max(np.abs(states[:, 7])) <= bound + 1e-9
    assert np.max(np.abs(states[:, 7])) > TILT  # the limit is reached, so the test bites
    assert np.max(np.abs(states[:, 6])) < 1e-6  # no roll in a pure north step


def test_speed_limit_caps_the_cruise_speed() -> None:
    def speeds(limit):
        return np.linalg.norm([velocity_ned(s) for s in _fly_step(limit, 1500)], axis=1)

    limited, free = speeds(3.5), speeds(None)
    # the velocity loop settles on 3.5 m/s; the 15 rad/s attitude loop's lag overshoots it by
    # ~0.013 m/s (measured), 0.05 m/s is the stated bound
    assert np.max(limited) <= 3.5 + 0.05
    assert np.max(limited) > 3.5 - 0.05  # it does cruise at the limit
    assert np.max(free) > 3.5 + 0.05  # without the limit eqs 8-9 fly much faster


@pytest.mark.parametrize(
    ("omega", "zeta", "inertia"),
    [(CP.omega_phi_radps, CP.zeta_phi, VP.inertia_kgm2), (12.0, 0.6, (0.15, 0.2, 0.3))],
    ids=["table1", "roll-own-gains"],  # Table 1's roll and pitch loops are alike: not here
)
def test_roll_step_response_is_the_pd_loop_of_eq_13(
    omega: float, zeta: float, inertia: tuple[float, float, float]
) -> None:
    """A step east from hover, nose north, with a 2 deg tilt limit: eq 11 asks for far more
    than 2 deg throughout, so phi_d is a 2 deg step. With q = r = 0 and theta = psi = 0 the
    roll is exactly phi'' = L / J_x with eq 13's L held over each 10 ms step (small enough that
    no rotor saturates): phi_{k+1} = phi_k + p_k dt + L_k dt^2 / (2 J_x), p_{k+1} = p_k +
    L_k dt / J_x, which RK4 integrates exactly. Its response is close to the continuous
    second-order one, 1 - e^{-zeta w t} (cos w_d t + zeta / sqrt(1 - zeta^2) sin w_d t).
    The second case gives roll gains and J_x unlike pitch's, so a swap of the two shows."""
    cp = ControllerParams(tilt_limit_deg=2.0, omega_phi_radps=omega, zeta_phi=zeta)
    vp = VehicleParams(inertia_kgm2=inertia)
    n = 150  # 1.5 s: ~10 time constants 1 / (zeta w)
    states, wrenches, v_ned = np.empty((n, N_STATE)), np.empty((n, 4)), np.empty((n, 3))
    B, B_pinv = allocation_matrix(vp), allocation_pinv(vp)
    east, ctl, veh = np.array([0.0, 100.0, -3.0]), pack_controller(cp, None), pack_vehicle(vp)
    _, ok = fly(_state(), east, 0.0, ctl, veh, B, B_pinv, DT, states, wrenches, v_ned)
    assert ok
    step, w = math.radians(2.0), omega
    phi, p = np.zeros(n), np.zeros(n)
    for k in range(n - 1):
        acc = w * w * (step - phi[k]) - 2.0 * zeta * w * p[k]  # eq 13 over J_x
        phi[k + 1] = phi[k] + p[k] * DT + 0.5 * acc * DT * DT
        p[k + 1] = p[k] + acc * DT
    # rounding of the mixer's pinv (~1e-15 relative) over 150 steps: 1e-12 rad
    np.testing.assert_allclose(states[:, 6], phi, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(states[:, 9], p, rtol=0.0, atol=1e-11)
    eq13 = inertia[0] * (w * w * (step - phi) - 2 * zeta * w * p)
    np.testing.assert_allclose(wrenches[:, 1], eq13, rtol=0.0, atol=1e-11)  # realised: no clip
    assert np.max(np.abs(states[:, [7, 8, 10, 11]])) < 1e-12  # no pitch or yaw
    t = np.arange(n) * DT
    wd = w * math.sqrt(1.0 - zeta**2)
    decay = np.exp(-zeta * w * t)
    cont = step * (1.0 - decay * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)))
    # holding L over 10 ms (w dt = 0.15 for Table 1) departs from the continuous loop by 3.8 %
    # of the step at most (measured); the overshoot exp(-zeta pi / sqrt(1 - zeta^2)), 4.6 %
    # continuous for zeta = 0.7, is 4.64 % (zeta = 0.6 or 0.8 would give 9.5 % or 1.5 %)
    np.testing.assert_allclose(states[:, 6], cont, rtol=0.0, atol=0.05 * step)
    overshoot = states[:, 6].max() / step - 1.0
    assert overshoot == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), abs=0.01)
    assert states[-1, 6] == pytest.approx(step, rel=2e-3)

"""The vectorised effort PID (hexapod_ros.core.pid): P, I with anti-windup, D on measurement."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_ros.core.pid import PAPER_GAINS, PID

N = 18
DT = 1.0 / 300.0


def test_paper_gains() -> None:
    got = (PAPER_GAINS.kp, PAPER_GAINS.ki, PAPER_GAINS.kd)
    assert got == (50.0, 0.01, 1.0), f'expected the paper gains (50, 0.01, 1.0), got {got}'


def test_defaults_are_paper_gains() -> None:
    pid = PID(N)
    got = (pid.kp, pid.ki, pid.kd)
    expected = (PAPER_GAINS.kp, PAPER_GAINS.ki, PAPER_GAINS.kd)
    for g, e, name in zip(got, expected, ('kp', 'ki', 'kd'), strict=True):
        assert np.all(g == e), f'default {name} expected {e}, got {g}'


@pytest.mark.parametrize('kp', [1.0, 50.0, 400.0])
def test_p_only_output_is_kp_times_error(kp: float) -> None:
    rng = np.random.default_rng(1)
    pid = PID(N, kp=kp, ki=0.0, kd=0.0)
    target, q = rng.uniform(-0.5, 0.5, N), rng.uniform(-0.5, 0.5, N)
    tau = pid.update(target, q, np.zeros(N), DT)
    np.testing.assert_allclose(
        tau, kp * (target - q), rtol=1e-12, err_msg='P-only output must be kp * (target - q)'
    )


def test_derivative_acts_on_measured_velocity() -> None:
    pid = PID(N, kp=0.0, ki=0.0, kd=2.0)
    qdot = np.linspace(-1.0, 1.0, N)
    tau = pid.update(np.zeros(N), np.zeros(N), qdot, DT)
    np.testing.assert_allclose(tau, -2.0 * qdot, err_msg='D term must be kd * (0 - qdot)')


def test_target_step_gives_no_derivative_kick() -> None:
    pid = PID(N, kp=50.0, ki=0.0, kd=1.0)
    q, qdot = np.zeros(N), np.zeros(N)
    before = pid.update(np.zeros(N), q, qdot, DT)
    step = np.full(N, 0.2)
    after = pid.update(step, q, qdot, DT)
    np.testing.assert_allclose(before, 0.0, atol=0, err_msg='at rest on target: zero torque')
    np.testing.assert_allclose(
        after,
        50.0 * step,
        rtol=1e-12,
        err_msg='a target step must give only kp * step (no D kick)',
    )


def test_integral_accumulates_ki_e_dt() -> None:
    ki, e, steps = 3.0, 0.1, 7
    pid = PID(N, kp=0.0, ki=ki, kd=0.0)
    for _ in range(steps):
        tau = pid.update(np.full(N, e), np.zeros(N), np.zeros(N), DT)
    expected = ki * e * DT * steps
    np.testing.assert_allclose(
        tau, expected, rtol=1e-12, err_msg=f'integral term expected {expected}, got {tau[0]}'
    )
    np.testing.assert_allclose(pid.integral, expected, rtol=1e-12)


def test_integral_clamps_and_unwinds_at_once() -> None:
    pid = PID(N, kp=0.0, ki=100.0, kd=0.0, i_clamp=2.0)
    for _ in range(1000):  # would integrate to 100 * 1 * 3.33 = 333 N m without the clamp
        tau = pid.update(np.ones(N), np.zeros(N), np.zeros(N), DT)
    np.testing.assert_allclose(tau, 2.0, err_msg=f'integral term must clamp at 2, got {tau[0]}')
    # Anti-windup: the stored integral is clamped too, so a reversed error unwinds immediately.
    tau = pid.update(-np.ones(N), np.zeros(N), np.zeros(N), DT)
    expected = 2.0 - 100.0 * DT
    np.testing.assert_allclose(
        tau, expected, rtol=1e-12, err_msg=f'after windup expected {expected}, got {tau[0]}'
    )


def test_output_clamps_to_per_joint_limits() -> None:
    limit = np.linspace(1.0, 18.0, N)
    pid = PID(N, kp=1000.0, ki=0.0, kd=0.0, effort_limit=limit)
    tau_hi = pid.update(np.ones(N), np.zeros(N), np.zeros(N), DT)
    tau_lo = pid.update(-np.ones(N), np.zeros(N), np.zeros(N), DT)
    np.testing.assert_allclose(tau_hi, limit, err_msg='positive output must clamp to +limit')
    np.testing.assert_allclose(tau_lo, -limit, err_msg='negative output must clamp to -limit')


def test_integral_clamp_defaults_to_effort_limit() -> None:
    limit = np.full(N, 5.0)
    pid = PID(N, effort_limit=limit)
    np.testing.assert_allclose(pid.i_clamp, limit, err_msg='i_clamp default = effort limit')


@pytest.mark.parametrize('n', [1, 3, 18])
def test_shapes(n: int) -> None:
    pid = PID(n, kp=np.arange(n) + 1.0, ki=0.0, kd=0.0)
    tau = pid.update(np.ones(n), np.zeros(n), np.zeros(n), DT)
    assert tau.shape == (n,), f'expected output shape ({n},), got {tau.shape}'
    np.testing.assert_allclose(tau, np.arange(n) + 1.0, err_msg='per-joint kp must apply')


def test_wrong_shape_rejected() -> None:
    pid = PID(N)
    with pytest.raises(ValueError):
        pid.update(np.zeros(3), np.zeros(3), np.zeros(3), DT)
    with pytest.raises(ValueError, match='kp'):
        pid.set_gains(kp=np.ones(5))


@pytest.mark.parametrize('bad', [-1.0, float('nan'), float('inf')])
def test_bad_gain_rejected_and_nothing_changes(bad: float) -> None:
    pid = PID(N, kp=10.0, ki=1.0, kd=2.0)
    with pytest.raises(ValueError):
        pid.set_gains(kp=20.0, kd=bad)
    assert np.all(pid.kp == 10.0), f'kp must stay 10 after a refused change, got {pid.kp}'
    assert np.all(pid.kd == 2.0), f'kd must stay 2 after a refused change, got {pid.kd}'


@pytest.mark.parametrize('dt', [0.0, -0.01, float('nan')])
def test_bad_dt_rejected(dt: float) -> None:
    with pytest.raises(ValueError, match='dt'):
        PID(N).update(np.zeros(N), np.zeros(N), np.zeros(N), dt)


def test_gains_change_takes_effect_and_keeps_integral() -> None:
    pid = PID(N, kp=10.0, ki=1.0, kd=0.0)
    e = np.full(N, 0.1)
    pid.update(e, np.zeros(N), np.zeros(N), DT)
    integral = pid.integral
    pid.set_gains(kp=20.0)
    tau = pid.update(e, np.zeros(N), np.zeros(N), DT)
    expected = 20.0 * 0.1 + integral + 1.0 * 0.1 * DT
    np.testing.assert_allclose(
        tau, expected, rtol=1e-12, err_msg='new kp must apply and the integral must be kept'
    )
    assert np.all(pid.ki == 1.0), f'ki not given must stay 1.0, got {pid.ki}'


def test_reset_clears_integral() -> None:
    pid = PID(N, kp=0.0, ki=5.0, kd=0.0)
    pid.update(np.ones(N), np.zeros(N), np.zeros(N), DT)
    pid.reset()
    tau = pid.update(np.zeros(N), np.zeros(N), np.zeros(N), DT)
    np.testing.assert_allclose(tau, 0.0, atol=0, err_msg='after reset the integral must be 0')


def test_update_returns_a_new_array() -> None:
    pid = PID(N, kp=1.0, ki=0.0, kd=0.0)
    a = pid.update(np.ones(N), np.zeros(N), np.zeros(N), DT)
    b = pid.update(np.full(N, 2.0), np.zeros(N), np.zeros(N), DT)
    assert a[0] == 1.0, f'an earlier output must not be overwritten by a later update, got {a[0]}'
    assert b[0] == 2.0, f'expected 2.0, got {b[0]}'


def test_update_is_the_docstring_arithmetic_bit_for_bit() -> None:
    """The buffered update computes the module docstring's formulas in their order, exactly
    (np.clip as the reference), also after a change of the limits."""
    rng = np.random.default_rng(7)
    kp, ki, kd = rng.uniform(0.0, 100.0, (3, N))
    limit, i_clamp = rng.uniform(0.0, 30.0, N), rng.uniform(0.0, 5.0, N)
    pid = PID(N, kp, ki, kd, effort_limit=limit, i_clamp=i_clamp)
    i_term = np.zeros(N)
    for step in range(200):
        if step == 100:
            limit, i_clamp = rng.uniform(0.0, 30.0, N), rng.uniform(0.0, 5.0, N)
            pid.set_limits(limit, i_clamp)
            i_term = np.clip(i_term, -i_clamp, i_clamp)
        target, q = rng.normal(0.0, 1.0, N), rng.normal(0.0, 1.0, N)
        qdot, dt = rng.normal(0.0, 3.0, N), float(rng.uniform(1e-4, 1e-2))
        e = target - q
        i_term = np.clip(i_term + ki * e * dt, -i_clamp, i_clamp)
        want = np.clip(kp * e + i_term - kd * qdot, -limit, limit)
        got = pid.update(target, q, qdot, dt)
        assert got.tobytes() == want.tobytes(), f'step {step}: {got} != {want}'
        assert pid.integral.tobytes() == i_term.tobytes(), f'step {step}: integral differs'

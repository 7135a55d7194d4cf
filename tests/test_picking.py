"""The shared wave-picking protocol (continuum.picking) on synthetic travelling pulses."""
import numpy as np
import pytest

from continuum import picking


def _pulse_signals(c, positions, t, width, noise=0.0, seed=0):
    """A smooth pulse v(t - x/c) (half-sine of duration `width`), sampled per slab."""
    rng = np.random.default_rng(seed)
    tau = t[:, None] - positions[None, :] / c
    sig = np.where((tau > 0) & (tau < width), np.sin(np.pi * np.clip(tau, 0, width) / width), 0.0)
    return sig + noise * rng.standard_normal(sig.shape)


def test_speed_of_a_travelling_pulse():
    c = 1850.0
    x = np.linspace(0.0, 0.1, 21)
    t = np.linspace(0.0, 1e-4, 4001)
    res = picking.measure_wave_speed(t, _pulse_signals(c, x, t, 5e-6), x, fraction=0.2)
    assert res["speed"] == pytest.approx(c, rel=1e-3)
    assert res["residual"] < 1e-5
    # arrivals are the front time plus the same pick delay on every slab
    delay = 5e-6 / np.pi * np.arcsin(0.2)
    np.testing.assert_allclose(res["arrivals"], x / c + delay, atol=2 * (t[1] - t[0]))


def test_sign_and_noise_robustness():
    c = 700.0
    x = np.linspace(0.0, 0.05, 11)
    t = np.linspace(0.0, 2e-4, 8001)
    sig = -_pulse_signals(c, x, t, 2e-5, noise=0.005, seed=3)  # a tensile (negative) pulse with noise
    assert picking.measure_wave_speed(t, sig, x, fraction=0.2)["speed"] == pytest.approx(c, rel=5e-3)


def test_flat_signal_has_no_arrival_and_too_few_slabs_is_an_error():
    t = np.linspace(0, 1, 11)
    assert np.isnan(picking.pick_arrival(t, np.zeros(11)))
    with pytest.raises(ValueError, match="interior slabs"):
        picking.measure_wave_speed(t, np.zeros((11, 3)), np.array([0.0, 1.0, 2.0]))

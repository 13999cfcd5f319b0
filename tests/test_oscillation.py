"""sphlab.oscillation: Fourier fit of the lamina force (Eq. 4.7) and the hydrodynamic function (Eq. 4.9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphlab import oscillation as osc
from sphlab import sader

PI = math.pi
RHO, F, B, BETA = 1000.0, 2.0, 0.05, 244.0
W = 2 * PI * F
T = 1.0 / F


def kc_amplitude(kc: float) -> float:
    return kc * B / (2 * PI)


def added_mass_damper_force(t: np.ndarray, kc: float, m_a: float, c: float) -> np.ndarray:
    """F = -m_a z'' - c z' for z = A sin(w t), written out by hand (not via the module)."""
    a = kc_amplitude(kc)
    return m_a * W ** 2 * a * np.sin(W * t) - c * W * a * np.cos(W * t)


def theta_of(m_a: float, c: float) -> complex:
    """Expected Theta: Re = m_a / ((pi/4) rho B^2), Im = -c / ((pi/4) rho B^2 w) (thesis convention)."""
    q = PI / 4 * RHO * B ** 2
    return complex(m_a / q, -c / (q * W))


def samples(periods: float = 5.0, per_period: int = 200) -> np.ndarray:
    return np.arange(int(periods * per_period)) * (T / per_period)


def test_sader_gamma_recovered_from_added_mass_and_damping_force() -> None:
    gamma = sader.sader_gamma(BETA)            # Re > 0, Im < 0
    q = PI / 4 * RHO * B ** 2
    m_a, c = gamma.real * q, -gamma.imag * q * W  # both positive: a physical added mass and damper
    kc = PI / 25
    t = samples()
    fit = osc.theta_from_force(t, added_mass_damper_force(t, kc, m_a, c), F, RHO, B, kc)
    assert abs(fit["theta"] - gamma) < 1e-10
    assert fit["theta"].real > 0 > fit["theta"].imag
    assert fit["A"][1] < 0 < fit["B"][1]       # damping -> A1 < 0, added mass -> B1 > 0
    assert fit["residual_rms"] < 1e-12


def test_theta_and_odd_harmonics_recovered_to_1e_10() -> None:
    kc = 3 * PI / 5
    theta = sader.eq_4_11_theta(BETA, kc)
    higher = {3: complex(0.021, -0.034), 5: complex(-0.004, 0.0025)}  # A_n + i B_n, Eq. 4.7 units
    scale = RHO * F ** 2 * B ** 3 * kc ** 2
    t = samples(periods=6, per_period=173) + 0.0123 * T
    a = kc_amplitude(kc)
    force = PI / 4 * RHO * B ** 2 * W ** 2 * a * (theta.real * np.sin(W * t) + theta.imag * np.cos(W * t))
    for n, coef in higher.items():
        force += scale * (coef.real * np.cos(n * W * t) + coef.imag * np.sin(n * W * t))
    force += scale * 0.003
    assert np.allclose(osc.synthetic_force(t, F, RHO, B, kc, theta, higher, mean=0.003), force, rtol=1e-13)
    fit = osc.theta_from_force(t, force, F, RHO, B, kc)
    assert abs(fit["theta"] - theta) < 1e-10
    assert fit["A"].shape == (6,) and fit["B"].shape == (6,) and fit["B"][0] == 0.0
    assert fit["A"][0] == pytest.approx(0.003, abs=1e-12)
    for n, coef in higher.items():
        assert abs(complex(fit["A"][n], fit["B"][n]) - coef) < 1e-10
    assert np.all(np.abs(fit["A"][[2, 4]]) < 1e-12) and np.all(np.abs(fit["B"][[2, 4]]) < 1e-12)
    # Eq. 4.9 inverted: B1 + i A1 = pi^2 Theta / (2 KC)
    assert complex(fit["B"][1], fit["A"][1]) == pytest.approx(PI ** 2 * theta / (2 * kc), abs=1e-10)


def test_window_is_third_and_fourth_periods() -> None:
    kc, theta = PI / 5, complex(1.2, -0.3)
    t = samples(periods=6)
    force = osc.synthetic_force(t, F, RHO, B, kc, theta)
    spoiled = force.copy()
    spoiled[t < 2 * T] += 50 * np.exp(-t[t < 2 * T])         # start-up transient
    spoiled[t >= 4 * T] *= 3.0                                # later cycles differ
    fit = osc.fourier_fit(t, spoiled, F, RHO, B, kc)
    assert fit["window_periods"] == (2.0, 4.0) and fit["window"] == pytest.approx((2 * T, 4 * T))
    assert fit["n_samples"] == 400
    assert abs(osc.hydrodynamic_function(fit["A"][1], fit["B"][1], kc) - theta) < 1e-10
    other = osc.theta_from_force(t, spoiled, F, RHO, B, kc, cycles=(5, 5))["theta"]
    assert abs(other - 3 * theta) < 1e-10


def test_noise_tolerance() -> None:
    kc, theta = PI / 5, sader.eq_4_11_theta(BETA, PI / 5)
    t = samples(periods=5, per_period=500)
    clean = osc.synthetic_force(t, F, RHO, B, kc, theta)
    sigma = 0.05 * np.max(np.abs(clean))
    fit = osc.theta_from_force(t, clean + np.random.default_rng(7).normal(0, sigma, t.size), F, RHO, B, kc)
    # Least squares on N samples: std(A1), std(B1) = sigma_y sqrt(2/N); Theta = (2/pi^2) KC (B1 + i A1).
    sigma_y = sigma / (RHO * F ** 2 * B ** 3 * kc ** 2)
    sigma_theta = 2 / PI ** 2 * kc * sigma_y * math.sqrt(2 / fit["n_samples"])
    err = fit["theta"] - theta
    assert abs(err.real) < 5 * sigma_theta and abs(err.imag) < 5 * sigma_theta
    assert abs(err) < 0.01 * abs(theta)
    rms_ratio = sigma_y / math.sqrt(np.mean((clean[(t >= 2 * T) & (t < 4 * T)] / fit["scale"]) ** 2))
    assert fit["residual_rms"] == pytest.approx(rms_ratio, rel=0.1)


def test_hydrodynamic_function_known_values_and_signs() -> None:
    assert osc.hydrodynamic_function(-1.0, 2.0, PI) == pytest.approx(complex(4 / PI, -2 / PI))
    assert osc.hydrodynamic_function(0.0, 0.0, 1.0) == 0
    # A force taken along -z (or the plate's force on the fluid) flips both signs.
    kc, theta = PI / 5, complex(1.18, -0.16)
    t = samples()
    flipped = osc.theta_from_force(t, -osc.synthetic_force(t, F, RHO, B, kc, theta), F, RHO, B, kc)
    assert abs(flipped["theta"] + theta) < 1e-10
    with pytest.raises(ValueError, match="KC"):
        osc.hydrodynamic_function(1.0, 1.0, 0.0)


def test_window_outside_t_rejected() -> None:
    t = samples(periods=3.5)
    force = np.sin(W * t)
    with pytest.raises(ValueError, match="cycles"):
        osc.fourier_fit(t, force, F, RHO, B, 0.5)                  # window [2T, 4T) beyond 3.5T
    with pytest.raises(ValueError, match="cycles"):
        osc.fourier_fit(t + 2.5 * T, force, F, RHO, B, 0.5)        # starts after 2T
    assert osc.fourier_fit(t, force, F, RHO, B, 0.5, cycles=(2, 3))["n_samples"] == 400


def test_too_few_samples_rejected() -> None:
    t = np.linspace(0, 5 * T, 96, endpoint=False)   # 19.2 per period < 4 x 5 harmonics
    with pytest.raises(ValueError, match="t: only"):
        osc.fourier_fit(t, np.sin(W * t), F, RHO, B, 0.5)
    assert osc.fourier_fit(t, np.sin(W * t), F, RHO, B, 0.5, harmonics=4)["n_samples"] == 38


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"rho": 0.0}, "rho"), ({"B": -1.0}, "B"), ({"KC": math.nan}, "KC"), ({"frequency": 0.0}, "frequency"),
    ({"harmonics": 0}, "harmonics"), ({"harmonics": 2.5}, "harmonics"), ({"cycles": (0, 1)}, "cycles"),
    ({"cycles": (4, 3)}, "cycles"), ({"cycles": (2.5, 3)}, "cycles"), ({"cycles": 3}, "cycles"),
])
def test_bad_arguments_named(kwargs: dict, name: str) -> None:
    t = samples()
    args = {"t": t, "force": np.sin(W * t), "frequency": F, "rho": RHO, "B": B, "KC": 0.5, **kwargs}
    with pytest.raises(ValueError, match=name):
        osc.fourier_fit(**args)


def test_bad_series_rejected() -> None:
    t = samples()
    with pytest.raises(ValueError, match="force"):
        osc.fourier_fit(t, np.zeros(t.size - 1), F, RHO, B, 0.5)
    with pytest.raises(ValueError, match="t must be"):
        osc.fourier_fit(t[::-1], np.zeros(t.size), F, RHO, B, 0.5)
    with pytest.raises(ValueError, match="finite"):
        osc.fourier_fit(t, np.full(t.size, np.nan), F, RHO, B, 0.5)

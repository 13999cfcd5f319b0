// Adaptive time step, Eq. 2.38-2.40.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>

#include "sphlab/core/particles.hpp"

namespace sphlab {

struct TimeStepLimit {
    Real dt = 0.0;
    Real dt_force = 0.0;      // Eq. 2.38
    Real dt_acoustic = 0.0;   // Eq. 2.39
    Real dt_viscous = 0.0;    // C h^2 / nu for laminar viscosity (viscous_time_step_coefficient), else inf
    std::ptrdiff_t max_acceleration_particle = -1;
};

// The coefficient C of the laminar viscosity's limit dt <= C h^2 / nu for an integrator.
// Morris et al. (1997) give C = 0.125: for a scheme as stable for a decaying mode du/dt = -lambda u
// as forward Euler (lambda dt <= 2), as the symplectic one is, it covers lambda up to 16 nu / h^2.
// The Verlet scheme's leapfrog, u^(n+1) = u^(n-1) - 2 lambda dt u^n, amplifies such a mode between
// its Euler steps (one every `interval` steps), so it is stable only for lambda dt below
// verlet_decay_stability(interval) (0.358 for 10 steps): C = 0.125 times that over 2. Without
// it, the Taylor-Green vortex at nx = 1000 on Verlet (dt at 0.125 h^2 / nu) blew up within 70
// steps, while no test caught it (docs/performance.md, "Session 28").
inline Real verlet_decay_stability(int interval) {
    // One cycle maps (u^(n-1), u^n) by the Euler step E, then interval - 1 leapfrog steps L;
    // det E = 0, so the cycle's spectral radius is |trace|.
    auto growth = [interval](Real z) {
        Real m00 = 0.0, m01 = 1.0, m10 = 0.0, m11 = 1.0 - z;  // E
        for (int k = 1; k < interval; ++k) {  // L = [[0, 1], [1, -2z]] times M
            const Real n10 = m00 - 2.0 * z * m10, n11 = m01 - 2.0 * z * m11;
            m00 = m10; m01 = m11; m10 = n10; m11 = n11;
        }
        return std::abs(m00 + m11);
    };
    Real stable = 0.0, step = 1e-3;
    while (stable + step <= 2.0 && growth(stable + step) <= 1.0) stable += step;
    for (int k = 0; k < 30; ++k) {  // bisect the first crossing to round-off
        step *= 0.5;
        if (growth(stable + step) <= 1.0) stable += step;
    }
    return stable;
}

inline Real viscous_time_step_coefficient(bool verlet, int verlet_interval) {
    return verlet ? 0.125 * verlet_decay_stability(verlet_interval) / 2.0 : 0.125;
}

// dt = xi min(dt_1, dt_2) (Eq. 2.40), with dt_1 = min_k sqrt(h/|f_k|) over fluid particles and
// dt_2 = min_k h/(c_s + h max_l u_kl.x_kl/(r^2+eta^2)) over all particles, from the maxima the
// last interaction pass recorded; with laminar viscosity at most viscous_coefficient h^2 / nu.
template <int Dim>
TimeStepLimit compute_time_step(const ParticleSet<Dim>& ps, Real h, Real sound_speed, Real courant, Real nu,
                                Real viscous_coefficient) {
    // Both maxima were taken by the interaction pass.
    const Real max_acc2 = ps.max_fluid_acceleration_squared;
    const Real max_visc = ps.max_viscous_rate;
    TimeStepLimit lim;
    const Real inf = std::numeric_limits<Real>::infinity();
    lim.dt_force = max_acc2 > 0.0 ? std::sqrt(h / std::sqrt(max_acc2)) : inf;
    lim.dt_acoustic = h / (sound_speed + h * max_visc);
    lim.dt_viscous = nu > 0.0 ? viscous_coefficient * h * h / nu : inf;
    lim.dt = std::min(courant * std::min(lim.dt_force, lim.dt_acoustic), lim.dt_viscous);
    if (!(std::isfinite(max_acc2))) lim.dt = std::numeric_limits<Real>::quiet_NaN();
    return lim;
}

// Index of the fluid particle with the largest acceleration (for blow-up reports).
template <int Dim>
std::ptrdiff_t largest_acceleration(const ParticleSet<Dim>& ps) {
    std::ptrdiff_t best = -1;
    Real best_a = -1.0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
        if (!is_fluid(ps.kind[i])) continue;
        const Real a = ps.acceleration[i].squaredNorm();
        if (!(a <= best_a)) { best_a = a; best = static_cast<std::ptrdiff_t>(i); }
    }
    return best;
}

}  // namespace sphlab

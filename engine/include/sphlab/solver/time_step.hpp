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
    Real dt_viscous = 0.0;    // 0.125 h^2 / nu for laminar viscosity (Morris et al. 1997), else inf
    std::ptrdiff_t max_acceleration_particle = -1;
};

// dt = xi min(dt_1, dt_2) (Eq. 2.40), with dt_1 = min_k sqrt(h/|f_k|) over fluid particles and
// dt_2 = min_k h/(c_s + h max_l u_kl.x_kl/(r^2+eta^2)) over all particles, from the maxima the
// last interaction pass recorded.
template <int Dim>
TimeStepLimit compute_time_step(const ParticleSet<Dim>& ps, Real h, Real sound_speed, Real courant, Real nu) {
    // Both maxima were taken by the interaction pass.
    const Real max_acc2 = ps.max_fluid_acceleration_squared;
    const Real max_visc = ps.max_viscous_rate;
    TimeStepLimit lim;
    const Real inf = std::numeric_limits<Real>::infinity();
    lim.dt_force = max_acc2 > 0.0 ? std::sqrt(h / std::sqrt(max_acc2)) : inf;
    lim.dt_acoustic = h / (sound_speed + h * max_visc);
    lim.dt_viscous = nu > 0.0 ? 0.125 * h * h / nu : inf;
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

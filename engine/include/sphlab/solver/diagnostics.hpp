// Integral diagnostics and the blow-up detector.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>

#include "sphlab/core/particles.hpp"

namespace sphlab {

template <int Dim>
struct Diagnostics {
    std::size_t fluid_count = 0;
    Real total_mass = 0.0;                       // kg (fluid)
    Vec<Dim> momentum = Vec<Dim>::Zero();       // kg m/s (fluid)
    Real kinetic_energy = 0.0;                   // J (fluid)
    Real max_density_deviation = 0.0;            // max |rho/rho0 - 1| (fluid)
};

template <int Dim>
Diagnostics<Dim> compute_diagnostics(const ParticleSet<Dim>& ps, Real rho0) {
    Diagnostics<Dim> d;
    // Serial on purpose: a fixed summation order keeps diagnostics bitwise reproducible.
    for (std::size_t i = 0; i < ps.size(); ++i) {
        if (!is_fluid(ps.kind[i])) continue;
        const Real m = ps.mass[i];
        ++d.fluid_count;
        d.total_mass += m;
        d.momentum += m * ps.velocity[i];
        d.kinetic_energy += 0.5 * m * ps.velocity[i].squaredNorm();
        d.max_density_deviation = std::max(d.max_density_deviation, std::abs(ps.density[i] / rho0 - 1.0));
    }
    return d;
}

struct Failure {
    bool failed = false;
    std::ptrdiff_t particle = -1;  // storage index at detection
    std::int64_t particle_id = -1;
    std::string cause;
};

// What the state check of a step's end finds wrong with one particle.
enum class StateFault : int { none = 0, non_finite, density, left_domain };

// The bounds a particle's state must keep: density within max_deviation of rho0, fluid inside the
// non-periodic faces of the domain.
template <int Dim>
struct StateLimits {
    Real rho0 = 1000.0, max_deviation = 0.1;
    Vec<Dim> lower = Vec<Dim>::Zero(), upper = Vec<Dim>::Zero();
    std::array<bool, Dim> periodic{};
};

// Particle i's fault, if any: non-finite state, density beyond the limit, or (fluid) outside the
// domain. Called per particle by the integrator's last loop of a step (Simulation::update_particles),
// so the check costs no pass of its own.
template <int Dim>
StateFault state_fault(const ParticleSet<Dim>& ps, std::ptrdiff_t i, const StateLimits<Dim>& lim) {
    const bool finite = ps.position[i].allFinite() && ps.velocity[i].allFinite() && std::isfinite(ps.density[i]);
    if (!finite) return StateFault::non_finite;
    if (!is_fluid(ps.kind[i])) return StateFault::none;
    if (std::abs(ps.density[i] / lim.rho0 - 1.0) > lim.max_deviation) return StateFault::density;
    for (int a = 0; a < Dim; ++a)
        if (!lim.periodic[a] && (ps.position[i][a] < lim.lower[a] || ps.position[i][a] >= lim.upper[a]))
            return StateFault::left_domain;
    return StateFault::none;
}

// The report on the lowest storage index found faulty (lowest, so that it is reproducible), or
// no failure where first is -1.
template <int Dim>
Failure failure_at(const ParticleSet<Dim>& ps, std::ptrdiff_t first, const StateLimits<Dim>& lim) {
    Failure f;
    if (first < 0) return f;
    f.failed = true;
    f.particle = first;
    f.particle_id = ps.id[first];
    switch (state_fault(ps, first, lim)) {
        case StateFault::non_finite:
            f.cause = "non-finite position, velocity or density (NaN/Inf): the scheme became unstable; reduce the "
                      "Courant number or increase the speed of sound or the viscosity";
            break;
        case StateFault::density:
            f.cause = "density deviation |rho/rho0 - 1| = " + std::to_string(std::abs(ps.density[first] / lim.rho0 - 1.0)) +
                      " exceeds the limit " + std::to_string(lim.max_deviation) +
                      ": the speed of sound is too low for the flow, or particles are compressed against a wall";
            break;
        default:
            f.cause = "fluid particle left the domain: enlarge the domain, close the tank, or check the walls "
                      "(a wall thinner than the kernel support lets particles through)";
    }
    return f;
}

}  // namespace sphlab

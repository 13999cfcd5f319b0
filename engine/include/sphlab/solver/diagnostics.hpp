// Integral diagnostics and the blow-up detector.
#pragma once

#include <algorithm>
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

// The largest distance a particle moved from the start of the step, |x - x_start| (m): with the
// cell list's skin it says when the particles must be sorted again.
template <int Dim>
Real max_step_displacement(const ParticleSet<Dim>& ps) {
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(ps.size());
    Real d2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : d2)
    for (std::ptrdiff_t i = 0; i < n; ++i) d2 = std::max(d2, (ps.position[i] - ps.position_start[i]).squaredNorm());
    return std::sqrt(d2);
}

// Checks every particle for non-finite state, density beyond the limit, or (fluid) leaving the
// non-periodic domain; reports the lowest offending storage index so the report is reproducible.
// Also sets max_displacement to max_step_displacement (one pass for both).
template <int Dim>
Failure check_state(const ParticleSet<Dim>& ps, Real rho0, Real max_deviation, const Vec<Dim>& lower,
                    const Vec<Dim>& upper, const std::array<bool, Dim>& periodic, Real& max_displacement) {
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(ps.size());
    auto bad = [&](std::ptrdiff_t i) -> int {
        const bool finite = ps.position[i].allFinite() && ps.velocity[i].allFinite() && std::isfinite(ps.density[i]);
        if (!finite) return 1;
        if (!is_fluid(ps.kind[i])) return 0;
        if (std::abs(ps.density[i] / rho0 - 1.0) > max_deviation) return 2;
        for (int a = 0; a < Dim; ++a)
            if (!periodic[a] && (ps.position[i][a] < lower[a] || ps.position[i][a] >= upper[a])) return 3;
        return 0;
    };
    std::ptrdiff_t first = n;
    Real d2 = 0.0;
#pragma omp parallel for schedule(static) reduction(min : first) reduction(max : d2)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        if (i < first && bad(i)) first = i;
        d2 = std::max(d2, (ps.position[i] - ps.position_start[i]).squaredNorm());
    }
    max_displacement = std::sqrt(d2);
    Failure f;
    if (first == n) return f;
    f.failed = true;
    f.particle = first;
    f.particle_id = ps.id[first];
    switch (bad(first)) {
        case 1:
            f.cause = "non-finite position, velocity or density (NaN/Inf): the scheme became unstable; reduce the "
                      "Courant number or increase the speed of sound or the viscosity";
            break;
        case 2:
            f.cause = "density deviation |rho/rho0 - 1| = " + std::to_string(std::abs(ps.density[first] / rho0 - 1.0)) +
                      " exceeds the limit " + std::to_string(max_deviation) +
                      ": the speed of sound is too low for the flow, or particles are compressed against a wall";
            break;
        default:
            f.cause = "fluid particle left the domain: enlarge the domain, close the tank, or check the walls "
                      "(a wall thinner than the kernel support lets particles through)";
    }
    return f;
}

}  // namespace sphlab

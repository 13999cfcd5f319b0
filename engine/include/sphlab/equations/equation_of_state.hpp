// Tait equation of state, Eq. 2.28-2.29.
#pragma once

#include <cmath>

#include "sphlab/core/types.hpp"

namespace sphlab {

struct TaitEOS {
    Real rho0 = 1000.0;
    Real gamma = 7.0;
    Real B = 0.0;  // phi = rho0 c_s^2 / gamma (Eq. 2.29)
    Real background = 0.0;

    TaitEOS() = default;
    TaitEOS(Real reference_density, Real gamma_, Real sound_speed, Real background_pressure)
        : rho0(reference_density), gamma(gamma_), B(reference_density * sound_speed * sound_speed / gamma_),
          background(background_pressure) {}

    // P = phi ((rho/rho0)^gamma - 1)  (Eq. 2.28)
    Real pressure(Real rho) const {
        const Real k = rho / rho0;
        if (gamma == 7.0) {  // the usual case, without std::pow
            const Real k2 = k * k, k3 = k2 * k;
            return B * (k3 * k3 * k - 1.0) + background;
        }
        return B * (std::pow(k, gamma) - 1.0) + background;
    }

    // Inverse of Eq. 2.28, for hydrostatic initialisation.
    Real density(Real p) const { return rho0 * std::pow((p - background) / B + 1.0, 1.0 / gamma); }
};

}  // namespace sphlab

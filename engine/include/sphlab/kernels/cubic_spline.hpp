// Cubic B-spline kernel (Monaghan and Lattanzio 1985), support radius 2h.
#pragma once

#include <cmath>

#include "sphlab/core/types.hpp"

namespace sphlab {

template <int Dim>
struct CubicSpline {
    static constexpr const char* name = "cubic_spline";
    Real h = 1.0;
    Real sigma = 0.0;  // 10/(7 pi h^2) in 2-D, 1/(pi h^3) in 3-D
    Real inv_h = 1.0;

    explicit CubicSpline(Real smoothing_length = 1.0) : h(smoothing_length) {
        inv_h = 1.0 / h;
        sigma = (Dim == 2) ? 10.0 / (7.0 * M_PI * h * h) : 1.0 / (M_PI * h * h * h);
    }

    Real support() const { return 2.0 * h; }

    Real value(Real r) const {
        const Real q = r * inv_h;
        if (q >= 2.0) return 0.0;
        if (q < 1.0) return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
        const Real t = 2.0 - q;
        return sigma * 0.25 * t * t * t;
    }

    // (dW/dr) / r; finite at r = 0 (-3 sigma / h^2).
    Real gradient_factor(Real r) const {
        const Real q = r * inv_h;
        const Real s = sigma * inv_h * inv_h;
        if (q < 1.0) return s * (-3.0 + 2.25 * q);
        const Real t = 2.0 - q;
        return -0.75 * s * t * t / q;
    }
};

}  // namespace sphlab

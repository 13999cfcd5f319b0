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

    // T: Real, or float in the pair-term build variant (half_pair_batch.hpp).
    template <class T>
    T value(T r) const {
        const T q = r * T(inv_h);
        if (q >= T(2)) return T(0);
        if (q < T(1)) return T(sigma) * (T(1) - T(1.5) * q * q + T(0.75) * q * q * q);
        const T t = T(2) - q;
        return T(sigma) * T(0.25) * t * t * t;
    }
    // (dW/dr) / r; finite at r = 0 (-3 sigma / h^2).
    template <class T>
    T gradient_factor(T r) const {
        const T q = r * T(inv_h);
        const T s = T(sigma) * T(inv_h) * T(inv_h);
        if (q < T(1)) return s * (T(-3) + T(2.25) * q);
        const T t = T(2) - q;
        return T(-0.75) * s * t * t / q;
    }
};

}  // namespace sphlab

// Wendland C2 ("quintic") kernel, Eq. 2.13, support radius 2h.
#pragma once

#include <cmath>

#include "sphlab/core/types.hpp"

namespace sphlab {

template <int Dim>
struct WendlandC2 {
    static constexpr const char* name = "wendland";
    Real h = 1.0;
    Real sigma = 0.0;      // normalisation (Eq. 2.8): 7/(4 pi h^2) in 2-D, 21/(16 pi h^3) in 3-D
    Real inv_h = 1.0;
    Real grad_scale = 0.0;  // -5 sigma / h^2

    explicit WendlandC2(Real smoothing_length = 1.0) : h(smoothing_length) {
        inv_h = 1.0 / h;
        sigma = (Dim == 2) ? 7.0 / (4.0 * M_PI * h * h) : 21.0 / (16.0 * M_PI * h * h * h);
        grad_scale = -5.0 * sigma * inv_h * inv_h;
    }

    Real support() const { return 2.0 * h; }

    // W(r) = sigma (1 + 2q)(1 - q/2)^4, q = r/h  (Eq. 2.13). T: Real, or float in the pair-term
    // build variant (half_pair_batch.hpp).
    template <class T>
    T value(T r) const {
        const T q = r * T(inv_h);
        if (q >= T(2)) return T(0);
        const T t = T(1) - T(0.5) * q;
        const T t2 = t * t;
        return T(sigma) * (T(1) + T(2) * q) * t2 * t2;
    }
    // (dW/dr) / r, so that grad_k W_kl = x_kl * gradient_factor(r). Valid for r < 2h only.
    template <class T>
    T gradient_factor(T r) const {
        const T t = T(1) - T(0.5) * r * T(inv_h);
        return T(grad_scale) * t * t * t;
    }
};

}  // namespace sphlab

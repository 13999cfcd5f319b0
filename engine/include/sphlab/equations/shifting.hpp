// Particle shifting (Lind et al. 2012, in the form of Skillen et al. 2013 used by DualSPHysics).
#pragma once

#include "sphlab/core/types.hpp"

namespace sphlab {

// delta r_k = -A h |u_k| dt grad C_k, with grad C_k = sum_l (m_l/rho_l) grad_k W_kl. Particles
// whose position divergence sum_l -(m_l/rho_l) x_kl . grad_k W_kl (= Dim inside the fluid) falls
// below the threshold are at the free surface and are not shifted, so the surface does not diffuse.
template <int Dim>
inline Vec<Dim> shifting_displacement(Real coefficient, Real h, const Vec<Dim>& u, Real dt, const Vec<Dim>& grad_c,
                                      Real divergence, Real surface_threshold) {
    if (divergence < surface_threshold) return Vec<Dim>::Zero();
    return (-coefficient * h * u.norm() * dt) * grad_c;
}

// The anti-clumping weight of a neighbour in grad C: 1 + R (W_kl / W(dx))^4 (Sun et al. 2017),
// which grows for neighbours closer than the particle spacing; R = 0 gives Skillen's grad C.
template <class T>
inline T anticlump_weight(T w_over_w_dx, T anticlump) {
    const T w2 = w_over_w_dx * w_over_w_dx;
    return T(1) + anticlump * w2 * w2;
}

}  // namespace sphlab

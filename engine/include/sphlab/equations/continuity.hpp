// Continuity equation terms: Eq. 2.17 and the delta-SPH density diffusion of Eq. 2.37.
#pragma once

#include "sphlab/core/types.hpp"

namespace sphlab {

// m_l u_kl . grad_k W_kl  (Eq. 2.17)
template <int Dim>
inline Real continuity_rate(Real m_l, const Vec<Dim>& u_kl, const Vec<Dim>& grad_w) {
    return m_l * u_kl.dot(grad_w);
}

// 2 delta h c_s m_l (rho_k/rho_l - 1) x_kl . grad_k W_kl / (|x_kl|^2 + eta^2)  (Eq. 2.37, Molteni and
// Colagrossi 2009). two_delta_h_c = 2 delta h c_s. Diffuses density between fluid particles only.
inline Real density_diffusion_rate(Real two_delta_h_c, Real m_l, Real rho_k, Real rho_l, Real x_dot_grad_w,
                                   Real r2, Real eta2) {
    return two_delta_h_c * m_l * (rho_k / rho_l - 1.0) * x_dot_grad_w / (r2 + eta2);
}

}  // namespace sphlab

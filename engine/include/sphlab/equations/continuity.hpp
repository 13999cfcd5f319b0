// Continuity equation terms: Eq. 2.17 and the delta-SPH density diffusion of Eq. 2.37.
#pragma once

#include "sphlab/core/types.hpp"

namespace sphlab {

// m_l u_kl . grad_k W_kl  (Eq. 2.17)
template <int Dim>
inline Real continuity_rate(Real m_l, const Vec<Dim>& u_kl, const Vec<Dim>& grad_w) {
    return m_l * u_kl.dot(grad_w);
}

// 2 delta h c_s m_l ((rho_k - rho_l) - drho_hyd) / rho_l x_kl . grad_k W_kl / (|x_kl|^2 + eta^2).
// With drho_hyd = 0 this is Eq. 2.37 (Molteni and Colagrossi 2009); with the hydrostatic density
// difference drho_hyd = rho0 g . x_kl / c_s^2 it is Fourtakas et al. (2019), which does not
// diffuse the hydrostatic stratification. two_delta_h_c = 2 delta h c_s. Fluid pairs only.
// T as in momentum.hpp; the caller passes rho_kl = rho_k - rho_l (formed in Real: it is a small
// difference of large numbers) and the pair's reciprocals 1 / rho_l and 1 / (|x_kl|^2 + eta^2).
template <class T>
inline T density_diffusion_rate(T two_delta_h_c, T m_l, T rho_kl, T drho_hyd, T inv_rho_l, T x_dot_grad_w,
                                T inv_r2_eta2) {
    return two_delta_h_c * m_l * (rho_kl - drho_hyd) * inv_rho_l * x_dot_grad_w * inv_r2_eta2;
}

}  // namespace sphlab

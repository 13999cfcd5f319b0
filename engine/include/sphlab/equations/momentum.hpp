// Momentum equation terms: pressure (Eq. 2.26), artificial viscosity (Eq. 2.36), laminar
// viscosity (Eq. 2.46). Each returns the scalar that multiplies grad_k W_kl (or u_kl).
#pragma once

#include "sphlab/core/types.hpp"

namespace sphlab {

// -m_l (P_k/rho_k^2 + P_l/rho_l^2)  (Eq. 2.26)
inline Real pressure_term(Real m_l, Real p_over_rho2_k, Real p_over_rho2_l) {
    return -m_l * (p_over_rho2_k + p_over_rho2_l);
}

// -m_l T_kl with T_kl = -alpha c mu_kl / rho_bar for approaching pairs, beta = 0  (Eq. 2.36)
inline Real artificial_viscosity_term(Real alpha_c_h, Real m_l, Real rho_k, Real rho_l, Real u_dot_x, Real r2,
                                      Real eta2) {
    if (u_dot_x >= 0.0) return 0.0;
    const Real mu_over_h = u_dot_x / (r2 + eta2);  // mu_kl / h
    return m_l * alpha_c_h * mu_over_h * 2.0 / (rho_k + rho_l);
}

// m_l 4 nu x_kl . grad_k W_kl / ((rho_k + rho_l)(|x_kl|^2 + eta^2)), multiplies u_kl  (Eq. 2.46,
// nu = mu / rho0 as in the thesis)
inline Real laminar_viscosity_term(Real four_nu, Real m_l, Real rho_k, Real rho_l, Real x_dot_grad_w, Real r2,
                                   Real eta2) {
    return four_nu * m_l * x_dot_grad_w / ((rho_k + rho_l) * (r2 + eta2));
}

}  // namespace sphlab

// Momentum equation terms: pressure (Eq. 2.26), artificial viscosity (Eq. 2.36), laminar
// viscosity (Eq. 2.46). Each returns the scalar that multiplies grad_k W_kl (or u_kl).
// T is the arithmetic's type (Real, or float in the pair-term build variant). The reciprocals a
// pair's terms share are taken once per pair by the caller (a division costs several
// multiplications in the vectorised pair loop): inv_r2_eta2 = 1 / (|x_kl|^2 + eta^2),
// inv_rho_sum = 1 / (rho_k + rho_l).
#pragma once

#include "sphlab/core/types.hpp"

namespace sphlab {

// -m_l (P_k/rho_k^2 + P_l/rho_l^2)  (Eq. 2.26)
template <class T>
inline T pressure_term(T m_l, T p_over_rho2_k, T p_over_rho2_l) {
    return -m_l * (p_over_rho2_k + p_over_rho2_l);
}

// -m_l T_kl with T_kl = -alpha c mu_kl / rho_bar, rho_bar = (rho_k + rho_l) / 2, for approaching
// pairs, beta = 0  (Eq. 2.36)
template <class T>
inline T artificial_viscosity_term(T alpha_c_h, T m_l, T inv_rho_sum, T u_dot_x, T inv_r2_eta2) {
    if (u_dot_x >= T(0)) return T(0);
    const T mu_over_h = u_dot_x * inv_r2_eta2;  // mu_kl / h
    return m_l * alpha_c_h * mu_over_h * T(2) * inv_rho_sum;
}

// m_l 4 nu x_kl . grad_k W_kl / ((rho_k + rho_l)(|x_kl|^2 + eta^2)), multiplies u_kl  (Eq. 2.46,
// nu = mu / rho0 as in the thesis)
template <class T>
inline T laminar_viscosity_term(T four_nu, T m_l, T inv_rho_sum, T x_dot_grad_w, T inv_r2_eta2) {
    return four_nu * m_l * x_dot_grad_w * inv_rho_sum * inv_r2_eta2;
}

}  // namespace sphlab

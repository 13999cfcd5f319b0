// Sub-particle-scale (SPS) turbulence closure, the third sum of Eq. 2.47 (Sec. 2.4.2; Lo and Shao
// 2002, Dalrymple and Rogers 2006): a Smagorinsky eddy viscosity nu_t = (C_s dx)^2 |S| for the
// deviatoric part and Yoshizawa's isotropic part with the Blin coefficient C_I,
//   tau*/rho = 2 nu_t (S - tr(S) I / 3) - (2/3) C_I dx^2 |S|^2 I,   |S| = sqrt(2 S:S),
// with S the strain rate of the SPH velocity gradient.
#pragma once

#include <cmath>

#include "sphlab/core/types.hpp"

namespace sphlab {

template <int Dim>
using Tensor = Eigen::Matrix<Real, Dim, Dim>;

// Symmetric-tensor component order: (xx, zz, xz) in 2-D, (xx, yy, zz, xy, xz, yz) in 3-D.
template <int Dim>
inline Tensor<Dim> full_tensor(const SymTensor<Dim>& s) {
    Tensor<Dim> t;
    if constexpr (Dim == 2) {
        t << s[0], s[2], s[2], s[1];
    } else {
        t << s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2];
    }
    return t;
}

template <int Dim>
inline SymTensor<Dim> symmetric_part(const Tensor<Dim>& g) {
    SymTensor<Dim> s;
    if constexpr (Dim == 2) {
        s << g(0, 0), g(1, 1), 0.5 * (g(0, 1) + g(1, 0));
    } else {
        s << g(0, 0), g(1, 1), g(2, 2), 0.5 * (g(0, 1) + g(1, 0)), 0.5 * (g(0, 2) + g(2, 0)),
            0.5 * (g(1, 2) + g(2, 1));
    }
    return s;
}

// The pair's contribution to the velocity gradient G_ab = du_a/dx_b at k:
// -V_l u_kl (x) grad_k W_kl (the SPH gradient of u_l - u_k).
template <int Dim>
inline Tensor<Dim> velocity_gradient_term(Real volume_l, const Vec<Dim>& u_kl, const Vec<Dim>& grad_w) {
    return -volume_l * u_kl * grad_w.transpose();
}

// Whether component c (SymTensor order) of a symmetric tensor changes sign under the reflection
// of `axis`, R t R: the off-diagonal components with exactly one index on that axis.
template <int Dim>
constexpr bool flips_under_reflection(int c, int axis) {
    if (c < Dim) return false;
    if constexpr (Dim == 2) {
        return true;  // xz: one index on either axis
    } else {
        const int a = c == 3 ? 0 : c == 4 ? 0 : 1, b = c == 3 ? 1 : 2;  // xy, xz, yz
        return (a == axis) != (b == axis);
    }
}

// R t R for the reflection R of `axis` (a mirror image's stress across a symmetry plane).
template <int Dim>
inline SymTensor<Dim> reflected(SymTensor<Dim> t, int axis) {
    for (int c = Dim; c < t.size(); ++c)
        if (flips_under_reflection<Dim>(c, axis)) t[c] = -t[c];
    return t;
}

// tau*_k / rho_k^2 from the strain rate at k (the quantity the momentum sum of Eq. 2.47 pairs
// up). smagorinsky_dx2 = (C_s dx)^2, blin_dx2 = (2/3) C_I dx^2.
template <int Dim>
inline SymTensor<Dim> sps_stress_of_strain(const SymTensor<Dim>& s, Real smagorinsky_dx2, Real blin_dx2, Real rho_k) {
    Real s_dot_s = 0.0;  // S:S, off-diagonal components counted twice
    for (int a = 0; a < Dim; ++a) s_dot_s += s[a] * s[a];
    for (int a = Dim; a < s.size(); ++a) s_dot_s += 2.0 * s[a] * s[a];
    const Real s2 = 2.0 * s_dot_s;                 // |S|^2
    const Real nu_t = smagorinsky_dx2 * std::sqrt(s2);
    Real trace = 0.0;
    for (int a = 0; a < Dim; ++a) trace += s[a];
    SymTensor<Dim> tau = 2.0 * nu_t * s;
    for (int a = 0; a < Dim; ++a) tau[a] -= (2.0 / 3.0) * nu_t * trace + blin_dx2 * s2;
    return tau / rho_k;
}

// The same from the velocity gradient at k.
template <int Dim>
inline SymTensor<Dim> sps_stress(const Tensor<Dim>& velocity_gradient, Real smagorinsky_dx2, Real blin_dx2, Real rho_k) {
    return sps_stress_of_strain<Dim>(symmetric_part<Dim>(velocity_gradient), smagorinsky_dx2, blin_dx2, rho_k);
}

// m_l (tau*_k/rho_k^2 + tau*_l/rho_l^2) . grad_k W_kl  (third sum of Eq. 2.47)
template <int Dim>
inline Vec<Dim> sps_term(Real m_l, const SymTensor<Dim>& t_k, const SymTensor<Dim>& t_l, const Vec<Dim>& grad_w) {
    return m_l * (full_tensor<Dim>(t_k + t_l) * grad_w);
}

}  // namespace sphlab

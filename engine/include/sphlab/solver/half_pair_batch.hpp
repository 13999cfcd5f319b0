// The pair terms of the half-pair loop (interaction_half_pairs.hpp), evaluated for a batch of
// neighbours of one particle i at once: a pass over i's listed candidates (half_pair_list.hpp)
// collects the neighbours (index j, minimum-image x_ij, r^2) into the batch's arrays, and
// evaluate() computes every pair's terms in one loop the compiler vectorises (`omp simd`: the
// neighbours' fields are gathered, 2 pairs per SSE2 register, 4 per AVX2 one), before the sums
// are added in pair order.
// Each pair's arithmetic does not depend on the vector width (no fused multiply-adds), so the
// results are the same bitwise on either instruction set (checked by the tests). The reciprocals
// the terms share are taken once per pair (measured 4 % faster than dividing in every term).
// SPHLAB_PAIR_FLOAT=1 (benchmark variant, python -m sphlab.bench_levers) evaluates the pair terms
// in single precision (twice the pairs per register): positions and the state stay double, and
// the differences x_ij, u_ij and rho_i - rho_j are formed in double before they are rounded.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "sphlab/core/vector_isa.hpp"
#include "sphlab/equations/continuity.hpp"
#include "sphlab/equations/momentum.hpp"
#include "sphlab/equations/shifting.hpp"
#include "sphlab/equations/sps.hpp"
#include "sphlab/solver/features.hpp"
#include "sphlab/solver/interaction.hpp"

#ifndef SPHLAB_PAIR_FLOAT
#define SPHLAB_PAIR_FLOAT 0
#endif

namespace sphlab {

// The arithmetic type of the batch's pair terms (double unless the build variant says float).
using PairReal = std::conditional_t<SPHLAB_PAIR_FLOAT != 0, float, Real>;

// What the pair terms read of particle i.
template <int Dim>
struct PairOrigin {
    Vec<Dim> velocity;
    Real density, inv_density, mass, p_over_rho2, volume;
    SymTensor<Dim> sps_stress = SymTensor<Dim>::Zero();  // tau*/rho^2 of the SPS closure (read with it only)
    bool fluid, force, diffuse;
};

// The fields the pair terms read of the neighbours j (raw arrays, so that they can be gathered).
template <int Dim>
struct PairFields {
    const Real* velocity;  // Dim per particle
    const Real* density;
    const Real* mass;
    const Real* p_over_rho2;
    const std::uint8_t* kind;
    const Real* sps_stress;  // SymTensor<Dim> per particle (SPS only)
};

template <int Dim, class Kernel, class F>
struct HalfPairBatch {
    using P = PairReal;
    static constexpr int capacity = 64;
    static constexpr bool sps = F::viscosity == ViscosityType::laminar_sps;
    static constexpr int strain_components = sps ? Dim * (Dim + 1) / 2 : 1;  // SymTensor order
    // The neighbour index as wide as the pair terms' type: GCC sizes the vector loop by its
    // narrowest type, and 32-bit indices made it run 8 double pairs per iteration (two AVX2
    // registers each), leaving the last 4 of a batch to a half-width remainder loop.
    using Index = std::conditional_t<sizeof(P) == 8, std::int64_t, std::int32_t>;
    int size = 0;
    // Filled by the scan.
    alignas(64) Index j[capacity];
    alignas(64) P dx[Dim][capacity];
    alignas(64) P r2[capacity];
    // Filled by evaluate(), per pair: the terms i receives and those j receives.
    alignas(64) P acc_i[Dim][capacity], acc_j[Dim][capacity];  // m_j f and m_i f (acc_j is subtracted)
    alignas(64) P drho_i[capacity], drho_j[capacity];          // continuity, Eq. 2.17
    alignas(64) P diffusion_i[capacity], diffusion_j[capacity];  // Eq. 2.37
    alignas(64) P rate[capacity];                               // u.x / (r^2 + eta^2), for the time step
    alignas(64) P grad_c_i[Dim][capacity], grad_c_j[Dim][capacity], div_i[capacity], div_j[capacity];
    // SPS: each end's share of its strain rate S = (G + G^T) / 2, the symmetric part of
    // velocity_gradient_term (sps.hpp; all the closure reads of G): V_j s_ij and V_i s_ij.
    alignas(64) P strain_i[strain_components][capacity], strain_j[strain_components][capacity];

    // Adds the listed candidates c.j[q ..] of a point at x (half_pair_list.hpp, whose kinds are
    // already filtered) that lie within the support, in order, until the batch is full; returns
    // the first q not examined (c.count unless the batch filled up first). points: the
    // positions, Dim per point. x_iq and r^2 as the cell scan computes them (x + shift - x_j).
    template <class List>
    std::uint32_t collect(const Real* points, const typename List::Candidates& c, std::uint32_t q, const Vec<Dim>& x,
                          Real support2, const List& list) {
        const Vec<Dim> x_unshifted = x + Vec<Dim>::Zero();
        for (; q < c.count && size < capacity; ++q) {
            const std::uint32_t jj = c.j[q];
            const Vec<Dim> xs = c.shift ? Vec<Dim>(x + list.shift_vector(c.shift[q])) : x_unshifted;
            const Vec<Dim> x_iq = xs - Eigen::Map<const Vec<Dim>>(points + Dim * static_cast<std::size_t>(jj));
            const Real rr = x_iq.squaredNorm();
            if (rr < support2) add(jj, x_iq, rr);
        }
        return q;
    }

    // The terms of every pair in the batch (no sums: those follow in pair order).
    void evaluate(const Kernel& kernel, const PairConstants& pc, const InteractionParams<Dim>& prm,
                  const PairOrigin<Dim>& o, const PairFields<Dim>& nb) {
        // The loop runs over a whole number of the widest vectors: a batch of one point's half
        // pairs is short (about 10 in 2-D), and the remainder a vector loop leaves to scalar code
        // took a third of the pair terms' time. The lanes beyond size repeat pair 0 (a real
        // neighbour, so every term stays finite) and their results are never read.
        const int n = padded_size();
        for (int k = size; k < n; ++k) {
            j[k] = j[0];
            for (int d = 0; d < Dim; ++d) dx[d][k] = dx[d][0];
            r2[k] = r2[0];
        }
        constexpr int z = Dim - 1;  // the third component (read only in 3-D)
        // Loop invariants in the pair terms' type.
        const P eta2 = P(pc.eta2), two_delta_h_c = P(pc.two_delta_h_c), alpha_c_h = P(pc.alpha_c_h),
                four_nu = P(pc.four_nu), inv_w_dx = P(pc.inv_w_dx), anticlump = P(prm.shifting_anticlump);
        const P m_i = P(o.mass), rho_i = P(o.density), inv_rho_i = P(o.inv_density), pr2_i = P(o.p_over_rho2),
                vol_i = P(o.volume);
        const Real* hg = prm.hydrostatic_density_gradient.data();
        const P hg0 = P(hg[0]), hg1 = P(hg[1]), hg2 = P(Dim == 3 ? hg[z] : 0.0);
        // (Components as named scalars, not small arrays: arrays private to an `omp simd` loop
        // would go through memory and keep GCC from vectorising it.)
#pragma omp simd
        for (int k = 0; k < n; ++k) {
            const Index jj = j[k];
            const P rr = r2[k];
            const P gf = kernel.gradient_factor(std::sqrt(rr));
            const P x0 = dx[0][k], x1 = dx[1][k], x2 = Dim == 3 ? dx[z][k] : P(0);
            const P g0 = x0 * gf, g1 = x1 * gf, g2 = x2 * gf;  // grad_i W_ij = -grad_j W_ji
            const Index vj = Dim * jj;
            const P u0 = P(o.velocity[0] - nb.velocity[vj]), u1 = P(o.velocity[1] - nb.velocity[vj + 1]),
                    u2 = Dim == 3 ? P(o.velocity[z] - nb.velocity[vj + z]) : P(0);
            const Real rho_j_state = nb.density[jj];
            const P rho_j = P(rho_j_state), m_j = P(nb.mass[jj]);
            const P u_dot_x = dot(u0, u1, u2, x0, x1, x2), u_dot_g = dot(u0, u1, u2, g0, g1, g2);
            const P inv_r2_eta2 = P(1) / (rr + eta2);
            [[maybe_unused]] P inv_rho_j = P(0);
            if constexpr (F::density_diffusion || F::shifting || sps) inv_rho_j = P(1) / rho_j;
            // Eq. 2.17 from both ends: u_ji . grad_j W_ji = u_ij . grad_i W_ij.
            drho_i[k] = m_j * u_dot_g;
            drho_j[k] = m_i * u_dot_g;
            rate[k] = u_dot_x * inv_r2_eta2;
            if constexpr (F::density_diffusion) {  // Eq. 2.37; x_ji . grad_j W_ji = x_ij . grad_i W_ij
                const P x_dot_g = dot(x0, x1, x2, g0, g1, g2);
                const P hyd = dot(hg0, hg1, hg2, x0, x1, x2);
                const P rho_ij = P(o.density - rho_j_state);
                diffusion_i[k] = density_diffusion_rate(two_delta_h_c, m_j, rho_ij, hyd, inv_rho_j, x_dot_g, inv_r2_eta2);
                diffusion_j[k] = density_diffusion_rate(two_delta_h_c, m_i, -rho_ij, -hyd, inv_rho_i, x_dot_g, inv_r2_eta2);
            }
            // Eq. 2.26 and 2.36 per unit neighbour mass: symmetric in i and j.
            P s = pressure_term(P(1), pr2_i, P(nb.p_over_rho2[jj]));
            [[maybe_unused]] P inv_rho_sum = P(0);
            if constexpr (F::viscosity != ViscosityType::none) inv_rho_sum = P(1) / (rho_i + rho_j);
            if constexpr (F::viscosity == ViscosityType::artificial)
                s += artificial_viscosity_term(alpha_c_h, P(1), inv_rho_sum, u_dot_x, inv_r2_eta2);
            P f0 = s * g0, f1 = s * g1, f2 = s * g2;
            if constexpr (F::viscosity == ViscosityType::laminar || sps) {  // Eq. 2.46, symmetric likewise
                const P lam = laminar_viscosity_term(four_nu, P(1), inv_rho_sum, dot(x0, x1, x2, g0, g1, g2), inv_r2_eta2);
                f0 += lam * u0;
                f1 += lam * u1;
                f2 += lam * u2;
            }
            if constexpr (sps) {  // Eq. 2.47's third sum, (tau_i/rho_i^2 + tau_j/rho_j^2) . grad_i W_ij: symmetric
                const Index sj = strain_components * jj;
                P t[strain_components];
                for (int c = 0; c < strain_components; ++c) t[c] = P(o.sps_stress[c] + nb.sps_stress[sj + c]);
                if constexpr (Dim == 2) {  // (xx, zz, xz)
                    f0 += t[0] * g0 + t[2] * g1;
                    f1 += t[2] * g0 + t[1] * g1;
                } else {  // (xx, yy, zz, xy, xz, yz)
                    f0 += t[0] * g0 + t[3] * g1 + t[4] * g2;
                    f1 += t[3] * g0 + t[1] * g1 + t[5] * g2;
                    f2 += t[4] * g0 + t[5] * g1 + t[2] * g2;
                }
                // The strain rate's share, -V sym(u_ij (x) grad_i W_ij), the same from both ends.
                const P vol_j = m_j * inv_rho_j;
                P st[strain_components];
                st[0] = -(u0 * g0);
                if constexpr (Dim == 2) {
                    st[1] = -(u1 * g1);
                    st[2] = -(P(0.5) * (u0 * g1 + u1 * g0));
                } else {
                    st[1] = -(u1 * g1);
                    st[2] = -(u2 * g2);
                    st[3] = -(P(0.5) * (u0 * g1 + u1 * g0));
                    st[4] = -(P(0.5) * (u0 * g2 + u2 * g0));
                    st[5] = -(P(0.5) * (u1 * g2 + u2 * g1));
                }
                for (int c = 0; c < strain_components; ++c) {
                    strain_i[c][k] = vol_j * st[c];
                    strain_j[c][k] = vol_i * st[c];
                }
            }
            acc_i[0][k] = m_j * f0;
            acc_i[1][k] = m_j * f1;
            acc_j[0][k] = m_i * f0;
            acc_j[1][k] = m_i * f1;
            if constexpr (Dim == 3) {
                acc_i[z][k] = m_j * f2;
                acc_j[z][k] = m_i * f2;
            }
            if constexpr (F::shifting) {  // Skillen et al. (2013), Sun et al. (2017): see interaction.hpp
                const P clump = anticlump_weight(kernel.value(std::sqrt(rr)) * inv_w_dx, anticlump);
                const P x_dot_g = dot(x0, x1, x2, g0, g1, g2);
                const P vol_j = m_j * inv_rho_j;
                grad_c_i[0][k] = (vol_j * clump) * g0;
                grad_c_i[1][k] = (vol_j * clump) * g1;
                grad_c_j[0][k] = vol_i * clump * g0;
                grad_c_j[1][k] = vol_i * clump * g1;
                if constexpr (Dim == 3) {
                    grad_c_i[z][k] = (vol_j * clump) * g2;
                    grad_c_j[z][k] = vol_i * clump * g2;
                }
                div_i[k] = vol_j * x_dot_g;
                div_j[k] = vol_i * x_dot_g;
            }
        }
    }

    // The pairs one AVX2 register holds.
    static constexpr int lanes = 32 / static_cast<int>(sizeof(P));

    // size rounded up to a multiple of lanes.
    int padded_size() const {
        static_assert(capacity % lanes == 0);
        return (size + lanes - 1) / lanes * lanes;
    }

private:
    void add(std::uint32_t index, const Vec<Dim>& x_iq, Real r_squared) {
        j[size] = static_cast<Index>(index);
        for (int d = 0; d < Dim; ++d) dx[d][size] = P(x_iq[d]);
        r2[size] = P(r_squared);
        ++size;
    }

    // a . b summed in the order of Eigen's dot product on Vec<Dim> (the third terms only in 3-D).
    static P dot(P a0, P a1, P a2, P b0, P b1, P b2) {
        P s = a0 * b0 + a1 * b1;
        if constexpr (Dim == 3) s += a2 * b2;
        return s;
    }
};

}  // namespace sphlab

// The pair terms of the half-pair loop (interaction_half_pairs.hpp), evaluated for a batch of
// neighbours of one particle i at once: a pass over i's listed candidates (half_pair_list.hpp)
// collects the neighbours (index j, minimum-image x_ij, r^2) into the batch's arrays, and
// evaluate() computes every pair's terms in one loop the compiler vectorises (`omp simd`: the
// neighbours' fields are gathered, 2 pairs per SSE2 register, 4 per AVX2 one), before the sums
// are added in pair order.
// Each pair's arithmetic is that of the one-pair form, term by term, in the same order, so the
// results do not depend on the vector width (checked bitwise by the tests).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "sphlab/core/vector_isa.hpp"
#include "sphlab/equations/continuity.hpp"
#include "sphlab/equations/momentum.hpp"
#include "sphlab/equations/shifting.hpp"
#include "sphlab/solver/features.hpp"
#include "sphlab/solver/interaction.hpp"

namespace sphlab {

// What the pair terms read of particle i.
template <int Dim>
struct PairOrigin {
    Vec<Dim> velocity;
    Real density, mass, p_over_rho2, volume;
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
};

template <int Dim, class Kernel, class F>
struct HalfPairBatch {
    static constexpr int capacity = 64;
    int size = 0;
    // Filled by the scan.
    alignas(64) std::int32_t j[capacity];
    alignas(64) Real dx[Dim][capacity];
    alignas(64) Real r2[capacity];
    // Filled by evaluate(), per pair: the terms i receives and those j receives.
    alignas(64) Real acc_i[Dim][capacity], acc_j[Dim][capacity];  // m_j f and m_i f (acc_j is subtracted)
    alignas(64) Real drho_i[capacity], drho_j[capacity];          // continuity, Eq. 2.17
    alignas(64) Real diffusion_i[capacity], diffusion_j[capacity];  // Eq. 2.37
    alignas(64) Real rate[capacity];                               // u.x / (r^2 + eta^2), for the time step
    alignas(64) Real grad_c_i[Dim][capacity], grad_c_j[Dim][capacity], div_i[capacity], div_j[capacity];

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
        const int n = size;
        constexpr int z = Dim - 1;  // the third component (read only in 3-D)
        // (Components as named scalars, not small arrays: arrays private to an `omp simd` loop
        // would go through memory and keep GCC from vectorising it.)
#pragma omp simd
        for (int k = 0; k < n; ++k) {
            const std::int32_t jj = j[k];
            const Real rr = r2[k];
            const Real gf = kernel.gradient_factor(std::sqrt(rr));
            const Real x0 = dx[0][k], x1 = dx[1][k], x2 = Dim == 3 ? dx[z][k] : 0.0;
            const Real g0 = x0 * gf, g1 = x1 * gf, g2 = x2 * gf;  // grad_i W_ij = -grad_j W_ji
            const std::int32_t vj = Dim * jj;
            const Real u0 = o.velocity[0] - nb.velocity[vj], u1 = o.velocity[1] - nb.velocity[vj + 1],
                       u2 = Dim == 3 ? o.velocity[z] - nb.velocity[vj + z] : 0.0;
            const Real rho_j = nb.density[jj], m_j = nb.mass[jj];
            const Real u_dot_x = dot(u0, u1, u2, x0, x1, x2), u_dot_g = dot(u0, u1, u2, g0, g1, g2);
            // Eq. 2.17 from both ends: u_ji . grad_j W_ji = u_ij . grad_i W_ij.
            drho_i[k] = m_j * u_dot_g;
            drho_j[k] = o.mass * u_dot_g;
            rate[k] = u_dot_x / (rr + pc.eta2);
            if constexpr (F::density_diffusion) {  // Eq. 2.37; x_ji . grad_j W_ji = x_ij . grad_i W_ij
                const Real* hg = prm.hydrostatic_density_gradient.data();
                const Real x_dot_g = dot(x0, x1, x2, g0, g1, g2);
                const Real hyd = dot(hg[0], hg[1], Dim == 3 ? hg[z] : 0.0, x0, x1, x2);
                diffusion_i[k] = density_diffusion_rate(pc.two_delta_h_c, m_j, o.density, rho_j, hyd, x_dot_g, rr, pc.eta2);
                diffusion_j[k] = density_diffusion_rate(pc.two_delta_h_c, o.mass, rho_j, o.density, -hyd, x_dot_g, rr, pc.eta2);
            }
            // Eq. 2.26 and 2.36 per unit neighbour mass: symmetric in i and j.
            Real s = pressure_term(1.0, o.p_over_rho2, nb.p_over_rho2[jj]);
            if constexpr (F::viscosity == ViscosityType::artificial)
                s += artificial_viscosity_term(pc.alpha_c_h, 1.0, o.density, rho_j, u_dot_x, rr, pc.eta2);
            Real f0 = s * g0, f1 = s * g1, f2 = s * g2;
            if constexpr (F::viscosity == ViscosityType::laminar) {  // Eq. 2.46, symmetric likewise
                const Real lam = laminar_viscosity_term(pc.four_nu, 1.0, o.density, rho_j, dot(x0, x1, x2, g0, g1, g2),
                                                        rr, pc.eta2);
                f0 += lam * u0;
                f1 += lam * u1;
                f2 += lam * u2;
            }
            acc_i[0][k] = m_j * f0;
            acc_i[1][k] = m_j * f1;
            acc_j[0][k] = o.mass * f0;
            acc_j[1][k] = o.mass * f1;
            if constexpr (Dim == 3) {
                acc_i[z][k] = m_j * f2;
                acc_j[z][k] = o.mass * f2;
            }
            if constexpr (F::shifting) {  // Skillen et al. (2013), Sun et al. (2017): see interaction.hpp
                const Real clump = anticlump_weight(kernel.value(std::sqrt(rr)) * pc.inv_w_dx, prm.shifting_anticlump);
                const Real x_dot_g = dot(x0, x1, x2, g0, g1, g2);
                const Real vol_j = m_j / rho_j;
                grad_c_i[0][k] = (vol_j * clump) * g0;
                grad_c_i[1][k] = (vol_j * clump) * g1;
                grad_c_j[0][k] = o.volume * clump * g0;
                grad_c_j[1][k] = o.volume * clump * g1;
                if constexpr (Dim == 3) {
                    grad_c_i[z][k] = (vol_j * clump) * g2;
                    grad_c_j[z][k] = o.volume * clump * g2;
                }
                div_i[k] = vol_j * x_dot_g;
                div_j[k] = o.volume * x_dot_g;
            }
        }
    }

private:
    void add(std::uint32_t index, const Vec<Dim>& x_iq, Real r_squared) {
        j[size] = static_cast<std::int32_t>(index);
        for (int d = 0; d < Dim; ++d) dx[d][size] = x_iq[d];
        r2[size] = r_squared;
        ++size;
    }

    // a . b summed in the order of Eigen's dot product on Vec<Dim> (the third terms only in 3-D).
    static Real dot(Real a0, Real a1, Real a2, Real b0, Real b1, Real b2) {
        Real s = a0 * b0 + a1 * b1;
        if constexpr (Dim == 3) s += a2 * b2;
        return s;
    }
};

}  // namespace sphlab

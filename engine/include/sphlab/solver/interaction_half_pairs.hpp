// The interaction pass in half-pair form (the release engine's loop for the scenes it covers):
// each pair is evaluated once, from the cell list's half stencil, and its terms are added to both
// particles (Newton's third law), which halves the kernel and pair-term work of the gather loop
// (interaction.hpp). The cells run colour after colour (CellList::colour_count): the cells of one
// colour write to disjoint particles, so the threads never write to the same particle at once,
// and every particle receives its terms in the same order on any number of threads: results do
// not depend on the thread count, bitwise, as with the gather loop.
// Scope: fluid, fixed and moving walls and bodies; no, artificial or laminar viscosity; density
// diffusion; shifting. A scene with open-boundary buffers, a symmetry plane, walls at an outlet
// or the SPS closure runs the gather loop, which holds those one-sided rules.
// SPHLAB_HALF_PAIRS=0 (benchmark variant, python -m sphlab.bench_levers) runs the gather loop always.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "sphlab/solver/interaction.hpp"

#ifndef SPHLAB_HALF_PAIRS
#define SPHLAB_HALF_PAIRS 1
#endif
#if SPHLAB_HALF_PAIRS && SPHLAB_CELL_INDEX_ONLY
#error "half-pair evaluation needs the particles stored in cell order: build SPHLAB_CELL_INDEX_ONLY with SPHLAB_HALF_PAIRS=0"
#endif

namespace sphlab {

template <class F>
inline constexpr bool half_pairs_support = SPHLAB_HALF_PAIRS && F::viscosity != ViscosityType::laminar_sps;

// Whether the scene needs the gather loop's one-sided rules (see the scope above).
template <int Dim>
bool needs_gather_loop(const ParticleSet<Dim>& ps, const InteractionParams<Dim>& prm) {
    if (prm.symmetry_axis >= 0 || !prm.wall_cuts.empty()) return true;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(ps.size());
    const std::uint8_t* kind = ps.kind.data();
    bool buffers = false;
#pragma omp parallel for schedule(static) reduction(|| : buffers)
    for (std::ptrdiff_t i = 0; i < n; ++i) buffers = buffers || is_inflow(kind[i]) || is_outflow(kind[i]);
    return buffers;
}

template <int Dim, class Kernel, class F>
void compute_interactions_half_pairs(ParticleSet<Dim>& ps, const CellList<Dim>& cells,
                                     const InteractionParams<Dim>& prm) {
    static_assert(half_pairs_support<F>);
    if (needs_gather_loop(ps, prm)) {
        compute_interactions<Dim, Kernel, F>(ps, cells, prm);
        return;
    }
    const Kernel kernel(prm.h);
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(ps.size());
    const Real eta2 = prm.eta2;
    const Real two_delta_h_c = 2.0 * prm.delta * prm.h * prm.sound_speed;
    const Real alpha_c_h = prm.alpha * prm.sound_speed * prm.h;
    const Real four_nu = 4.0 * prm.nu;
    const Real inv_w_dx = 1.0 / kernel.value(prm.particle_spacing);
    const auto& pos = ps.position;
    const Vec<Dim>* vel = ps.velocity.data();
    const Real* rho = ps.density.data();
    const Real* mass = ps.mass.data();
    const std::uint8_t* kind = ps.kind.data();
    const std::int32_t* body = ps.body_id.data();
    const Real* pressure = ps.pressure.data();
    Vec<Dim>* acc = ps.acceleration.data();
    Real* drho = ps.density_rate.data();
    Real* visc = ps.max_viscous_rate.data();
    Vec<Dim>* grad_c = ps.concentration_gradient.data();
    Real* divergence = ps.position_divergence.data();
    // (thread_local: see compute_interactions.)
    static thread_local std::vector<Real> p_over_rho2;
    p_over_rho2.resize(ps.size());
    Real* pr2 = p_over_rho2.data();
    const std::size_t colours = cells.colour_count();
    const std::uint32_t* coloured = cells.colour_cells_data();

#pragma omp parallel
    {
#pragma omp for schedule(static)
        for (std::ptrdiff_t i = 0; i < n; ++i) {
            pr2[i] = pressure[i] / (rho[i] * rho[i]);
            acc[i] = is_fluid(kind[i]) ? prm.gravity : Vec<Dim>::Zero();
            drho[i] = 0.0;
            visc[i] = 0.0;
            if constexpr (F::shifting) {
                grad_c[i] = Vec<Dim>::Zero();
                divergence[i] = 0.0;
            }
        }
        for (std::size_t q = 0; q < colours; ++q) {
            const std::ptrdiff_t first = cells.colour_begin(q), last = cells.colour_begin(q + 1);
#pragma omp for schedule(dynamic, 4)
            for (std::ptrdiff_t c = first; c < last; ++c) {
                const std::uint32_t cell = coloured[c];
                for (std::uint32_t i = cells.cell_begin(cell); i < cells.cell_begin(cell + 1); ++i) {
                    const bool fluid_i = is_fluid(kind[i]);
                    const bool force_i = fluid_i || body[i] >= 0;
                    const bool diffuse_i = fluid_i || prm.wall_density_diffusion;
                    const Vec<Dim> v_i = vel[i];
                    const Real rho_i = rho[i], m_i = mass[i], pr2_i = pr2[i];
                    const Real volume_i = m_i / rho_i;
                    // The terms of i are summed here and added once; those of j go straight to j.
                    Vec<Dim> acc_i = Vec<Dim>::Zero(), grad_c_i = Vec<Dim>::Zero();
                    Real drho_i = 0.0, visc_i = 0.0, divergence_i = 0.0;
                    cells.for_each_forward_neighbour_of(i, pos, [&](std::uint32_t j, const Vec<Dim>& dx, Real r2) {
                        const bool fluid_j = is_fluid(kind[j]);
                        if (!fluid_i && !fluid_j) return;  // walls and bodies see only fluid
                        const Vec<Dim> grad_w = dx * kernel.gradient_factor(std::sqrt(r2));  // = -grad_j W_ji
                        const Vec<Dim> u_ij = v_i - vel[j];
                        const Real m_j = mass[j], rho_j = rho[j];
                        const Real u_dot_x = u_ij.dot(dx);
                        // Eq. 2.17 from both ends: u_ji . grad_j W_ji = u_ij . grad_i W_ij.
                        const Real u_dot_g = u_ij.dot(grad_w);
                        drho_i += m_j * u_dot_g;
                        drho[j] += m_i * u_dot_g;
                        const Real rate = u_dot_x / (r2 + eta2);
                        visc_i = std::max(visc_i, rate);
                        visc[j] = std::max(visc[j], rate);
                        if constexpr (F::density_diffusion) {  // Eq. 2.37; x_ji . grad_j W_ji = x_ij . grad_i W_ij
                            const Real x_dot_g = dx.dot(grad_w), hyd = prm.hydrostatic_density_gradient.dot(dx);
                            if (diffuse_i && fluid_j)
                                drho_i += density_diffusion_rate(two_delta_h_c, m_j, rho_i, rho_j, hyd, x_dot_g, r2, eta2);
                            if (fluid_i && (fluid_j || prm.wall_density_diffusion))
                                drho[j] += density_diffusion_rate(two_delta_h_c, m_i, rho_j, rho_i, -hyd, x_dot_g, r2, eta2);
                        }
                        const bool force_j = fluid_j || body[j] >= 0;
                        // Eq. 2.26 and 2.36 per unit neighbour mass: symmetric in i and j.
                        Real s = pressure_term(1.0, pr2_i, pr2[j]);
                        if constexpr (F::viscosity == ViscosityType::artificial)
                            s += artificial_viscosity_term(alpha_c_h, 1.0, rho_i, rho_j, u_dot_x, r2, eta2);
                        Vec<Dim> f = s * grad_w;
                        if constexpr (F::viscosity == ViscosityType::laminar)  // Eq. 2.46, symmetric likewise
                            f += laminar_viscosity_term(four_nu, 1.0, rho_i, rho_j, dx.dot(grad_w), r2, eta2) * u_ij;
                        if (force_i) acc_i += m_j * f;
                        if (force_j) acc[j] -= m_i * f;
                        if constexpr (F::shifting) {  // Skillen et al. (2013), Sun et al. (2017): see interaction.hpp
                            const Real w_ratio = kernel.value(std::sqrt(r2)) * inv_w_dx;
                            const Real w2 = w_ratio * w_ratio, clump = 1.0 + prm.shifting_anticlump * w2 * w2;
                            const Real x_dot_g = dx.dot(grad_w);
                            if (fluid_i) {
                                grad_c_i += (m_j / rho_j * clump) * grad_w;
                                divergence_i -= m_j / rho_j * x_dot_g;
                            }
                            if (fluid_j) {
                                grad_c[j] -= (volume_i * clump) * grad_w;
                                divergence[j] -= volume_i * x_dot_g;
                            }
                        }
                    });
                    acc[i] += acc_i;
                    drho[i] += drho_i;
                    visc[i] = std::max(visc[i], visc_i);
                    if constexpr (F::shifting) {
                        grad_c[i] += grad_c_i;
                        divergence[i] += divergence_i;
                    }
                }
            }
        }
    }
}

}  // namespace sphlab

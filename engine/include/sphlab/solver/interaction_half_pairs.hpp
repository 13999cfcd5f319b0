// The interaction pass in half-pair form (the release engine's loop for the scenes it covers):
// each pair is evaluated once, from the cell list's half stencil, and its terms are added to both
// particles (Newton's third law), which halves the kernel and pair-term work of the gather loop
// (interaction.hpp). The cells run in coloured tiles (colour_tiles.hpp): the tiles of one colour
// write to disjoint particles, so the threads never write to the same particle at once,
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
    const PairConstants pc = pair_constants(prm, kernel);
    const auto& pos = ps.position;
    const Vec<Dim>* vel = ps.velocity.data();
    const Real* rho = ps.density.data();
    const Real* mass = ps.mass.data();
    const std::uint8_t* kind = ps.kind.data();
    const std::int32_t* body = ps.body_id.data();
    const Real* pressure = ps.pressure.data();
    // The sums of each particle side by side (one cache line where the pair loop adds to a
    // neighbour): acceleration, density rate, largest viscous rate, and with shifting the
    // concentration gradient and position divergence.
    constexpr int ACC = 0, DRHO = Dim, VISC = Dim + 1, GRAD_C = Dim + 2, DIV = 2 * Dim + 2;
    constexpr int W = F::shifting ? 2 * Dim + 3 : Dim + 2;
    // (thread_local: see compute_interactions.)
    static thread_local std::vector<Real> p_over_rho2, sums;
    // Cells holding fluid: a wall or body particle with none in reach has no pair to evaluate
    // (walls see only fluid), so its neighbour scan is skipped (most of a tank's walls, most steps).
    static thread_local std::vector<std::uint8_t> fluid_cell;
    p_over_rho2.resize(ps.size());
    sums.resize(ps.size() * W);
    fluid_cell.assign(cells.grid().cell_count(), 0);
    std::uint8_t* has_fluid = fluid_cell.data();
    Real* pr2 = p_over_rho2.data();
    Real* sum = sums.data();
    const ColourTiles<Dim>& tiles = cells.tiles();

#pragma omp parallel
    {
#pragma omp for schedule(static)
        for (std::ptrdiff_t i = 0; i < n; ++i) {
            pr2[i] = pressure[i] / (rho[i] * rho[i]);
            std::fill(sum + i * W, sum + (i + 1) * W, 0.0);
            if (is_fluid(kind[i])) {
#pragma omp atomic write
                has_fluid[cells.cell_of_stored(static_cast<std::uint32_t>(i))] = 1;
            }
        }
        for (std::size_t q = 0; q < tiles.colour_count(); ++q) {
            const std::ptrdiff_t first = tiles.colour_begin(q), last = tiles.colour_begin(q + 1);
#pragma omp for schedule(dynamic, 1)
            for (std::ptrdiff_t t = first; t < last; ++t) tiles.for_each_point(tiles.tile(t), [&](std::uint32_t i) {
                const bool fluid_i = is_fluid(kind[i]);
                if (!fluid_i && !cells.any_flagged_around(i, has_fluid)) return;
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
                    Real* sum_j = sum + static_cast<std::size_t>(j) * W;
                    const Vec<Dim> grad_w = dx * kernel.gradient_factor(std::sqrt(r2));  // = -grad_j W_ji
                    const Vec<Dim> u_ij = v_i - vel[j];
                    const Real m_j = mass[j], rho_j = rho[j];
                    const Real u_dot_x = u_ij.dot(dx);
                    // Eq. 2.17 from both ends: u_ji . grad_j W_ji = u_ij . grad_i W_ij.
                    const Real u_dot_g = u_ij.dot(grad_w);
                    drho_i += m_j * u_dot_g;
                    sum_j[DRHO] += m_i * u_dot_g;
                    const Real rate = u_dot_x / (r2 + pc.eta2);
                    visc_i = std::max(visc_i, rate);
                    sum_j[VISC] = std::max(sum_j[VISC], rate);
                    if constexpr (F::density_diffusion) {  // Eq. 2.37; x_ji . grad_j W_ji = x_ij . grad_i W_ij
                        const Real x_dot_g = dx.dot(grad_w), hyd = prm.hydrostatic_density_gradient.dot(dx);
                        if (diffuse_i && fluid_j)
                            drho_i += density_diffusion_rate(pc.two_delta_h_c, m_j, rho_i, rho_j, hyd, x_dot_g, r2, pc.eta2);
                        if (fluid_i && (fluid_j || prm.wall_density_diffusion))
                            sum_j[DRHO] += density_diffusion_rate(pc.two_delta_h_c, m_i, rho_j, rho_i, -hyd, x_dot_g, r2, pc.eta2);
                    }
                    // Eq. 2.26 and 2.36 per unit neighbour mass: symmetric in i and j.
                    Real s = pressure_term(1.0, pr2_i, pr2[j]);
                    if constexpr (F::viscosity == ViscosityType::artificial)
                        s += artificial_viscosity_term(pc.alpha_c_h, 1.0, rho_i, rho_j, u_dot_x, r2, pc.eta2);
                    Vec<Dim> f = s * grad_w;
                    if constexpr (F::viscosity == ViscosityType::laminar)  // Eq. 2.46, symmetric likewise
                        f += laminar_viscosity_term(pc.four_nu, 1.0, rho_i, rho_j, dx.dot(grad_w), r2, pc.eta2) * u_ij;
                    if (force_i) acc_i += m_j * f;
                    if (fluid_j || body[j] >= 0)
                        for (int d = 0; d < Dim; ++d) sum_j[ACC + d] -= m_i * f[d];
                    if constexpr (F::shifting) {  // Skillen et al. (2013), Sun et al. (2017): see interaction.hpp
                        const Real clump = anticlump_weight(kernel.value(std::sqrt(r2)) * pc.inv_w_dx,
                                                            prm.shifting_anticlump);
                        const Real x_dot_g = dx.dot(grad_w);
                        if (fluid_i) {
                            grad_c_i += (m_j / rho_j * clump) * grad_w;
                            divergence_i -= m_j / rho_j * x_dot_g;
                        }
                        if (fluid_j) {
                            for (int d = 0; d < Dim; ++d) sum_j[GRAD_C + d] -= volume_i * clump * grad_w[d];
                            sum_j[DIV] -= volume_i * x_dot_g;
                        }
                    }
                });
                Real* sum_i = sum + static_cast<std::size_t>(i) * W;
                for (int d = 0; d < Dim; ++d) sum_i[ACC + d] += acc_i[d];
                sum_i[DRHO] += drho_i;
                sum_i[VISC] = std::max(sum_i[VISC], visc_i);
                if constexpr (F::shifting) {
                    for (int d = 0; d < Dim; ++d) sum_i[GRAD_C + d] += grad_c_i[d];
                    sum_i[DIV] += divergence_i;
                }
            });
        }
#pragma omp for schedule(static)
        for (std::ptrdiff_t i = 0; i < n; ++i) {
            const Real* sum_i = sum + i * W;
            Vec<Dim> acc;
            for (int d = 0; d < Dim; ++d) acc[d] = sum_i[ACC + d];
            if (is_fluid(kind[i])) acc += prm.gravity;
            ps.acceleration[i] = acc;
            ps.density_rate[i] = sum_i[DRHO];
            ps.max_viscous_rate[i] = sum_i[VISC];
            if constexpr (F::shifting) {
                Vec<Dim> g;
                for (int d = 0; d < Dim; ++d) g[d] = sum_i[GRAD_C + d];
                ps.concentration_gradient[i] = g;
                ps.position_divergence[i] = sum_i[DIV];
            }
        }
    }
}

}  // namespace sphlab

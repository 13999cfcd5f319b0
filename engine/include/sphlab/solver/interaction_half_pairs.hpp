// Benchmark build variant SPHLAB_HALF_PAIRS=1 (python -m sphlab.bench_levers, lever "half pairs"):
// the interaction pass evaluates each pair once, from the cell list's half stencil, and adds its
// terms to both particles (Newton's third law) in per-thread accumulators reduced afterwards.
// Same equations as compute_interactions (interaction.hpp), in their symmetric form; results
// differ from the gather loop by round-off and depend on the thread count (summation order).
// Scope: fluid and fixed-wall particles with no viscosity or artificial viscosity, with or without
// density diffusion, no shifting; a scene with bodies, open-boundary buffers, a symmetry plane or
// walls at an outlet runs the gather loop. Not the release engine (see bench_levers' table).
#pragma once

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sphlab/solver/interaction.hpp"

#if SPHLAB_CELL_INDEX_ONLY
#error "SPHLAB_HALF_PAIRS needs the particles stored in cell order (not SPHLAB_CELL_INDEX_ONLY)"
#endif

namespace sphlab {

template <class F>
inline constexpr bool half_pairs_support =
    (F::viscosity == ViscosityType::none || F::viscosity == ViscosityType::artificial) && !F::shifting;

template <int Dim, class Kernel, class F>
void compute_interactions_half_pairs(ParticleSet<Dim>& ps, const CellList<Dim>& cells,
                                     const InteractionParams<Dim>& prm) {
    static_assert(half_pairs_support<F>);
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(ps.size());
    const std::uint8_t* kind = ps.kind.data();
    const std::int32_t* body = ps.body_id.data();
    bool general = prm.symmetry_axis >= 0 || !prm.wall_cuts.empty();
#pragma omp parallel for schedule(static) reduction(|| : general)
    for (std::ptrdiff_t i = 0; i < n; ++i) general = general || body[i] >= 0 || !(is_fluid(kind[i]) || is_wall(kind[i]));
    if (general) {
        compute_interactions<Dim, Kernel, F>(ps, cells, prm);
        return;
    }

    const Kernel kernel(prm.h);
    const Real eta2 = prm.eta2;
    const Real two_delta_h_c = 2.0 * prm.delta * prm.h * prm.sound_speed;
    const Real alpha_c_h = prm.alpha * prm.sound_speed * prm.h;
    const auto& pos = ps.position;
    const auto& vel = ps.velocity;
    const Real* rho = ps.density.data();
    const Real* mass = ps.mass.data();

    // Per thread and particle: acceleration (Dim), continuity rate, diffusion rate, viscous rate.
    constexpr int W = Dim + 3;
    const int threads = omp_get_max_threads();
    static thread_local std::vector<Real> scratch, p_over_rho2;  // see compute_interactions on thread_local
    scratch.assign(static_cast<std::size_t>(threads) * static_cast<std::size_t>(n) * W, 0.0);
    p_over_rho2.resize(ps.size());
    Real* buffers = scratch.data();
    Real* pr2 = p_over_rho2.data();
    const Real* pressure = ps.pressure.data();
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) pr2[i] = pressure[i] / (rho[i] * rho[i]);

#pragma omp parallel num_threads(threads)
    {
        Real* mine = buffers + static_cast<std::size_t>(omp_get_thread_num()) * static_cast<std::size_t>(n) * W;
#pragma omp for schedule(static)
        for (std::ptrdiff_t i = 0; i < n; ++i) {
            const bool fluid_i = is_fluid(kind[i]);
            const bool diffuse_i = fluid_i || prm.wall_density_diffusion;
            const Vec<Dim> v_i = vel[i];
            const Real rho_i = rho[i], m_i = mass[i], pr2_i = pr2[i];
            Real* a = mine + static_cast<std::size_t>(i) * W;
            cells.for_each_forward_neighbour_of(static_cast<std::uint32_t>(i), pos,
                                                [&](std::uint32_t j, const Vec<Dim>& dx, Real r2) {
                const bool fluid_j = is_fluid(kind[j]);
                if (!fluid_i && !fluid_j) return;  // walls see only fluid
                Real* b = mine + static_cast<std::size_t>(j) * W;
                const Vec<Dim> grad_w = dx * kernel.gradient_factor(std::sqrt(r2));  // grad_i W_ij = -grad_j W_ji
                const Vec<Dim> u_ij = v_i - vel[j];
                const Real m_j = mass[j], rho_j = rho[j];
                const Real u_dot_x = u_ij.dot(dx);
                // Eq. 2.17 from both ends: u_ji . grad_j W_ji = u_ij . grad_i W_ij.
                const Real u_dot_g = u_ij.dot(grad_w);
                a[Dim] += m_j * u_dot_g;
                b[Dim] += m_i * u_dot_g;
                const Real rate = u_dot_x / (r2 + eta2);
                a[Dim + 2] = std::max(a[Dim + 2], rate);
                b[Dim + 2] = std::max(b[Dim + 2], rate);
                if constexpr (F::density_diffusion) {  // Eq. 2.37; x_ji . grad_j W_ji = x_ij . grad_i W_ij
                    const Real x_dot_g = dx.dot(grad_w), hyd = prm.hydrostatic_density_gradient.dot(dx);
                    if (diffuse_i && fluid_j)
                        a[Dim + 1] += density_diffusion_rate(two_delta_h_c, m_j, rho_i, rho_j, hyd, x_dot_g, r2, eta2);
                    if (fluid_i && (fluid_j || prm.wall_density_diffusion))
                        b[Dim + 1] += density_diffusion_rate(two_delta_h_c, m_i, rho_j, rho_i, -hyd, x_dot_g, r2, eta2);
                }
                // Eq. 2.26 and 2.36 per unit neighbour mass: symmetric in i and j.
                Real s = pressure_term(1.0, pr2_i, pr2[j]);
                if constexpr (F::viscosity == ViscosityType::artificial)
                    s += artificial_viscosity_term(alpha_c_h, 1.0, rho_i, rho_j, u_dot_x, r2, eta2);
                if (fluid_i)
                    for (int d = 0; d < Dim; ++d) a[d] += m_j * s * grad_w[d];
                if (fluid_j)
                    for (int d = 0; d < Dim; ++d) b[d] -= m_i * s * grad_w[d];
            });
        }
    }

#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        Real sum[W] = {};
        for (int t = 0; t < threads; ++t) {
            const Real* x = buffers + (static_cast<std::size_t>(t) * static_cast<std::size_t>(n) + i) * W;
            for (int c = 0; c < Dim + 2; ++c) sum[c] += x[c];
            sum[Dim + 2] = std::max(sum[Dim + 2], x[Dim + 2]);
        }
        Vec<Dim> acc;
        for (int d = 0; d < Dim; ++d) acc[d] = sum[d];
        if (is_fluid(kind[i])) acc += prm.gravity;
        ps.acceleration[i] = acc;
        ps.density_rate[i] = sum[Dim] + sum[Dim + 1];
        ps.max_viscous_rate[i] = sum[Dim + 2];
    }
}

}  // namespace sphlab

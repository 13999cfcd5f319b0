// The interaction pass in gather form: one loop over particles, each summing over all its
// neighbours (every pair evaluated from both ends, no write conflicts), fusing every pairwise term
// the scene needs; terms a scene does not use are removed at compile time. It states the
// one-sided rules of open-boundary buffers and walls at outlets (which the half-pair form applies
// to each end of a pair). Scenes run its half-pair form (interaction_half_pairs.hpp), the same
// equations; this form is the reference the tests compare it with, and runs a symmetry plane in a
// scene with one-sided pairs.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "sphlab/core/parallel.hpp"
#include "sphlab/core/particles.hpp"
#include "sphlab/equations/continuity.hpp"
#include "sphlab/equations/momentum.hpp"
#include "sphlab/equations/shifting.hpp"
#include "sphlab/equations/sps.hpp"
#include "sphlab/neighbours/cell_list.hpp"
#include "sphlab/solver/features.hpp"

// Benchmark build variant SPHLAB_CELL_INDEX_ONLY (cell_list.hpp, python -m sphlab.bench_levers):
// the loop visits the particles in cell order through the cell list's index instead of in storage order.

namespace sphlab {

// The wall particles next to an outlet: within a kernel support of its threshold or beyond it.
// Their support reaches where the flow is cut (the threshold for a true outlet, the buffer's far
// end or thin outflow layers otherwise), so they see fluid arriving but none leaving and their
// continuity sum compresses them (an artificial overpressure that lifts and slows the outgoing
// flow). They take their density only from the diffusion towards the adjacent fluid and outflow
// particles (Eq. 2.37), or keep it without diffusion.
template <int Dim>
struct WallCut {
    int axis = 0;
    int outward = 1;
    Real threshold = 0.0;
    Real reach = 0.0;  // the kernel support: cut walls have outward (x[axis] - threshold) > -reach
    Vec<Dim> lower = Vec<Dim>::Zero(), upper = Vec<Dim>::Zero();  // transverse extent, widened by the support

    bool contains(const Vec<Dim>& x) const {
        if (outward * (x[axis] - threshold) <= -reach) return false;
        for (int a = 0; a < Dim; ++a)
            if (a != axis && (x[a] < lower[a] || x[a] > upper[a])) return false;
        return true;
    }
};

template <int Dim>
struct InteractionParams {
    Real h = 1.0;
    Real eta2 = 0.01;          // (0.1 h)^2, Eq. 2.36
    Real sound_speed = 1.0;    // c_s, constant (the reference speed of sound)
    Real alpha = 0.0;          // Eq. 2.36
    Real nu = 0.0;             // Eq. 2.46
    Real sps_smagorinsky_dx2 = 0.0;  // (C_s dx)^2, SPS closure (sps.hpp)
    Real sps_blin_dx2 = 0.0;         // (2/3) C_I dx^2
    // A symmetry plane (free-slip mirror) on one domain face: particles within the kernel
    // support of it also interact with the mirror images of their neighbours. -1: none.
    int symmetry_axis = -1;
    Real symmetry_position = 0.0;
    Real delta = 0.0;          // Eq. 2.37
    bool wall_density_diffusion = false;  // also diffuse wall density towards the adjacent fluid
    Vec<Dim> hydrostatic_density_gradient = Vec<Dim>::Zero();  // rho0 g / c^2 (Fourtakas), or zero (Eq. 2.37)
    Real shifting_anticlump = 0.0;   // R in grad C = sum (1 + R (W/W(dx))^4) V grad W (Sun et al. 2017)
    Real particle_spacing = 1.0;
    Vec<Dim> gravity = Vec<Dim>::Zero();
    std::vector<WallCut<Dim>> wall_cuts;  // one per outlet
    bool open_boundaries = false;  // the scene has inlets or outlets: buffer particles may exist
};

// Whether a particle is a wall next to an outlet (WallCut), for both forms of the loop.
template <int Dim>
bool is_cut_wall(std::uint8_t kind, const Vec<Dim>& x, const InteractionParams<Dim>& prm) {
    if (!is_wall(kind)) return false;
    for (const auto& cut : prm.wall_cuts)
        if (cut.contains(x)) return true;
    return false;
}

// The per-pass constants of the pair terms, shared by both forms of the loop.
struct PairConstants {
    Real eta2;           // (0.1 h)^2, Eq. 2.36
    Real two_delta_h_c;  // 2 delta h c_s, Eq. 2.37
    Real alpha_c_h;      // alpha c_s h, Eq. 2.36
    Real four_nu;        // 4 nu, Eq. 2.46
    Real inv_w_dx;       // 1 / W(dx), the shifting's anti-clumping weight
};

template <int Dim, class Kernel>
PairConstants pair_constants(const InteractionParams<Dim>& prm, const Kernel& kernel) {
    return {prm.eta2, 2.0 * prm.delta * prm.h * prm.sound_speed, prm.alpha * prm.sound_speed * prm.h, 4.0 * prm.nu,
            1.0 / kernel.value(prm.particle_spacing)};
}

template <int Dim>
using InteractionFn = void (*)(ParticleSet<Dim>&, const CellList<Dim>&, const InteractionParams<Dim>&);

// Fluid particles get the full right-hand side of Eq. 2.37 and Eq. 2.26/2.36/2.46 plus gravity.
// Boundary particles (dynamic boundaries, Sec. 2.5.1) and buffer particles of open boundaries
// (Sec. 6.1) get the continuity rate from fluid neighbours (inflow particles also from walls); those belonging to a body also get the fluid force per unit mass, so that the body
// force is the exact opposite of what the body exerts on the fluid.
template <int Dim, class Kernel, class F>
void compute_interactions(ParticleSet<Dim>& ps, const CellList<Dim>& cells, const InteractionParams<Dim>& prm) {
    const Kernel kernel(prm.h);
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(ps.size());
    const PairConstants pc = pair_constants(prm, kernel);

    const auto& pos = ps.position;
    const auto& vel = ps.velocity;
    const Real* rho = ps.density.data();
    const Real* mass = ps.mass.data();
    const std::uint8_t* kind = ps.kind.data();

    const Real* pressure = ps.pressure.data();
    const int mirror_axis = prm.symmetry_axis;
    const Real support = 2.0 * prm.h;
    const SymTensor<Dim>* sps_read = ps.sps_stress.data();
    SymTensor<Dim>* sps_write = ps.sps_stress_next.data();
    // P/rho^2 once per particle instead of once per pair.
    // (thread_local: concurrent simulations in one process must not share it; the pointer is
    // taken here because OpenMP workers would see their own, empty, thread_local copy.)
    static thread_local std::vector<Real> p_over_rho2;
    p_over_rho2.resize(ps.size());
    Real* pr2 = p_over_rho2.data();
#pragma omp parallel for SPHLAB_PARTICLE_SCHEDULE
    for (std::ptrdiff_t i = 0; i < n; ++i) pr2[i] = pressure[i] / (rho[i] * rho[i]);

    Real max_visc = 0.0, max_acc2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : max_visc, max_acc2)
    for (std::ptrdiff_t k = 0; k < n; ++k) {
        const std::ptrdiff_t i = cells.stored(k);  // k itself unless SPHLAB_CELL_INDEX_ONLY
        const bool fluid_i = is_fluid(kind[i]);
        const bool force_i = fluid_i || ps.body_id[i] >= 0;
        const Vec<Dim> v_i = vel[i];
        const Real rho_i = rho[i];
        const Real pr2_i = pr2[i];
        SymTensor<Dim> sps_i = SymTensor<Dim>::Zero();
        if constexpr (F::viscosity == ViscosityType::laminar_sps) sps_i = sps_read[i];
        Vec<Dim> acc = Vec<Dim>::Zero();
        Vec<Dim> grad_c = Vec<Dim>::Zero();
        Real drho = 0.0, drho_diffusion = 0.0, visc_rate = 0.0, divergence = 0.0;
        const bool wall_i = is_wall(kind[i]);
        const bool cut_i = is_cut_wall(kind[i], pos[i], prm);
        const bool diffuse_i = fluid_i || (wall_i && (prm.wall_density_diffusion || cut_i));

        Tensor<Dim> grad_u = Tensor<Dim>::Zero();
        // One neighbour l (its velocity passed in: mirror images have the normal component flipped).
        auto pair = [&](std::uint32_t j, const Vec<Dim>& dx, Real r2, const Vec<Dim>& v_j, [[maybe_unused]] bool image) {
            const bool fluid_j = is_fluid(kind[j]);
            // Walls and buffers see only fluid; inflow particles also see walls (Fig. 6.2), and
            // walls see outflow particles, the flow continuing into an outlet buffer (only walls
            // next to an outlet have them in reach, and those keep just the diffusion: WallCut).
            const bool wall_from_outflow = wall_i && is_outflow(kind[j]);
            if (!fluid_i && !fluid_j && !(is_inflow(kind[i]) && is_wall(kind[j])) && !wall_from_outflow) return;
            const Vec<Dim> grad_w = dx * kernel.gradient_factor(std::sqrt(r2));
            const Vec<Dim> u_ij = v_i - v_j;
            const Real m_j = mass[j];
            const Real u_dot_x = u_ij.dot(dx);
            const Real inv_r2_eta2 = 1.0 / (r2 + pc.eta2);
            drho += continuity_rate<Dim>(m_j, u_ij, grad_w);
            visc_rate = std::max(visc_rate, u_dot_x * inv_r2_eta2);
            if constexpr (F::density_diffusion) {
                if (diffuse_i && (fluid_j || wall_from_outflow))
                    drho_diffusion += density_diffusion_rate(pc.two_delta_h_c, m_j, rho_i - rho[j],
                                                             prm.hydrostatic_density_gradient.dot(dx), 1.0 / rho[j],
                                                             dx.dot(grad_w), inv_r2_eta2);
            }
            if (!force_i || wall_from_outflow) return;  // buffers push no body: their motion is kinematic
            const Real inv_rho_sum = 1.0 / (rho_i + rho[j]);
            Real s = pressure_term(m_j, pr2_i, pr2[j]);
            if constexpr (F::viscosity == ViscosityType::artificial)
                s += artificial_viscosity_term(pc.alpha_c_h, m_j, inv_rho_sum, u_dot_x, inv_r2_eta2);
            acc += s * grad_w;
            if constexpr (F::viscosity == ViscosityType::laminar || F::viscosity == ViscosityType::laminar_sps)
                acc += laminar_viscosity_term(pc.four_nu, m_j, inv_rho_sum, dx.dot(grad_w), inv_r2_eta2) * u_ij;
            if constexpr (F::viscosity == ViscosityType::laminar_sps) {
                // (an image's stress is the neighbour's reflected, as its velocity)
                acc += sps_term<Dim>(m_j, sps_i, image ? reflected<Dim>(sps_read[j], mirror_axis) : sps_read[j], grad_w);
                if (fluid_i) grad_u += velocity_gradient_term<Dim>(m_j / rho[j], u_ij, grad_w);
            }
            if constexpr (F::shifting) {
                if (!fluid_i) return;  // only fluid shifts (bodies reach here for their force)
                const Real volume_j = m_j / rho[j];
                const Real weight = anticlump_weight(kernel.value(std::sqrt(r2)) * pc.inv_w_dx, prm.shifting_anticlump);
                grad_c += (volume_j * weight) * grad_w;
                divergence -= volume_j * dx.dot(grad_w);
            }
        };
        cells.for_each_neighbour_of(static_cast<std::uint32_t>(i), pos,
                                    [&](std::uint32_t j, const Vec<Dim>& dx, Real r2) { pair(j, dx, r2, vel[j], false); });
        if (mirror_axis >= 0 && std::abs(pos[i][mirror_axis] - prm.symmetry_position) < support) {
            // Image l' of l: x_l' = R x_l, u_l' = R u_l with R the reflection, so x_k - x_l' =
            // R (R x_k - x_l): search around the reflected point and reflect the pair vector
            // (and, with SPS, the image's stress: R tau_l R).
            Vec<Dim> x_image = pos[i];
            x_image[mirror_axis] = 2.0 * prm.symmetry_position - x_image[mirror_axis];
            cells.for_each_neighbour(x_image, pos, [&](std::uint32_t j, const Vec<Dim>& dx, Real r2) {
                Vec<Dim> d = dx, v_j = vel[j];
                d[mirror_axis] = -d[mirror_axis];
                v_j[mirror_axis] = -v_j[mirror_axis];
                pair(j, d, r2, v_j, true);
            });
        }

        if (fluid_i) {
            acc += prm.gravity;
            max_acc2 = std::max(max_acc2, acc.squaredNorm());
        }
        ps.acceleration[i] = acc;
        ps.density_rate[i] = (cut_i ? 0.0 : drho) + drho_diffusion;
        max_visc = std::max(max_visc, visc_rate);
        if constexpr (F::shifting) {
            ps.concentration_gradient[i] = grad_c;
            ps.position_divergence[i] = divergence;
        }
        if constexpr (F::viscosity == ViscosityType::laminar_sps)
            sps_write[i] = fluid_i ? sps_stress<Dim>(grad_u, prm.sps_smagorinsky_dx2, prm.sps_blin_dx2, rho_i)
                                   : SymTensor<Dim>::Zero();
    }
    ps.max_viscous_rate = max_visc;
    ps.max_fluid_acceleration_squared = max_acc2;
    // The stress built from this pass's velocity gradient is read by the next pass (a one-pass
    // lag, as in DualSPHysics): reading and writing one array would race between threads.
    if constexpr (F::viscosity == ViscosityType::laminar_sps) ps.sps_stress.swap(ps.sps_stress_next);
}

}  // namespace sphlab

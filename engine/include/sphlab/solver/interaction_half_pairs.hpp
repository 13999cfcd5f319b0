// The interaction pass in half-pair form (the release engine's loop for the scenes it covers):
// each pair is evaluated once, from the cell list's half stencil (its candidates listed at each
// sort, half_pair_list.hpp), and its terms are added to both particles (Newton's third law),
// which halves the kernel and pair-term work of the gather loop (interaction.hpp). The cells run
// in coloured tiles (colour_tiles.hpp): the tiles of one colour write to disjoint particles, so
// the threads never write to the same particle at once, and every particle receives its terms in
// the same order on any number of threads: results do not depend on the thread count, bitwise, as
// with the gather loop.
// Scope: fluid, fixed and moving walls and bodies, open-boundary buffers and walls at an outlet
// (their one-sided rules, as the gather loop states them, applied to each end of a pair); no,
// artificial, laminar or laminar + SPS viscosity (the strain rate summed from both ends of a
// pair); density diffusion; shifting; a symmetry plane, whose pairs of a particle and a
// neighbour's mirror image (mirror_pair_list.hpp) each particle sums for itself, as the gather
// loop does: they lie within a support of the plane, a thin layer of the domain. A symmetry plane
// in a scene with one-sided pairs (which the Python scene refuses) runs the gather loop.
// SPHLAB_HALF_PAIRS=0 (benchmark variant, python -m sphlab.bench_levers) runs the gather loop always.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <omp.h>

#include "sphlab/core/vector_isa.hpp"
#include "sphlab/neighbours/half_pair_list.hpp"
#include "sphlab/neighbours/mirror_pair_list.hpp"
#include "sphlab/neighbours/tile_share.hpp"
#include "sphlab/solver/half_pair_batch.hpp"
#include "sphlab/solver/interaction.hpp"

#ifndef SPHLAB_HALF_PAIRS
#define SPHLAB_HALF_PAIRS 1
#endif
#ifndef SPHLAB_PAD_SUMS
#define SPHLAB_PAD_SUMS 1
#endif
#if SPHLAB_HALF_PAIRS && SPHLAB_CELL_INDEX_ONLY
#error "half-pair evaluation needs the particles stored in cell order: build SPHLAB_CELL_INDEX_ONLY with SPHLAB_HALF_PAIRS=0"
#endif

namespace sphlab {

template <class F>
inline constexpr bool half_pairs_support = SPHLAB_HALF_PAIRS;

// Whether the scene needs the gather loop (see the scope above).
template <int Dim>
bool needs_gather_loop(const InteractionParams<Dim>& prm, bool one_sided) { return prm.symmetry_axis >= 0 && one_sided; }

// Whether some pair may be one-sided: open-boundary buffers (they change kind between sorts, so
// the list keeps all their pairs) or walls at an outlet. (Only a scene with open boundaries
// pays for the scan.)
template <int Dim>
bool has_one_sided_pairs(const ParticleSet<Dim>& ps, const InteractionParams<Dim>& prm) {
    if (!prm.wall_cuts.empty()) return true;
    if (!prm.open_boundaries) return false;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(ps.size());
    const std::uint8_t* kind = ps.kind.data();
    bool buffers = false;
#pragma omp parallel for schedule(static) reduction(|| : buffers)
    for (std::ptrdiff_t i = 0; i < n; ++i) buffers = buffers || is_buffer(kind[i]);
    return buffers;
}

// What one end of a pair receives from the other, by kind (the gather loop's rules,
// interaction.hpp): walls and buffers see only fluid, except that inflow particles also see walls
// and walls see outflow particles (diffusion only); walls at an outlet (WallCut) drop continuity.
struct PairEnd {
    bool fluid, wall, inflow, outflow, cut, diffuse, force;

    template <int Dim>
    static PairEnd of(std::uint8_t kind, std::int32_t body, bool cut, const InteractionParams<Dim>& prm) {
        PairEnd e{is_fluid(kind), is_wall(kind), is_inflow(kind), is_outflow(kind), cut, false, false};
        e.diffuse = e.fluid || (e.wall && (prm.wall_density_diffusion || cut));
        e.force = e.fluid || body >= 0;
        return e;
    }
    bool sees(const PairEnd& other) const { return fluid || other.fluid || (inflow && other.wall) || (wall && other.outflow); }
    bool continuity() const { return !cut; }
    bool diffuses_from(const PairEnd& other) const { return diffuse && (other.fluid || (wall && other.outflow)); }
    bool pushed_by(const PairEnd& other) const { return force && !(wall && other.outflow); }
};

template <int Dim, class Kernel, class F>
void compute_interactions_half_pairs(ParticleSet<Dim>& ps, const CellList<Dim>& cells,
                                     const InteractionParams<Dim>& prm) {
    static_assert(half_pairs_support<F>);
    const bool one_sided = has_one_sided_pairs(ps, prm);
    if (needs_gather_loop(prm, one_sided)) {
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
    constexpr bool sps = F::viscosity == ViscosityType::laminar_sps;
    // The sums of each particle side by side (one or two cache lines where the pair loop adds
    // to a neighbour): acceleration, density rate, and with shifting the concentration gradient
    // and position divergence, with SPS the strain rate. (The viscous rate's maximum is one
    // number for all particles.)
    using Batch = HalfPairBatch<Dim, Kernel, F>;
    constexpr int NS = Batch::strain_components;
    constexpr int ACC = 0, DRHO = Dim, GRAD_C = Dim + 1, DIV = 2 * Dim + 1, STRAIN = F::shifting ? 2 * Dim + 2 : Dim + 1;
    // Each particle's sums padded to a multiple of 32 bytes, so that they never straddle two
    // cache lines (24 bytes in 2-D would). SPHLAB_PAD_SUMS=0 (benchmark variant) leaves them unpadded.
    constexpr int used = STRAIN + (sps ? NS : 0);
    constexpr int W = SPHLAB_PAD_SUMS ? (used + 3) / 4 * 4 : used;
    // (thread_local: see compute_interactions.)
    static thread_local std::vector<Real> p_over_rho2, sums;
    static thread_local std::vector<std::uint8_t> wall_cut;
    // The half stencil's candidates from the last sort, built by the first pass after each sort;
    // two walls never interact (a wall or body sees only fluid, and outflow particles).
    auto not_two_walls = [kind](std::uint32_t k, std::uint32_t q) { return !(is_wall(kind[k]) && is_wall(kind[q])); };
    static thread_local HalfPairList<Dim> this_threads_list;
    this_threads_list.update(cells, pos, not_two_walls);
    const HalfPairList<Dim>& list = this_threads_list;  // the caller's, also in the parallel region
    // The candidates of each particle's image across a symmetry plane, likewise (a wall does not
    // see another wall's image either).
    const int mirror_axis = prm.symmetry_axis;
    const Real plane = prm.symmetry_position;
    static thread_local MirrorPairList<Dim> this_threads_mirror_list;
    if (mirror_axis >= 0) this_threads_mirror_list.update(cells, pos, mirror_axis, plane, not_two_walls);
    const MirrorPairList<Dim>& mirror_list = this_threads_mirror_list;
    // A pair of a particle's image and a real neighbour has the pair vector and the relative
    // velocity of the particle and the neighbour's image, reflected; so has the hydrostatic part
    // of the density diffusion (Eq. 2.37) if the plane's normal has a share of it: the image
    // pairs read the reflected gradient.
    InteractionParams<Dim> mirror_prm;
    if (mirror_axis >= 0) {
        mirror_prm = prm;
        mirror_prm.wall_cuts.clear();  // (none: a scene with walls at an outlet has one-sided pairs)
        mirror_prm.hydrostatic_density_gradient[mirror_axis] = -prm.hydrostatic_density_gradient[mirror_axis];
    }
    p_over_rho2.resize(ps.size());
    // The sums are zero between passes: a new entry is zero, and the pass's last loop zeroes
    // each particle's as it reads them (while they are in cache; zeroing them here would be one
    // more write stream over all particles).
    sums.resize(ps.size() * W);
    if (!prm.wall_cuts.empty()) wall_cut.resize(ps.size());
    Real* pr2 = p_over_rho2.data();
    Real* sum = sums.data();
    std::uint8_t* cut = prm.wall_cuts.empty() ? nullptr : wall_cut.data();
    const ColourTiles<Dim>& tiles = cells.tiles();

    const Real support2 = cells.support_squared();
    const PairFields<Dim> fields{vel->data(), rho, mass, pr2, kind, sps ? ps.sps_stress.data()->data() : nullptr};
    // The pairs of the points of one tile: each point's listed candidates within the support are
    // collected into a batch, their terms evaluated together (half_pair_batch.hpp), then summed in
    // pair order: i's terms here, j's straight to j.
    const Real* points = pos.data()->data();
    // Only the batch's pair terms are compiled per instruction set (vector_isa.hpp): the rest of
    // the tile's work is scalar, compiled once.
    // (One function for the real pairs and the images: each lambda and argument list passed to
    // run_vectorised is compiled again per instruction set, the batch's terms flattened into it.)
    auto evaluate = [&](auto /*isa_tag*/, Batch& batch, const PairOrigin<Dim>& o, const InteractionParams<Dim>* p) {
        batch.evaluate(kernel, pc, *p, o, fields);
    };
    const InteractionParams<Dim>* const real_params = &prm;
    const InteractionParams<Dim>* const image_params = &mirror_prm;
    // Returns the tile's largest viscous rate.
    auto tile_pairs = [&](std::uint32_t tile) -> Real {
        Batch batch;
        Real max_visc = 0.0;
        tiles.for_each_point(tile, [&](std::uint32_t i) {
            const bool fluid_i = is_fluid(kind[i]);
            const auto candidates = list.of(i);
            if (!fluid_i && candidates.count == 0 && (mirror_axis < 0 || mirror_list.of(i).count == 0))
                return;  // a wall with no fluid in reach
            const PairEnd end_i = PairEnd::of(kind[i], body[i], cut && cut[i], prm);
            PairOrigin<Dim> o;
            o.velocity = vel[i];
            o.density = rho[i];
            o.inv_density = 1.0 / o.density;
            o.mass = mass[i];
            o.p_over_rho2 = pr2[i];
            o.volume = o.mass * o.inv_density;
            if constexpr (sps) o.sps_stress = ps.sps_stress[i];
            o.fluid = fluid_i;
            o.force = end_i.force;
            o.diffuse = end_i.diffuse;
            Vec<Dim> acc_i = Vec<Dim>::Zero(), grad_c_i = Vec<Dim>::Zero();
            Real drho_i = 0.0, divergence_i = 0.0;
            [[maybe_unused]] SymTensor<Dim> strain_i = SymTensor<Dim>::Zero();
            // A pair where one end may not see the other (open boundaries): each end takes what
            // its kind receives (PairEnd).
            auto add_one_sided = [&](int k) {
                const std::uint32_t j = static_cast<std::uint32_t>(batch.j[k]);
                const PairEnd end_j = PairEnd::of(kind[j], body[j], cut && cut[j], prm);
                Real* sum_j = sum + static_cast<std::size_t>(j) * W;
                if (end_i.sees(end_j) || end_j.sees(end_i)) max_visc = std::max(max_visc, Real(batch.rate[k]));
                if (end_i.sees(end_j)) {
                    if (end_i.continuity()) drho_i += batch.drho_i[k];
                    if constexpr (F::density_diffusion)
                        if (end_i.diffuses_from(end_j)) drho_i += batch.diffusion_i[k];
                    if (end_i.pushed_by(end_j))
                        for (int d = 0; d < Dim; ++d) acc_i[d] += batch.acc_i[d][k];
                    if constexpr (F::shifting) {
                        if (fluid_i) {
                            for (int d = 0; d < Dim; ++d) grad_c_i[d] += batch.grad_c_i[d][k];
                            divergence_i -= batch.div_i[k];
                        }
                    }
                    if constexpr (sps)
                        if (fluid_i)
                            for (int c = 0; c < NS; ++c) strain_i[c] += batch.strain_i[c][k];
                }
                if (end_j.sees(end_i)) {
                    if (end_j.continuity()) sum_j[DRHO] += batch.drho_j[k];
                    if constexpr (F::density_diffusion)
                        if (end_j.diffuses_from(end_i)) sum_j[DRHO] += batch.diffusion_j[k];
                    if (end_j.pushed_by(end_i))
                        for (int d = 0; d < Dim; ++d) sum_j[ACC + d] -= batch.acc_j[d][k];
                    if constexpr (F::shifting) {
                        if (end_j.fluid) {
                            for (int d = 0; d < Dim; ++d) sum_j[GRAD_C + d] -= batch.grad_c_j[d][k];
                            sum_j[DIV] -= batch.div_j[k];
                        }
                    }
                    if constexpr (sps)
                        if (end_j.fluid)
                            for (int c = 0; c < NS; ++c) sum_j[STRAIN + c] += batch.strain_j[c][k];
                }
            };
            auto flush = [&] {
                run_vectorised(evaluate, batch, o, real_params);
                if (one_sided) {
                    for (int k = 0; k < batch.size; ++k) add_one_sided(k);
                    batch.size = 0;
                    return;
                }
                for (int k = 0; k < batch.size; ++k) {
                    const std::uint32_t j = static_cast<std::uint32_t>(batch.j[k]);
                    const bool fluid_j = is_fluid(kind[j]);
                    Real* sum_j = sum + static_cast<std::size_t>(j) * W;
                    // j's terms summed here first: one read-modify-write of its sums per field.
                    Real drho_j = batch.drho_j[k];
                    drho_i += batch.drho_i[k];
                    max_visc = std::max(max_visc, Real(batch.rate[k]));  // every listed pair interacts
                    if constexpr (F::density_diffusion) {
                        if (o.diffuse && fluid_j) drho_i += batch.diffusion_i[k];
                        if (fluid_i && (fluid_j || prm.wall_density_diffusion)) drho_j += batch.diffusion_j[k];
                    }
                    sum_j[DRHO] += drho_j;
                    if (o.force)
                        for (int d = 0; d < Dim; ++d) acc_i[d] += batch.acc_i[d][k];
                    if (fluid_j || body[j] >= 0)
                        for (int d = 0; d < Dim; ++d) sum_j[ACC + d] -= batch.acc_j[d][k];
                    if constexpr (F::shifting) {
                        if (fluid_i) {
                            for (int d = 0; d < Dim; ++d) grad_c_i[d] += batch.grad_c_i[d][k];
                            divergence_i -= batch.div_i[k];
                        }
                        if (fluid_j) {
                            for (int d = 0; d < Dim; ++d) sum_j[GRAD_C + d] -= batch.grad_c_j[d][k];
                            sum_j[DIV] -= batch.div_j[k];
                        }
                    }
                    if constexpr (sps) {
                        if (fluid_i)
                            for (int c = 0; c < NS; ++c) strain_i[c] += batch.strain_i[c][k];
                        if (fluid_j)
                            for (int c = 0; c < NS; ++c) sum_j[STRAIN + c] += batch.strain_j[c][k];
                    }
                }
                batch.size = 0;
            };
            for (std::uint32_t q = 0; q < candidates.count;) {
                q = batch.collect(points, candidates, q, pos[i], support2, list);
                if (q < candidates.count) flush();  // the batch filled up
            }
            flush();
            if (mirror_axis >= 0) {
                const auto images = mirror_list.of(i);
                if (images.count > 0) {
                    // The pairs of i's image (its velocity reflected) and the real neighbours; i
                    // takes their terms reflected (x_i - R x_j = R (R x_i - x_j)), j nothing here:
                    // j sums its own pair with i's image.
                    PairOrigin<Dim> image_o = o;
                    image_o.velocity[mirror_axis] = -o.velocity[mirror_axis];
                    if constexpr (sps) image_o.sps_stress = reflected<Dim>(o.sps_stress, mirror_axis);
                    const Vec<Dim> x_image = MirrorPairList<Dim>::image(pos[i], mirror_axis, plane);
                    auto flush_images = [&] {
                        run_vectorised(evaluate, batch, image_o, image_params);
                        for (int k = 0; k < batch.size; ++k) {
                            const bool fluid_j = is_fluid(kind[batch.j[k]]);
                            drho_i += batch.drho_i[k];
                            max_visc = std::max(max_visc, Real(batch.rate[k]));
                            if constexpr (F::density_diffusion)
                                if (o.diffuse && fluid_j) drho_i += batch.diffusion_i[k];
                            if (o.force)
                                for (int d = 0; d < Dim; ++d)
                                    acc_i[d] += d == mirror_axis ? -batch.acc_i[d][k] : batch.acc_i[d][k];
                            if constexpr (F::shifting) {
                                if (fluid_i) {
                                    for (int d = 0; d < Dim; ++d)
                                        grad_c_i[d] += d == mirror_axis ? -batch.grad_c_i[d][k] : batch.grad_c_i[d][k];
                                    divergence_i -= batch.div_i[k];
                                }
                            }
                            if constexpr (sps)
                                if (fluid_i)
                                    for (int c = 0; c < NS; ++c)
                                        strain_i[c] += flips_under_reflection<Dim>(c, mirror_axis) ? -batch.strain_i[c][k]
                                                                                                 : batch.strain_i[c][k];
                        }
                        batch.size = 0;
                    };
                    for (std::uint32_t q = 0; q < images.count;) {
                        q = batch.collect(points, images, q, x_image, support2, mirror_list);
                        if (q < images.count) flush_images();
                    }
                    flush_images();
                }
            }
            Real* sum_i = sum + static_cast<std::size_t>(i) * W;
            for (int d = 0; d < Dim; ++d) sum_i[ACC + d] += acc_i[d];
            sum_i[DRHO] += drho_i;
            if constexpr (F::shifting) {
                for (int d = 0; d < Dim; ++d) sum_i[GRAD_C + d] += grad_c_i[d];
                sum_i[DIV] += divergence_i;
            }
            if constexpr (sps)
                for (int c = 0; c < NS; ++c) sum_i[STRAIN + c] += strain_i[c];
        });
        return max_visc;
    };

    Real max_visc = 0.0, max_acc2 = 0.0;
    static thread_local TileShare<Dim> callers_share;
    TileShare<Dim>& share = callers_share;  // the calling thread's, also inside the parallel region
#pragma omp parallel reduction(max : max_visc)
    {
#pragma omp single nowait
        share.plan(tiles, static_cast<std::size_t>(n), omp_get_num_threads());
#pragma omp for SPHLAB_PARTICLE_SCHEDULE
        for (std::ptrdiff_t i = 0; i < n; ++i) {
            pr2[i] = pressure[i] / (rho[i] * rho[i]);
            if (cut) cut[i] = is_cut_wall(kind[i], pos[i], prm);
        }  // (its barrier also publishes the plan)
        const int me = omp_get_thread_num();
        for (std::size_t q = 0; q < tiles.colour_count(); ++q) {
            share.run(tiles, q, me, [&](std::uint32_t tile) { max_visc = std::max(max_visc, run_flattened(tile_pairs, tile)); });
#pragma omp barrier
        }
#pragma omp for SPHLAB_PARTICLE_SCHEDULE reduction(max : max_acc2)
        for (std::ptrdiff_t i = 0; i < n; ++i) {
            Real* sum_i = sum + i * W;
            Vec<Dim> acc;
            for (int d = 0; d < Dim; ++d) acc[d] = sum_i[ACC + d];
            if (is_fluid(kind[i])) {
                acc += prm.gravity;
                max_acc2 = std::max(max_acc2, acc.squaredNorm());
            }
            ps.acceleration[i] = acc;
            ps.density_rate[i] = sum_i[DRHO];
            if constexpr (F::shifting) {
                Vec<Dim> g;
                for (int d = 0; d < Dim; ++d) g[d] = sum_i[GRAD_C + d];
                ps.concentration_gradient[i] = g;
                ps.position_divergence[i] = sum_i[DIV];
            }
            if constexpr (sps) {
                SymTensor<Dim> strain;
                for (int c = 0; c < NS; ++c) strain[c] = sum_i[STRAIN + c];
                ps.sps_stress_next[i] = is_fluid(kind[i]) ? sps_stress_of_strain<Dim>(strain, prm.sps_smagorinsky_dx2,
                                                                                      prm.sps_blin_dx2, ps.density[i])
                                                          : SymTensor<Dim>::Zero();
            }
            std::fill(sum_i, sum_i + W, 0.0);  // ready for the next pass
        }
    }
    ps.max_viscous_rate = max_visc;
    ps.max_fluid_acceleration_squared = max_acc2;
    // The stress from this pass's strain rate is read by the next pass (as the gather loop does).
    if constexpr (sps) ps.sps_stress.swap(ps.sps_stress_next);
}

}  // namespace sphlab

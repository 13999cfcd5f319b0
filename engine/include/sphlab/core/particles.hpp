// Particle storage: a structure of arrays, one std::vector per quantity.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "sphlab/core/parallel.hpp"
#include "sphlab/core/types.hpp"

namespace sphlab {

template <int Dim>
struct ParticleSet {
    // State (SI units).
    std::vector<Vec<Dim>> position;      // m
    std::vector<Vec<Dim>> velocity;      // m/s
    std::vector<Real> density;           // kg/m^3
    std::vector<Real> pressure;          // Pa
    std::vector<Real> mass;              // kg
    std::vector<Real> smoothing_length;  // m
    std::vector<std::uint8_t> kind;      // ParticleKind
    std::vector<std::int32_t> body_id;   // index into the body list, -1 for none
    std::vector<std::int64_t> id;        // stable identity; storage order changes when sorted by cell
    // Position at t = 0, which drives prescribed motion: scenes with moving bodies only (empty
    // otherwise: 16 B per particle in 2-D, permuted at every sort for nothing).
    bool with_reference_position = false;
    std::vector<Vec<Dim>> reference_position;

    // Rates from the interaction pass.
    std::vector<Vec<Dim>> acceleration;  // m/s^2 (boundaries: force per unit mass exerted by the fluid)
    std::vector<Real> density_rate;      // kg/m^3/s
    // The largest u_kl.x_kl/(r^2+eta^2) of any interacting pair, for Eq. 2.39 (1/s): with one
    // sound speed for all particles the time step needs only this maximum, not each particle's.
    Real max_viscous_rate = 0.0;
    // The largest |a|^2 of a fluid particle, for Eq. 2.38 (m^2/s^4): taken by the pass as it
    // writes the accelerations, so the time step needs no pass of its own.
    Real max_fluid_acceleration_squared = 0.0;
    std::vector<Vec<Dim>> concentration_gradient;  // shifting only (1/m)
    std::vector<Real> position_divergence;        // shifting only: free-surface detector
    bool with_shifting = false;  // the two above are allocated (shifting scenes only)
    // SPS closure only (empty otherwise): tau*/rho^2 of Eq. 2.47 per particle, evaluated from the
    // velocity gradient of the previous interaction pass (read), and the one being built (written).
    bool with_sps = false;
    std::vector<SymTensor<Dim>> sps_stress, sps_stress_next;

    // Integrator memory. position_start: where the step began (the sort's distance test, restore
    // on blow-up). Symplectic: velocity_start and density_start too (its corrector starts from
    // them). Verlet: instead velocity_previous and density_previous, its leapfrog's n-1 state,
    // which hold the step's start velocity and density once the step has run, so the restore
    // takes them from there (one copy of each, not two).
    bool with_verlet_memory = false;
    std::vector<Vec<Dim>> position_start, velocity_start, velocity_previous;
    std::vector<Real> density_start, density_previous;


    std::size_t size() const { return position.size(); }

    // Applies fn to every per-particle array, so resizing cannot forget one.
    template <class Fn>
    void for_each_array(Fn&& fn) {
        for_each_persistent_array(fn);
        fn(acceleration); fn(density_rate);
        if (with_shifting) { fn(concentration_gradient); fn(position_divergence); }
        if (with_sps) fn(sps_stress_next);
        for_each_step_start_array(fn);
    }

    // The state as the step began, except what the persistent arrays already hold (Verlet).
    template <class Fn>
    void for_each_step_start_array(Fn&& fn) {
        fn(position_start);
        if (!with_verlet_memory) { fn(velocity_start); fn(density_start); }
    }

    // The arrays that carry state from one step to the next; the others are rewritten by the
    // interaction pass or at the start of each step, so reordering them would be wasted work.
    template <class Fn>
    void for_each_persistent_array(Fn&& fn) {
        fn(position); fn(velocity); fn(density); fn(pressure); fn(mass); fn(smoothing_length);
        fn(kind); fn(body_id); fn(id);
        if (with_reference_position) fn(reference_position);
        if (with_verlet_memory) { fn(velocity_previous); fn(density_previous); }
        if (with_sps) fn(sps_stress);
    }

    // New elements are zero (Eigen's fixed-size vectors would otherwise be left uninitialised).
    void resize(std::size_t n) {
        for_each_array([n](auto& a) {
            using T = typename std::decay_t<decltype(a)>::value_type;
            if constexpr (std::is_arithmetic_v<T>) a.resize(n, T(0));
            else a.resize(n, T::Zero());
        });
    }

    // Capacity for n particles in every array and scratch buffer, so that open boundaries can
    // add particles without reallocating (views handed to Python stay backed by live memory).
    void reserve(std::size_t n) {
        for_each_array([n](auto& a) { a.reserve(n); });
        scratch_vec_.reserve(n); scratch_real_.reserve(n);
        if (with_sps) scratch_sym_.reserve(n);
    }

    // Appends a copy of particle i (all arrays); returns the new index.
    std::size_t append_copy(std::size_t i) {
        for_each_array([i](auto& a) {
            const auto value = a[i];  // copy first: push_back may reallocate
            a.push_back(value);
        });
        return size() - 1;
    }

    // Removes particle i by moving the last particle into its slot: O(1), order not kept
    // (the next cell sort restores locality).
    void erase_unordered(std::size_t i) {
        const std::size_t last = size() - 1;
        for_each_array([i, last](auto& a) {
            if (i != last) a[i] = a[last];
            a.pop_back();
        });
    }

    // Reorders the persistent arrays so that new index k holds old particle order[k]. Scratch
    // buffers are kept between calls, so a step allocates nothing. Arrays of vectors and of Real
    // are gathered into a scratch array of their type, which is then swapped in; the narrower
    // integer arrays (kind, body_id, id: 13 B per particle) are gathered into the vector
    // scratch's memory and copied back, rather than each keeping a scratch array of its own.
    // One parallel region for all arrays: at a few thousand particles a step is short enough for
    // a fork and join per array to show. with_step_start: the start-of-step state too (a sort in
    // the middle of a step).
    void permute(const std::vector<std::uint32_t>& order, bool with_step_start = false) {
        const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(order.size());
        auto arrays = [&](auto&& fn) {
            for_each_persistent_array(fn);
            if (with_step_start) for_each_step_start_array(fn);
        };
        scratch_vec_.resize(order.size());
        scratch_real_.resize(order.size());
        if (with_sps) scratch_sym_.resize(order.size());
#pragma omp parallel
        arrays([&](auto& a) {
            using T = typename std::decay_t<decltype(a)>::value_type;
            if constexpr (has_own_scratch<T>) {
                auto& tmp = scratch(a);
#pragma omp for SPHLAB_PARTICLE_SCHEDULE
                for (std::ptrdiff_t k = 0; k < n; ++k) tmp[k] = a[order[k]];
#pragma omp single
                a.swap(tmp);  // (the barrier after it: the next array of this type reuses tmp)
            } else {
                static_assert(sizeof(T) <= sizeof(Vec<Dim>) && std::is_trivially_copyable_v<T>);
                T* tmp = reinterpret_cast<T*>(scratch_vec_.data());
#pragma omp for SPHLAB_PARTICLE_SCHEDULE
                for (std::ptrdiff_t k = 0; k < n; ++k) tmp[k] = a[order[k]];
#pragma omp for SPHLAB_PARTICLE_SCHEDULE
                for (std::ptrdiff_t k = 0; k < n; ++k) a[k] = tmp[k];
            }
        });
    }

private:
    template <class T>
    static constexpr bool has_own_scratch =
        std::is_same_v<T, Vec<Dim>> || std::is_same_v<T, Real> || std::is_same_v<T, SymTensor<Dim>>;
    std::vector<Vec<Dim>> scratch_vec_;
    std::vector<Real> scratch_real_;
    std::vector<SymTensor<Dim>> scratch_sym_;
    std::vector<SymTensor<Dim>>& scratch(std::vector<SymTensor<Dim>>&) { return scratch_sym_; }
    std::vector<Vec<Dim>>& scratch(std::vector<Vec<Dim>>&) { return scratch_vec_; }
    std::vector<Real>& scratch(std::vector<Real>&) { return scratch_real_; }
};

}  // namespace sphlab

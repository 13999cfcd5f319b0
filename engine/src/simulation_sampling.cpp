// What a run records besides its state: the diagnostics series, the bodies' force and moment
// each step, and the probes (Shepard point probes, free-surface elevations, forces on a layer of
// a body), each sampled in C++ at its own interval (the Simulation class, simulation.hpp; its
// step is in simulation.cpp).
#include <omp.h>

#include <cmath>

#include "sphlab/core/require.hpp"
#include "sphlab/kernels/with_kernel.hpp"
#include "sphlab/solver/simulation.hpp"

namespace sphlab {

template <int Dim>
void Simulation<Dim>::add_point_probes(PointProbeGroup<Dim> group) {
    require(group.interval > 0.0, "interval", "probe sampling interval must be positive");
    group.next_time = time_;
    point_probes_.push_back(std::move(group));
}

template <int Dim>
void Simulation<Dim>::add_elevation_probes(ElevationProbeGroup<Dim> group) {
    require(group.interval > 0.0 && group.step > 0.0, "interval/step", "must be positive");
    group.next_time = time_;
    elevation_probes_.push_back(std::move(group));
}

template <int Dim>
void Simulation<Dim>::add_layer_force(LayerForceGroup<Dim> group) {
    require(group.interval > 0.0, "interval", "sampling interval must be positive");
    require(group.body >= 0 && group.body < static_cast<std::int32_t>(bodies_.size()), "body", "no such body");
    require(group.distance > 0.0 && group.distance <= 2.0 * config_.smoothing_length, "distance",
            "must be positive and at most the kernel support 2h");
    group.next_time = time_;
    layer_forces_.push_back(std::move(group));
}

template <int Dim>
void Simulation<Dim>::set_diagnostics_interval(Real interval) {
    require(interval > 0.0, "interval", "diagnostics interval must be positive");
    diagnostic_series_.interval = interval;
    diagnostic_series_.next_time = time_;
}

template <int Dim>
void Simulation<Dim>::record_body_forces(Real t) {
    if (bodies_.empty()) return;
    constexpr int M = Dim == 2 ? 1 : 3;
    const std::size_t nb = bodies_.size();
    std::vector<Vec<Dim>> force(nb, Vec<Dim>::Zero());
    std::vector<Vec<3>> moment(nb, Vec<3>::Zero());
    std::vector<Vec<Dim>> ref(nb);
    for (std::size_t b = 0; b < nb; ++b) ref[b] = bodies_[b].motion.centre + bodies_[b].motion.pose(t).displacement;
    for (std::size_t i = 0; i < ps_.size(); ++i) {  // serial: fixed summation order
        const std::int32_t b = ps_.body_id[i];
        if (b < 0) continue;
        const Vec<Dim> f = ps_.mass[i] * ps_.acceleration[i];
        const Vec<Dim> r = ps_.position[i] - ref[b];
        force[b] += f;
        if constexpr (Dim == 2) moment[b][0] += r[0] * f[1] - r[1] * f[0];  // counter-clockwise in (x, z)
        else moment[b] += r.cross(f);
    }
    auto& s = body_forces_;
    s.time.push_back(t);
    for (std::size_t b = 0; b < nb; ++b) {
        for (int a = 0; a < Dim; ++a) s.force.push_back(force[b][a]);
        for (int a = 0; a < M; ++a) s.moment.push_back(moment[b][a]);
        for (int a = 0; a < Dim; ++a) s.position.push_back(ref[b][a]);
    }
}

template <int Dim>
void Simulation<Dim>::sample(bool force) {
    const double t0 = omp_get_wtime();
    const Real slack = 1e-9;
    auto due = [&](Real next, Real interval) { return force || time_ >= next - slack * interval; };
    auto next_after = [&](Real interval) { return interval * (std::floor(time_ / interval + slack) + 1.0); };

    auto& d = diagnostic_series_;
    if (d.interval > 0.0 && due(d.next_time, d.interval)) {
        const auto diag = diagnostics();
        d.time.push_back(time_);
        d.step.push_back(step_);
        d.dt.push_back(last_dt_);
        d.fluid_count.push_back(static_cast<std::int64_t>(diag.fluid_count));
        d.particle_count.push_back(static_cast<std::int64_t>(ps_.size()));
        for (const auto& c : open_.counters()) {
            d.open_mass_in.push_back(c.mass_in);
            d.open_mass_out.push_back(c.mass_out);
            d.open_created.push_back(c.created);
            d.open_deleted.push_back(c.deleted);
        }
        d.total_mass.push_back(diag.total_mass);
        d.kinetic_energy.push_back(diag.kinetic_energy);
        d.max_density_deviation.push_back(diag.max_density_deviation);
        for (int a = 0; a < Dim; ++a) d.momentum.push_back(diag.momentum[a]);
        d.next_time = next_after(d.interval);
    }
    for (auto& g : layer_forces_) {
        if (!due(g.next_time, g.interval)) continue;
        const Vec<Dim> f = layer_force(ps_, cells_, g.body, g.distance);
        g.times.push_back(time_);
        for (int a = 0; a < Dim; ++a) g.values.push_back(f[a]);
        g.next_time = next_after(g.interval);
    }
    with_kernel<Dim>(config_.kernel, params_.h, [&](const auto& kernel) {
        for (auto& g : point_probes_) {
            if (!due(g.next_time, g.interval)) continue;
            const std::size_t base = g.values.size();
            const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(g.points.size());
            g.values.resize(base + g.points.size() * point_probe_width<Dim>());
#pragma omp parallel for schedule(static)
            for (std::ptrdiff_t k = 0; k < np; ++k)
                interpolate_point(ps_, cells_, kernel, Vec<Dim>(g.points[k] + time_ * g.point_velocity),
                                  &g.values[base + k * point_probe_width<Dim>()]);
            g.times.push_back(time_);
            g.next_time = next_after(g.interval);
        }
        for (auto& g : elevation_probes_) {
            if (!due(g.next_time, g.interval)) continue;
            const std::size_t base = g.values.size();
            const std::ptrdiff_t nl = static_cast<std::ptrdiff_t>(g.bases.size());
            g.values.resize(base + g.bases.size());
#pragma omp parallel for schedule(static)
            for (std::ptrdiff_t k = 0; k < nl; ++k)
                g.values[base + k] = free_surface_elevation(ps_, cells_, kernel, Vec<Dim>(g.bases[k] + time_ * g.base_velocity),
                                                            g.top, g.step);
            g.times.push_back(time_);
            g.next_time = next_after(g.interval);
        }
    });
    timings.probes += omp_get_wtime() - t0;
}

// The members defined here, for the two dimensions (the class itself is instantiated in
// simulation.cpp, which holds the rest of its members).
#define SPHLAB_SAMPLING_MEMBERS(Dim)                                              \
    template void Simulation<Dim>::add_point_probes(PointProbeGroup<Dim>);        \
    template void Simulation<Dim>::add_elevation_probes(ElevationProbeGroup<Dim>); \
    template void Simulation<Dim>::add_layer_force(LayerForceGroup<Dim>);         \
    template void Simulation<Dim>::set_diagnostics_interval(Real);                \
    template void Simulation<Dim>::record_body_forces(Real);                      \
    template void Simulation<Dim>::sample(bool);
SPHLAB_SAMPLING_MEMBERS(2)
SPHLAB_SAMPLING_MEMBERS(3)
#undef SPHLAB_SAMPLING_MEMBERS

}  // namespace sphlab

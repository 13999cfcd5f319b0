// Open boundaries (thesis Sec. 6.1): planar inlet and outlet zones with buffers of inflow and
// outflow particles, and the insertion/removal of particles where they cross a threshold.
//
// A zone is a box: along its normal axis it spans the buffer, from the threshold plane (where it
// meets the fluid domain) a breadth >= kernel support outwards; across, it spans [lower, upper).
// "depth" is the distance beyond the threshold into the buffer (negative inside the fluid domain).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sphlab/core/particles.hpp"
#include "sphlab/equations/equation_of_state.hpp"
#include "sphlab/neighbours/cell_list.hpp"
#include "sphlab/probes/probes.hpp"

namespace sphlab {

enum class OpenBoundaryType { inlet, outlet };
// Inlet density: held at the prescribed value; evolved by the continuity equation from the
// inflow-fluid and inflow-solid interactions (Fig. 6.2); or extrapolated from the interior.
enum class InletDensity { prescribed, continuity, extrapolated };
// Outlet: fluid crossing the threshold leaves the simulation (the thesis' true outlet), or stays
// in the buffer as outflow particles whose velocity is extrapolated from the interior and whose
// pressure is the outlet's (Lastiwka et al. 2009; Federico et al. 2012) until it leaves the buffer.
enum class OutletMode { remove, extrapolate };

template <int Dim>
struct OpenBoundaryZone {
    std::string name;
    OpenBoundaryType type = OpenBoundaryType::inlet;
    int axis = 0;          // normal axis
    int outward = 1;       // +1 or -1: the buffer lies on this side of the threshold along `axis`
    Real threshold = 0.0;  // coordinate of the plane between buffer and fluid domain (m)
    Real breadth = 0.0;    // buffer depth along the normal (m)
    Vec<Dim> lower = Vec<Dim>::Zero();  // transverse extent; the normal-axis entries are unused
    Vec<Dim> upper = Vec<Dim>::Zero();
    Real density = 1000.0;  // prescribed density (kg/m^3): inlet, or outlet pressure through Eq. 2.28
    InletDensity inlet_density = InletDensity::prescribed;
    OutletMode outlet_mode = OutletMode::remove;
    bool extrapolate_pressure = false;  // outlet "extrapolate": density from the interior too, not `density`

    Real depth(const Vec<Dim>& x) const { return outward * (x[axis] - threshold); }
    bool spans(const Vec<Dim>& x) const {
        for (int a = 0; a < Dim; ++a)
            if (a != axis && (x[a] < lower[a] || x[a] >= upper[a])) return false;
        return true;
    }
    // The mirror image of x across the threshold plane (a point inside the fluid domain).
    Vec<Dim> mirror(const Vec<Dim>& x) const {
        Vec<Dim> m = x;
        m[axis] = 2.0 * threshold - x[axis];
        return m;
    }
};

// Cumulative totals of one zone since t = 0. Mass counts fluid entering (mass_in) or leaving
// (mass_out) the fluid domain through the zone; created/deleted count array insertions/removals.
struct OpenBoundaryCounters {
    std::int64_t created = 0, deleted = 0;
    Real mass_in = 0.0, mass_out = 0.0;
};

template <int Dim>
class OpenBoundaries {
public:
    bool empty() const { return zones_.empty(); }
    const std::vector<OpenBoundaryZone<Dim>>& zones() const { return zones_; }
    const std::vector<OpenBoundaryCounters>& counters() const { return counters_; }
    std::vector<OpenBoundaryCounters>& counters() { return counters_; }
    std::int64_t next_id() const { return next_id_; }
    std::int64_t stray_deleted() const { return stray_deleted_; }
    void set_stray_deleted(std::int64_t n) { stray_deleted_ = n; }
    void set_next_id(std::int64_t id) { next_id_ = id; }

    // Adds a zone after checking it against the kernel support and the domain; throws
    // std::invalid_argument naming the field at fault.
    void add(const OpenBoundaryZone<Dim>& zone, Real support, const Vec<Dim>& domain_lower,
             const Vec<Dim>& domain_upper, ParticleSet<Dim>& ps);

    // The insertion/removal pass of Sec. 6.1 / Fig. 6.2, run before the cell sort: inflow
    // particles past the threshold become fluid and a copy re-enters the buffer one breadth
    // back; fluid past an outlet threshold is removed or becomes outflow; outflow leaving its
    // buffer is removed. O(N) classification in parallel, O(1) per event. Also resets
    // prescribed inflow densities. Returns true if the particle count changed.
    bool update(ParticleSet<Dim>& ps, const TaitEOS& eos);

    // Extrapolated buffer states (outflow particles; inflow density where asked): Shepard
    // interpolation of the fluid at the particle's mirror point. Needs the current cell list.
    template <class Kernel>
    void extrapolate(ParticleSet<Dim>& ps, const CellList<Dim>& cells, const Kernel& kernel, const TaitEOS& eos) const;

private:
    int zone_of_buffer(const ParticleSet<Dim>& ps, std::size_t i) const;

    std::vector<OpenBoundaryZone<Dim>> zones_;
    std::vector<OpenBoundaryCounters> counters_;
    std::int64_t next_id_ = 0;
    std::int64_t stray_deleted_ = 0;
    bool any_extrapolated_ = false;
    std::vector<std::uint8_t> action_;  // per particle, scratch
    std::vector<std::int16_t> zone_;    // per particle, scratch
    std::vector<std::uint32_t> events_;
};

// Least fluid kernel sum (sum V W) at a mirror point to extrapolate from; 1 is a full support.
inline constexpr Real kMinKernelSum = 0.1;

template <int Dim>
template <class Kernel>
void OpenBoundaries<Dim>::extrapolate(ParticleSet<Dim>& ps, const CellList<Dim>& cells, const Kernel& kernel,
                                      const TaitEOS& eos) const {
    if (!any_extrapolated_) return;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(ps.size());
#pragma omp parallel for schedule(dynamic, 256)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        const std::uint8_t k = ps.kind[i];
        if (!is_buffer(k)) continue;
        const int z = zone_of_buffer(ps, static_cast<std::size_t>(i));
        if (z < 0) continue;
        const auto& zone = zones_[z];
        const bool outflow = k == static_cast<std::uint8_t>(ParticleKind::outflow);
        if (!outflow && zone.inlet_density != InletDensity::extrapolated) continue;
        Real values[point_probe_width<Dim>()];
        interpolate_point(ps, cells, kernel, zone.mirror(ps.position[i]), values);
        // Too little fluid near the mirror point (a splash, a drying film) to extrapolate from:
        // keep the previous state. Below 1e-12 interpolate_point returns NaN values.
        if (!(values[2] >= kMinKernelSum)) continue;
        if (outflow) {
            // Velocity from the interior, pressure held at the outlet's: extrapolating both would
            // leave the pressure level of the domain undetermined (it drifts and chokes the flow).
            for (int a = 0; a < Dim; ++a) ps.velocity[i][a] = values[3 + a];
            ps.density[i] = zone.extrapolate_pressure ? values[1] : zone.density;
            ps.pressure[i] = eos.pressure(ps.density[i]);
        } else {
            ps.density[i] = values[1];
            ps.pressure[i] = eos.pressure(values[1]);
        }
    }
}

extern template class OpenBoundaries<2>;
extern template class OpenBoundaries<3>;

}  // namespace sphlab

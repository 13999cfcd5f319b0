#include "sphlab/boundaries/open_boundary.hpp"

#include <algorithm>
#include <cmath>

#include "sphlab/core/require.hpp"

namespace sphlab {

namespace {

enum Action : std::uint8_t { none = 0, inflow_to_fluid, erase, fluid_to_outflow, outflow_to_fluid };

constexpr std::uint8_t kind_code(ParticleKind k) { return static_cast<std::uint8_t>(k); }

}  // namespace

template <int Dim>
void OpenBoundaries<Dim>::add(const OpenBoundaryZone<Dim>& zone, Real support, const Vec<Dim>& domain_lower,
                              const Vec<Dim>& domain_upper, ParticleSet<Dim>& ps) {
    const std::string f = "open boundary '" + zone.name + "'";
    require(zone.axis >= 0 && zone.axis < Dim, f + " axis", "must be a coordinate axis");
    require(zone.outward == 1 || zone.outward == -1, f + " outward", "must be +1 or -1");
    require(std::isfinite(zone.threshold) && std::isfinite(zone.breadth), f, "threshold and breadth must be finite");
    // A thinner buffer would leave fluid next to the threshold with a truncated kernel (Sec. 6.1).
    require(zone.breadth >= support * (1.0 - 1e-9), f + " breadth",
            "must be at least the kernel support 2h = " + std::to_string(support) + " m");
    require(zone.type == OpenBoundaryType::outlet || zone.density > 0.0, f + " density", "must be positive");
    for (int a = 0; a < Dim; ++a) {
        if (a == zone.axis) continue;
        require(zone.lower[a] < zone.upper[a], f + " lower/upper", "the transverse extent is empty");
    }
    const Real outer = zone.threshold + zone.outward * zone.breadth;
    const Real lo = std::min(zone.threshold, outer), hi = std::max(zone.threshold, outer);
    require(lo >= domain_lower[zone.axis] && hi <= domain_upper[zone.axis], f,
            "the buffer must lie inside the domain along its normal axis");
    zones_.push_back(zone);
    counters_.emplace_back();
    any_extrapolated_ = any_extrapolated_ || (zone.type == OpenBoundaryType::outlet && zone.outlet_mode == OutletMode::extrapolate) ||
                        (zone.type == OpenBoundaryType::inlet && zone.inlet_density == InletDensity::extrapolated);
    std::int64_t max_id = -1;
    for (const auto id : ps.id) max_id = std::max(max_id, id);
    next_id_ = std::max(next_id_, max_id + 1);
    // Head room so that inserting particles rarely reallocates.
    const std::size_t n = ps.size();
    if (ps.position.capacity() < n + n / 2 + 1024) ps.reserve(2 * n + 1024);
}

// The zone a buffer particle belongs to: an inlet for inflow, an outlet for outflow particles,
// spanning it transversally and less than a breadth on the fluid side of its threshold. -1: none.
template <int Dim>
int OpenBoundaries<Dim>::zone_of_buffer(const ParticleSet<Dim>& ps, std::size_t i) const {
    const auto want = ps.kind[i] == kind_code(ParticleKind::inflow) ? OpenBoundaryType::inlet : OpenBoundaryType::outlet;
    const Vec<Dim>& x = ps.position[i];
    for (std::size_t z = 0; z < zones_.size(); ++z) {
        const auto& zone = zones_[z];
        if (zone.type == want && zone.spans(x) && zone.depth(x) > -zone.breadth) return static_cast<int>(z);
    }
    return -1;
}

template <int Dim>
bool OpenBoundaries<Dim>::update(ParticleSet<Dim>& ps, const TaitEOS& eos) {
    if (zones_.empty()) return false;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(ps.size());
    action_.resize(ps.size());
    zone_.resize(ps.size());
    const int nz = static_cast<int>(zones_.size());

#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        const std::uint8_t k = ps.kind[i];
        const Vec<Dim>& x = ps.position[i];
        std::uint8_t act = none;
        std::int16_t where = -1;
        if (is_fluid(k)) {
            for (int z = 0; z < nz; ++z) {
                const auto& zone = zones_[z];
                if (zone.depth(x) <= 0.0 || !zone.spans(x)) continue;
                where = static_cast<std::int16_t>(z);
                // Fluid flowing back into an inlet buffer, or out through a true outlet, leaves.
                act = (zone.type == OpenBoundaryType::outlet && zone.outlet_mode == OutletMode::extrapolate)
                          ? fluid_to_outflow : erase;
                break;
            }
        } else if (is_buffer(k)) {
            const int z = zone_of_buffer(ps, static_cast<std::size_t>(i));
            where = static_cast<std::int16_t>(z);
            if (z < 0 || zones_[z].depth(x) > zones_[z].breadth) act = erase;  // left its buffer
            else if (zones_[z].depth(x) < 0.0)
                act = (k == kind_code(ParticleKind::inflow)) ? inflow_to_fluid : outflow_to_fluid;
            else if (k == kind_code(ParticleKind::inflow) && zones_[z].inlet_density == InletDensity::prescribed) {
                ps.density[i] = zones_[z].density;
                ps.pressure[i] = eos.pressure(zones_[z].density);
            }
        }
        action_[i] = act;
        zone_[i] = where;
    }

    events_.clear();
    for (std::ptrdiff_t i = 0; i < n; ++i)
        if (action_[i] != none) events_.push_back(static_cast<std::uint32_t>(i));
    if (events_.empty()) return false;

    // Kind changes and insertions first (they keep indices), removals last, from the back.
    bool count_changed = false;
    for (const std::uint32_t i : events_) {
        const std::int16_t z = zone_[i];
        auto& c = counters_[z >= 0 ? z : 0];
        switch (action_[i]) {
            case inflow_to_fluid: {
                const auto& zone = zones_[z];
                ps.kind[i] = kind_code(ParticleKind::fluid);
                c.mass_in += ps.mass[i];
                // The inflow particle re-enters the buffer one breadth back (Sec. 6.1, step 3).
                const std::size_t j = ps.append_copy(i);
                ps.kind[j] = kind_code(ParticleKind::inflow);
                ps.position[j][zone.axis] += zone.outward * zone.breadth;
                if (ps.with_reference_position) ps.reference_position[j] = ps.position[j];
                ps.id[j] = next_id_++;
                // Re-entering particles start from the inlet density in every mode, so that with
                // "continuity" the density only evolves during one transit of the buffer and
                // cannot drift from one recycling to the next.
                ps.density[j] = zone.density;
                ps.pressure[j] = eos.pressure(zone.density);
                if (ps.with_verlet_memory) {
                    ps.density_previous[j] = ps.density[j];
                    ps.velocity_previous[j] = ps.velocity[j];
                }
                ++c.created;
                count_changed = true;
                break;
            }
            case fluid_to_outflow:
                ps.kind[i] = kind_code(ParticleKind::outflow);
                c.mass_out += ps.mass[i];
                break;
            case outflow_to_fluid:
                ps.kind[i] = kind_code(ParticleKind::fluid);
                c.mass_in += ps.mass[i];
                break;
            default:
                break;
        }
    }
    for (auto it = events_.rbegin(); it != events_.rend(); ++it) {
        const std::uint32_t i = *it;
        if (action_[i] != erase) continue;
        const std::int16_t z = zone_[i];
        if (z >= 0) {
            auto& c = counters_[z];
            if (is_fluid(ps.kind[i])) c.mass_out += ps.mass[i];
            ++c.deleted;
        } else {
            ++stray_deleted_;  // a buffer particle that drifted sideways out of every zone
        }
        ps.erase_unordered(i);
        count_changed = true;
    }
    return count_changed;
}

template class OpenBoundaries<2>;
template class OpenBoundaries<3>;

}  // namespace sphlab

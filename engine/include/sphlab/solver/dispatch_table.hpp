// The explicit table of supported physics combinations. Each row instantiates one loop; adding a
// feature means adding rows here, nowhere else. Included only by dispatch_<dim>d.cpp.
#pragma once

#include <sstream>
#include <stdexcept>

#include "sphlab/kernels/cubic_spline.hpp"
#include "sphlab/kernels/wendland.hpp"
#include "sphlab/solver/dispatch.hpp"
#include "sphlab/solver/interaction_half_pairs.hpp"

namespace sphlab {

template <int Dim>
struct DispatchRow {
    PhysicsChoice choice;
    InteractionFn<Dim> fn;
    InteractionFn<Dim> gather;  // the gather form of the same loop (tests compare the two)
};

template <int Dim, template <int> class K, ViscosityType V, bool D, bool S>
constexpr DispatchRow<Dim> row(KernelType k) {
    using F = Features<V, D, S>;
    constexpr InteractionFn<Dim> gather = &compute_interactions<Dim, K<Dim>, F>;
    if constexpr (half_pairs_support<F>)  // the rows the half-pair loop covers
        return {{k, V, D, S}, &compute_interactions_half_pairs<Dim, K<Dim>, F>, gather};
    else
        return {{k, V, D, S}, gather, gather};
}

template <int Dim>
const DispatchRow<Dim>* dispatch_table(std::size_t& count) {
    using VT = ViscosityType;
    constexpr KernelType wend = KernelType::wendland, cubic = KernelType::cubic_spline;
    static const DispatchRow<Dim> table[] = {
        //        kernel     viscosity       diffusion shifting
        row<Dim, WendlandC2, VT::none,       false, false>(wend),
        row<Dim, WendlandC2, VT::none,       true,  false>(wend),
        row<Dim, WendlandC2, VT::none,       false, true >(wend),
        row<Dim, WendlandC2, VT::none,       true,  true >(wend),
        row<Dim, WendlandC2, VT::artificial, false, false>(wend),
        row<Dim, WendlandC2, VT::artificial, true,  false>(wend),
        row<Dim, WendlandC2, VT::artificial, false, true >(wend),
        row<Dim, WendlandC2, VT::artificial, true,  true >(wend),
        row<Dim, WendlandC2, VT::laminar,    false, false>(wend),
        row<Dim, WendlandC2, VT::laminar,    true,  false>(wend),
        row<Dim, WendlandC2, VT::laminar,    false, true >(wend),
        row<Dim, WendlandC2, VT::laminar,    true,  true >(wend),
        row<Dim, WendlandC2, VT::laminar_sps, false, false>(wend),
        row<Dim, WendlandC2, VT::laminar_sps, true,  false>(wend),
        row<Dim, WendlandC2, VT::laminar_sps, true,  true >(wend),
        row<Dim, CubicSpline, VT::artificial, true, false>(cubic),
        row<Dim, CubicSpline, VT::laminar,    true, false>(cubic),
        row<Dim, CubicSpline, VT::laminar,    false, true>(cubic),
    };
    count = sizeof(table) / sizeof(table[0]);
    return table;
}

template <int Dim>
const DispatchRow<Dim>& row_from_table(const PhysicsChoice& c) {
    std::size_t count = 0;
    const DispatchRow<Dim>* table = dispatch_table<Dim>(count);
    for (std::size_t k = 0; k < count; ++k) {
        const PhysicsChoice& t = table[k].choice;
        if (t.kernel == c.kernel && t.viscosity == c.viscosity && t.density_diffusion == c.density_diffusion &&
            t.shifting == c.shifting)
            return table[k];
    }
    std::ostringstream msg;
    msg << "unsupported physics combination " << describe(c) << " in " << Dim << "-D; supported:";
    for (std::size_t k = 0; k < count; ++k) msg << "\n  " << describe(table[k].choice);
    throw std::invalid_argument(msg.str());
}

}  // namespace sphlab

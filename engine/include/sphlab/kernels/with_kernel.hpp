// Calls fn(kernel) with the kernel a run chose, for the cold paths (probes, the open boundaries'
// extrapolation): a switch per call is enough there. The force loop gets its kernel as a template
// parameter instead, from the dispatch table (solver/dispatch_table.hpp).
#pragma once

#include "sphlab/core/config.hpp"
#include "sphlab/kernels/cubic_spline.hpp"
#include "sphlab/kernels/wendland.hpp"

namespace sphlab {

template <int Dim, class Fn>
void with_kernel(KernelType type, Real h, Fn&& fn) {
    if (type == KernelType::wendland) fn(WendlandC2<Dim>(h));
    else fn(CubicSpline<Dim>(h));
}

}  // namespace sphlab

// Compile-time physics switches of the interaction loop ("unused physics costs nothing").
#pragma once

#include "sphlab/core/config.hpp"

namespace sphlab {

template <ViscosityType Viscosity, bool DensityDiffusion, bool Shifting>
struct Features {
    static constexpr ViscosityType viscosity = Viscosity;
    static constexpr bool density_diffusion = DensityDiffusion;
    static constexpr bool shifting = Shifting;
};

}  // namespace sphlab

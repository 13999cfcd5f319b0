// The one place where run-time physics options become a compiled interaction loop.
#pragma once

#include <string>

#include "sphlab/core/config.hpp"
#include "sphlab/solver/interaction.hpp"

namespace sphlab {

struct PhysicsChoice {
    KernelType kernel;
    ViscosityType viscosity;
    bool density_diffusion;
    bool shifting;
};

std::string describe(const PhysicsChoice& choice);

// Returns the specialised loop for this combination, or throws std::invalid_argument naming the
// combination and the supported table. Defined in dispatch_2d.cpp / dispatch_3d.cpp.
template <int Dim>
InteractionFn<Dim> select_interaction(const PhysicsChoice& choice);
// The gather form of the same loop (interaction.hpp), which the selected loop is for scenes the
// half-pair form does not cover; for tests that compare the two forms.
template <int Dim>
InteractionFn<Dim> select_gather_interaction(const PhysicsChoice& choice);

}  // namespace sphlab

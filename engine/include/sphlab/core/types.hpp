// Basic numeric types shared by the whole engine.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace sphlab {

using Real = double;

// A spatial vector; Dim is 2 (x, z) or 3 (x, y, z). The last component is vertical.
template <int Dim>
using Vec = Eigen::Matrix<Real, Dim, 1>;

// What a particle is. Boundary particles are dynamic boundary particles (Sec. 2.5.1).
enum class ParticleKind : std::uint8_t {
    fluid = 0,
    fixed_boundary = 1,
    moving_boundary = 2,
};

inline bool is_fluid(std::uint8_t kind) { return kind == static_cast<std::uint8_t>(ParticleKind::fluid); }

}  // namespace sphlab

// Basic numeric types shared by the whole engine.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace sphlab {

using Real = double;

// A spatial vector; Dim is 2 (x, z) or 3 (x, y, z). The last component is vertical.
template <int Dim>
using Vec = Eigen::Matrix<Real, Dim, 1>;

// A symmetric tensor by its independent components: (xx, zz, xz) in 2-D, (xx, yy, zz, xy, xz, yz)
// in 3-D (see sphlab/equations/sps.hpp).
template <int Dim>
using SymTensor = Eigen::Matrix<Real, Dim * (Dim + 1) / 2, 1>;

// What a particle is. Boundary particles are dynamic boundary particles (Sec. 2.5.1); inflow
// and outflow particles live in the buffers of open boundaries (Sec. 6.1).
enum class ParticleKind : std::uint8_t {
    fluid = 0,
    fixed_boundary = 1,
    moving_boundary = 2,
    inflow = 3,
    outflow = 4,
};

inline bool is_fluid(std::uint8_t kind) { return kind == static_cast<std::uint8_t>(ParticleKind::fluid); }
inline bool is_wall(std::uint8_t kind) { return kind == 1 || kind == 2; }
inline bool is_inflow(std::uint8_t kind) { return kind == static_cast<std::uint8_t>(ParticleKind::inflow); }
inline bool is_outflow(std::uint8_t kind) { return kind == static_cast<std::uint8_t>(ParticleKind::outflow); }
// Buffer particles move kinematically with the velocity they are given (prescribed or extrapolated).
inline bool is_buffer(std::uint8_t kind) { return kind == 3 || kind == 4; }

}  // namespace sphlab

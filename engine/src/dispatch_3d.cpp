#include "sphlab/solver/dispatch_table.hpp"

namespace sphlab {
template <>
InteractionFn<3> select_interaction<3>(const PhysicsChoice& choice) { return row_from_table<3>(choice).fn; }
template <>
InteractionFn<3> select_gather_interaction<3>(const PhysicsChoice& choice) {
    return row_from_table<3>(choice).gather;
}
}  // namespace sphlab

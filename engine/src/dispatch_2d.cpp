#include "sphlab/solver/dispatch_table.hpp"

namespace sphlab {
template <>
InteractionFn<2> select_interaction<2>(const PhysicsChoice& choice) { return row_from_table<2>(choice).fn; }
template <>
InteractionFn<2> select_gather_interaction<2>(const PhysicsChoice& choice) {
    return row_from_table<2>(choice).gather;
}
}  // namespace sphlab

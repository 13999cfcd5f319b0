#include "sphlab/solver/dispatch_table.hpp"

namespace sphlab {
template <>
InteractionFn<3> select_interaction<3>(const PhysicsChoice& choice) { return select_from_table<3>(choice); }
}  // namespace sphlab

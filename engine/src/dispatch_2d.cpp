#include "sphlab/solver/dispatch_table.hpp"

namespace sphlab {
template <>
InteractionFn<2> select_interaction<2>(const PhysicsChoice& choice) { return select_from_table<2>(choice); }
}  // namespace sphlab

// The engine's check of a parameter: a clear exception naming the parameter and what it must be
// (pybind11 turns std::invalid_argument into Python's ValueError).
#pragma once

#include <stdexcept>
#include <string>

namespace sphlab {

inline void require(bool ok, const std::string& field, const std::string& what) {
    if (!ok) throw std::invalid_argument(field + ": " + what);
}

}  // namespace sphlab

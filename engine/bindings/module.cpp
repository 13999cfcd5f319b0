// sphlab._engine: the compiled engine. Each subsystem binds itself in bind_<subsystem>.cpp.
#include "common.hpp"

#ifndef SPHLAB_VERSION
#define SPHLAB_VERSION "0.0.0"
#endif

PYBIND11_MODULE(_engine, m) {
    m.doc() = "Compiled weakly-compressible SPH engine of sphlab";
    m.attr("__version__") = SPHLAB_VERSION;
    m.attr("compiler_flags") = SPHLAB_COMPILER_FLAGS;
    sphlab::bindings::bind_kernels(m);
    sphlab::bindings::bind_neighbours(m);
    sphlab::bindings::bind_config(m);
    sphlab::bindings::bind_boundaries(m);
    sphlab::bindings::bind_simulation(m);
}

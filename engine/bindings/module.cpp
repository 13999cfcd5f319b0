// sphlab._engine: the compiled engine. Each subsystem binds itself in bind_<subsystem>.cpp.
#include "common.hpp"
#include "sphlab/core/vector_isa.hpp"

#ifndef SPHLAB_VERSION
#define SPHLAB_VERSION "0.0.0"
#endif

PYBIND11_MODULE(_engine, m) {
    m.doc() = "Compiled weakly-compressible SPH engine of sphlab";
    m.attr("__version__") = SPHLAB_VERSION;
    m.attr("compiler_flags") = SPHLAB_COMPILER_FLAGS;
    m.def("vector_isa", [] { return std::string(sphlab::vector_isa_name(sphlab::vector_isa())); },
          "The instruction set the vectorised loops run with: 'avx2' where the CPU has it, else 'baseline'.");
    m.def("set_vector_isa", &sphlab::set_vector_isa, pybind11::arg("name"),
          "Run the vectorised loops with 'baseline' (SSE2) or 'avx2' code, for the whole process "
          "(benchmarks and tests; results are the same bitwise). ValueError if unavailable.");
    sphlab::bindings::bind_kernels(m);
    sphlab::bindings::bind_neighbours(m);
    sphlab::bindings::bind_threads(m);  // before the config, which holds the governor's settings
    sphlab::bindings::bind_config(m);
    sphlab::bindings::bind_boundaries(m);
    sphlab::bindings::bind_simulation(m);
}

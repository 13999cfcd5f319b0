// The thread governor of adapt_threads runs (core/thread_governor.hpp), bound for its tests: its
// decisions from given run-queue waits, and this thread's wait as the kernel reports it.
#include "common.hpp"
#include "sphlab/core/thread_governor.hpp"

namespace sphlab::bindings {

void bind_threads(py::module_& m) {
    using G = ThreadGovernor;
    py::class_<G>(m, "ThreadGovernor",
                  "How many threads an adapt_threads run uses: after two windows in a row in which a thread "
                  "waited in its core's run queue more than contended_fraction of the window, the team "
                  "drops one thread per such thread; a "
                  "reduced team tries the full count again after a probe interval that doubles while the "
                  "contention stays.")
        .def(py::init([](int max_threads, double window, double contended_fraction, double first_probe,
                         double longest_probe) {
                 if (max_threads < 1) throw py::value_error("max_threads must be >= 1");
                 if (!(window > 0.0) || !(contended_fraction > 0.0) || !(first_probe > 0.0) ||
                     !(longest_probe >= first_probe))
                     throw py::value_error("window, contended_fraction and first_probe must be positive, "
                                           "longest_probe >= first_probe");
                 ThreadGovernorSettings s;
                 s.window = window; s.contended_fraction = contended_fraction;
                 s.first_probe = first_probe; s.longest_probe = longest_probe;
                 return G(max_threads, s);
             }),
             py::arg("max_threads"), py::arg("window") = ThreadGovernorSettings{}.window,
             py::arg("contended_fraction") = ThreadGovernorSettings{}.contended_fraction,
             py::arg("first_probe") = ThreadGovernorSettings{}.first_probe,
             py::arg("longest_probe") = ThreadGovernorSettings{}.longest_probe)
        .def_property_readonly("threads", &G::threads)
        .def_property_readonly("max_threads", &G::max_threads)
        .def_property_readonly("reductions", &G::reductions)
        .def_property_readonly("probes", &G::probes)
        .def("due", &G::due, py::arg("now"), "Whether the current window has run its length at wall time now (s).")
        .def("start_window", &G::start_window, py::arg("now"), py::arg("waits"),
             "Start a window at now with each thread's total run-queue wait so far (s).")
        .def("observe", &G::observe, py::arg("now"), py::arg("waits"),
             "End the window at now (waits as for start_window) and return the next window's thread count.");
    m.def("thread_run_queue_wait", &thread_run_queue_wait,
          "This thread's time runnable but waiting for a CPU since it started (s), from "
          "/proc/thread-self/schedstat; negative where the kernel does not report it.");
}

}  // namespace sphlab::bindings

// The thread governor of adapt_threads runs (core/thread_governor.hpp), bound for its tests: its
// decisions from given run-queue waits, and this thread's wait as the kernel reports it.
#include "common.hpp"
#include "sphlab/core/run_queue_wait.hpp"
#include "sphlab/core/thread_governor.hpp"

namespace sphlab::bindings {

void bind_threads(py::module_& m) {
    using S = ThreadGovernorSettings;
    py::class_<S>(m, "ThreadGovernorSettings", "How an adapt_threads run decides its thread count (seconds).")
        .def(py::init<>())
        .def_readwrite("window", &S::window, "s between decisions")
        .def_readwrite("contended_fraction", &S::contended_fraction,
                       "a thread's run-queue wait over a window's length that counts as contended "
                       "(<= 0: every window does, for tests of a changing count)")
        .def_readwrite("first_probe", &S::first_probe, "s at a reduced count before the full team is tried again")
        .def_readwrite("longest_probe", &S::longest_probe, "the probe interval doubles up to this")
        .def_readwrite("confirm_windows", &S::confirm_windows, "contended windows in a row before a cut");
    using G = ThreadGovernor;
    py::class_<G>(m, "ThreadGovernor",
                  "How many threads an adapt_threads run uses: after confirm_windows windows in a row in "
                  "which a thread waited in its core's run queue more than contended_fraction of the "
                  "window, the team drops one thread per such thread; a reduced team tries the full "
                  "count again after a probe interval that doubles while the contention stays.")
        .def(py::init<int, S>(), py::arg("max_threads"), py::arg("settings") = S{})
        .def_property_readonly("threads", &G::threads)
        .def_property_readonly("max_threads", &G::max_threads)
        .def_property_readonly("reductions", &G::reductions)
        .def_property_readonly("probes", &G::probes)
        .def("due", &G::due, py::arg("now"), "Whether the current window has run its length at time now (s).")
        .def("start_window", &G::start_window, py::arg("now"), py::arg("waits"),
             "Start a window at now with each thread's total run-queue wait so far (s).")
        .def("observe", &G::observe, py::arg("now"), py::arg("waits"),
             "End the window at now (waits as for start_window) and return the next window's thread count.");
    m.def("omp_max_threads", [] { return omp_get_max_threads(); },
          "The calling thread's OpenMP thread count for its next parallel region (omp_get_max_threads).");
    m.def("thread_run_queue_wait", &thread_run_queue_wait,
          "This thread's time runnable but waiting for a CPU since it started (s), from "
          "/proc/thread-self/schedstat; negative where there is no such file.");
    m.def("kernel_reports_run_queue_waits", &kernel_reports_run_queue_waits,
          "Whether the kernel reports run-queue waits (else adapt_threads keeps the count fixed).");
}

}  // namespace sphlab::bindings

// How long threads have waited for a CPU: what the thread governor (thread_governor.hpp) reads.
#pragma once

#include <cstdio>
#include <vector>

#include <omp.h>

namespace sphlab {

// This thread's schedstat line, /proc/thread-self/schedstat (Linux): time on a CPU and time
// runnable but waiting for one (ns); false where there is no such file.
inline bool read_schedstat(unsigned long long& run_ns, unsigned long long& wait_ns) {
    std::FILE* f = std::fopen("/proc/thread-self/schedstat", "r");
    if (f == nullptr) return false;
    const int got = std::fscanf(f, "%llu %llu", &run_ns, &wait_ns);
    std::fclose(f);
    return got == 2;
}

// This thread's time runnable but waiting for a CPU since it started (s); negative where the
// kernel has no schedstat file. (A thread started less than a tick ago may read 0 for both.)
inline double thread_run_queue_wait() {
    unsigned long long run_ns = 0, wait_ns = 0;
    return read_schedstat(run_ns, wait_ns) ? 1e-9 * static_cast<double>(wait_ns) : -1.0;
}

// Whether the kernel reports run-queue waits: called from a thread that has run a while (a
// kernel without scheduler statistics writes zeros).
inline bool kernel_reports_run_queue_waits() {
    unsigned long long run_ns = 0, wait_ns = 0;
    return read_schedstat(run_ns, wait_ns) && run_ns > 0;
}

// Each thread's run-queue wait so far, read by a team of `team` threads: thread i's in entry i
// (negative where unreported or where the team came out smaller). libgomp keeps the OS thread
// behind a team slot while the team's size stays the same; the governor starts a new window at
// every change of size.
inline std::vector<double> team_run_queue_waits(int team) {
    std::vector<double> waits(static_cast<std::size_t>(team), -1.0);
#pragma omp parallel num_threads(team)
    {
        const int i = omp_get_thread_num();
        if (i < team) waits[static_cast<std::size_t>(i)] = thread_run_queue_wait();
    }
    return waits;
}

}  // namespace sphlab

// How many threads a run's next steps use, when it may adapt the count (SimConfig::adapt_threads).
//
// A thread that shares its core with another process waits in that core's run queue, and at each
// of the step's barriers the whole team waits for it. So every window (about 50 ms of wall time)
// each thread reads how long it has waited in a run queue (the kernel's schedstat), and each thread
// that waited more than a fifth of the window counts as contended. After two such windows in a row
// (so that a burst of a few milliseconds is not taken for a process that stays) the team drops one
// thread per contended thread. A reduced team tries the full count again after a probe interval
// (0.5 s, doubled each time the probe meets the contention again, up to 8 s) and keeps it when a
// window of the full team shows none. The readers are in run_queue_wait.hpp; the clock is the
// caller's (Simulation counts only time spent advancing). Results do not depend on the thread
// count (tests/test_determinism.py), so the count changes only the speed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sphlab/core/require.hpp"

namespace sphlab {

struct ThreadGovernorSettings {
    double window = 0.05;             // s between decisions
    double contended_fraction = 0.2;  // a thread's run-queue wait over a window's length that counts as
                                      // contended (<= 0: every window does; for tests of a changing count)
    double first_probe = 0.5;         // s at a reduced count before the full team is tried again
    double longest_probe = 8.0;       // the probe interval doubles up to this
    int confirm_windows = 2;          // contended windows in a row before the team is cut
};

class ThreadGovernor {
public:
    explicit ThreadGovernor(int max_threads, ThreadGovernorSettings settings = {})
        : s_(settings), max_(max_threads), threads_(max_threads), probe_interval_(settings.first_probe) {
        require(max_threads >= 1, "max_threads", "must be >= 1");
        require(s_.window > 0.0 && std::isfinite(s_.window), "thread_governor.window", "must be positive (s)");
        require(std::isfinite(s_.contended_fraction), "thread_governor.contended_fraction", "must be finite");
        require(s_.first_probe > 0.0 && s_.longest_probe >= s_.first_probe && std::isfinite(s_.longest_probe),
                "thread_governor.first_probe/longest_probe", "must be positive, longest_probe >= first_probe");
        require(s_.confirm_windows >= 1, "thread_governor.confirm_windows", "must be >= 1");
    }

    int threads() const { return threads_; }
    double window() const { return s_.window; }
    int max_threads() const { return max_; }
    std::int64_t reductions() const { return reductions_; }  // times the team was cut
    std::int64_t probes() const { return probes_; }          // times the full team was tried again

    // Whether the window that started at the last observation has run its length at wall time `now`.
    bool due(double now) const { return now - window_start_ >= s_.window; }

    // Starts a window at `now` with each thread's total run-queue wait so far (thread i's in waits[i]);
    // windows before it no longer count towards a cut.
    void start_window(double now, const std::vector<double>& waits) {
        window_start_ = now;
        last_waits_ = waits;
        streak_ = 0;
    }

    // Ends the window at `now` (waits as for start_window, read by the team that ran it) and returns
    // the thread count for the next one; the next window starts here.
    int observe(double now, const std::vector<double>& waits) {
        const double wall = now - window_start_;
        const bool comparable = waits.size() == last_waits_.size() && wall > 0.0 && !unreported(waits) &&
                                !unreported(last_waits_);
        const bool every_window = s_.contended_fraction <= 0.0;  // (tests of a changing count)
        int contended = 0;
        if (comparable)
            for (std::size_t i = 0; i < waits.size(); ++i)
                if (every_window || waits[i] - last_waits_[i] > s_.contended_fraction * wall) ++contended;
        const int streak = comparable && contended > 0 ? streak_ + 1 : 0;
        start_window(now, waits);
        if (!comparable) return threads_;
        streak_ = streak;
        if (contended > 0 && threads_ > 1 && streak_ >= s_.confirm_windows) {
            if (probing_) probe_interval_ = std::min(2.0 * probe_interval_, s_.longest_probe);
            threads_ = std::max(1, threads_ - contended);
            probing_ = false;
            reduced_at_ = now;
            streak_ = 0;
            ++reductions_;
        } else if (threads_ < max_ && now - reduced_at_ >= probe_interval_) {
            threads_ = max_;
            probing_ = true;
            streak_ = 0;
            ++probes_;
        } else if (probing_ && threads_ == max_ && streak_ == 0) {
            probing_ = false;  // the full team ran a window without contention: keep it
            probe_interval_ = s_.first_probe;
        }
        return threads_;
    }

private:
    static bool unreported(const std::vector<double>& waits) {
        return std::any_of(waits.begin(), waits.end(), [](double w) { return w < 0.0; });
    }

    ThreadGovernorSettings s_;
    int max_;
    int threads_;
    double probe_interval_;
    double window_start_ = 0.0;  // no window yet (last_waits_ empty): the first observation only starts one
    double reduced_at_ = 0.0;
    bool probing_ = false;
    int streak_ = 0;  // contended windows in a row
    std::int64_t reductions_ = 0, probes_ = 0;
    std::vector<double> last_waits_;
};

}  // namespace sphlab

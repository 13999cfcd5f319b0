// What a thread that sleeps at a barrier costs on this host (no engine involved).
//
// Each round splits a small loop over the threads, then thread 0 alone does a short serial part
// (as the engine's time-step bookkeeping does between its parallel loops), then all go on. When
// the serial part outlasts libgomp's spin (GOMP_SPINCOUNT), the other thread goes to sleep and
// has to be woken; the round's extra time over a never-sleeping wait is that wake-up.
//
//   g++ -O2 -fopenmp tools/barrier_wake.cpp -o /tmp/barrier_wake
//   for p in "GOMP_SPINCOUNT=300" "GOMP_SPINCOUNT=300000" "OMP_WAIT_POLICY=ACTIVE"; do
//     env $p OMP_NUM_THREADS=2 /tmp/barrier_wake; done; OMP_NUM_THREADS=1 /tmp/barrier_wake
//
// Arguments (optional): loop length (20000), rounds (10000), serial part's length (5000).
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {
double touch(std::vector<double>& a, long begin, long end) {
    double sum = 0;
    for (long i = begin; i < end; ++i) {
        a[i] = std::sqrt(a[i] * 1.0000001 + 1.0);
        sum += a[i];
    }
    return sum;
}
}  // namespace

int main(int argc, char** argv) {
    const long n = argc > 1 ? std::atol(argv[1]) : 20000;
    const int rounds = argc > 2 ? std::atoi(argv[2]) : 10000;
    const long serial = argc > 3 ? std::atol(argv[3]) : 5000;
    std::vector<double> a(n, 1.0), b(serial + 1, 1.0);
    double sink = 0;
    const auto start = std::chrono::steady_clock::now();
    for (int r = 0; r < rounds; ++r) {
#pragma omp parallel for schedule(static) reduction(+ : sink)
        for (long i = 0; i < n; ++i) {
            a[i] = std::sqrt(a[i] * 1.0000001 + 1.0);
            sink += a[i];
        }
        sink += touch(b, 0, serial);  // the serial part: the team's other threads wait for it
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%d thread(s): %.1f us per round (%d rounds, loop %ld, serial part %ld; checksum %.6g)\n",
                omp_get_max_threads(), 1e6 * s / rounds, rounds, n, serial, sink);
    return 0;
}

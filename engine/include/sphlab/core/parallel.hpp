// The OpenMP schedule of the step's per-particle loops: the set-up and write-back loops of an
// interaction pass, the integrator's update, the sort's permutation. Each particle's work there is
// small and alike, and the loops are memory-bound.
//
// Benchmark lever SPHLAB_PARTICLE_CHUNK (python -m sphlab.bench_levers): 0 shares a loop out in
// equal halves (schedule(static)); n > 0 hands it out in chunks of n particles (schedule(dynamic,
// n)), so that when the host puts one thread aside, the other takes the rest of the loop instead
// of waiting for it at the loop's end.
#pragma once

#ifndef SPHLAB_PARTICLE_CHUNK
#define SPHLAB_PARTICLE_CHUNK 0
#endif

#if SPHLAB_PARTICLE_CHUNK > 0
#define SPHLAB_PARTICLE_SCHEDULE schedule(dynamic, SPHLAB_PARTICLE_CHUNK)
#else
#define SPHLAB_PARTICLE_SCHEDULE schedule(static)
#endif

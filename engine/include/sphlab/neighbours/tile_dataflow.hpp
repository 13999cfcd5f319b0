// Runs the coloured tiles of a half-pair pass (colour_tiles.hpp) without a barrier between the
// colours. The threads claim the tiles one at a time in colour order, and a tile starts once its
// predecessors (the tiles of a lower colour that may write to its points) are done. Two tiles
// that may write to one point then run in colour order, as colour by colour, so every point
// receives its terms in the same order on any number of threads; tiles that cannot meet run
// whenever a thread is free. A thread that finishes its share of one colour starts on the next,
// instead of waiting at a barrier for the slowest tile (or for a thread the host put aside).
// No deadlock: a tile's predecessors come earlier in the claim order, so they are claimed, by
// threads that wait only on tiles claimed before their own.
// SPHLAB_TILE_DATAFLOW=0 (benchmark variant, python -m sphlab.bench_levers) runs the colours
// one after the other, with a barrier after each.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#ifndef SPHLAB_TILE_DATAFLOW
#define SPHLAB_TILE_DATAFLOW 1
#endif

namespace sphlab {

class TileDataflow {
public:
    // Before the parallel region (one thread): a new pass over tile_count tiles.
    void begin(std::size_t tile_count) {
        if (tile_count > capacity_) {
            done_ = std::make_unique<std::atomic<std::uint32_t>[]>(tile_count);
            capacity_ = tile_count;
            reset();
        }
        if (++pass_ == 0) {  // (after 2^32 passes: a stale mark must never read as done)
            reset();
            pass_ = 1;
        }
        next_.store(0, std::memory_order_relaxed);
    }

    // Called by every thread of the parallel region: runs run(tile) on the tiles this thread
    // claims, each once its predecessors are done. Returns when every tile is claimed (the pass's
    // last tiles may still be running on other threads: a barrier must follow).
    template <class Tiles, class Run>
    void run(const Tiles& tiles, Run&& run) {
        const std::size_t count = tiles.tile_count();
        for (std::size_t k = next_.fetch_add(1, std::memory_order_relaxed); k < count;
             k = next_.fetch_add(1, std::memory_order_relaxed)) {
            const std::uint32_t tile = tiles.tile(k);
            for (const std::uint32_t before : tiles.predecessors(tile)) wait_for(before);
            run(tile);
            done_[tile].store(pass_);  // its sums are visible to whoever sees the mark
            if (sleepers_.load() > 0) {  // (seq_cst with the sleeper's count and look: one sees the other)
                { const std::lock_guard<std::mutex> hold(mutex_); }  // a sleeper is in wait() or sees the mark
                woken_.notify_all();
            }
        }
    }

private:
    // A short spin (the tile before is usually about to finish), then sleep until a tile is done:
    // the thread waited for may be sharing this core with another process, which a spinning (or
    // yielding) waiter would slow at every tile it hands over (measured: the jet smoke run 15x
    // slower beside another test process, with yielding).
    void wait_for(std::uint32_t tile) {
        for (int spin = 0; spin < spin_limit; ++spin) {
            if (done_[tile].load(std::memory_order_acquire) == pass_) return;
            pause();
        }
        sleepers_.fetch_add(1);
        {
            std::unique_lock<std::mutex> hold(mutex_);
            woken_.wait(hold, [&] { return done_[tile].load() == pass_; });
        }
        sleepers_.fetch_sub(1);
    }
    static void pause() {
#if defined(__x86_64__) || defined(__i386__)
        _mm_pause();
#endif
    }
    void reset() {
        for (std::size_t t = 0; t < capacity_; ++t) done_[t].store(0, std::memory_order_relaxed);
        pass_ = 0;
    }

    static constexpr int spin_limit = 1000;
    std::unique_ptr<std::atomic<std::uint32_t>[]> done_;  // per tile: the pass that finished it
    std::size_t capacity_ = 0;
    std::uint32_t pass_ = 0;
    std::atomic<std::size_t> next_{0};  // the next position in the claim order (ColourTiles::tile)
    std::atomic<int> sleepers_{0};     // threads asleep in wait_for, or about to be
    std::mutex mutex_;
    std::condition_variable woken_;
};

}  // namespace sphlab

// How the threads of a half-pair pass share one colour's tiles (colour_tiles.hpp): each thread
// first takes, front to back, the block of tiles whose points lie in its own static share of the
// storage (the share its per-particle loops update), then takes the tiles left in the other
// blocks from their backs. The threads stay balanced as with tiles handed out one by one, and a
// thread mostly touches the particles it owns, so fewer cache lines travel between cores. On
// this host the round trip of a line between the two cores moves between about 60 and 340 ns
// with where the hypervisor puts them, and at 340 ns the 2-thread dam break at 1e4 particles ran
// no faster than 1 thread when the tiles went out one by one (docs/performance.md, "Session 26").
// Which thread runs a tile does not change the results: the tiles of a colour write to disjoint
// particles.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "sphlab/neighbours/colour_tiles.hpp"

namespace sphlab {

template <int Dim>
class TileShare {
public:
    // One thread, before the pass: each thread's block of every colour, for `threads` threads
    // over n stored points (thread t's static share is [t n / threads, (t + 1) n / threads)).
    void plan(const ColourTiles<Dim>& tiles, std::size_t n, int threads) {
        threads_ = std::max(1, threads);
        const std::size_t colours = tiles.colour_count();
        const std::size_t count = colours * static_cast<std::size_t>(threads_);
        if (count > capacity_) {
            blocks_ = std::make_unique<Block[]>(count);
            capacity_ = count;
        }
        for (std::size_t q = 0; q < colours; ++q) {
            // A colour's tiles come in storage order of their first points (colour_tiles.hpp).
            std::size_t begin = tiles.colour_begin(q);
            const std::size_t last = tiles.colour_begin(q + 1);
            for (int t = 0; t < threads_; ++t) {
                const std::size_t share_end = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(threads_);
                std::size_t end = last;
                if (t + 1 < threads_) {
                    end = begin;
                    while (end < last && tiles.first_point(tiles.tile(end)) < share_end) ++end;
                }
                blocks_[q * static_cast<std::size_t>(threads_) + static_cast<std::size_t>(t)].range.store(
                    pack(static_cast<std::uint32_t>(begin), static_cast<std::uint32_t>(end)), std::memory_order_relaxed);
                begin = end;
            }
        }
    }

    // Every thread of the team (thread number `me`): runs run(tile) on the tiles of colour q it
    // claims; returns when no tile of the colour is left unclaimed (a barrier must follow).
    template <class Tiles, class Run>
    void run(const Tiles& tiles, std::size_t q, int me, Run&& run) {
        Block* colour = blocks_.get() + q * static_cast<std::size_t>(threads_);
        std::uint32_t k = 0;
        while (claim(colour[me], true, k)) run(tiles.tile(k));
        for (int s = 1; s < threads_; ++s) {
            Block& other = colour[(me + s) % threads_];
            while (claim(other, false, k)) run(tiles.tile(k));
        }
    }

private:
    // [front, back) of a block's positions in the colour order, in one word, so that the owner
    // taking the front and another thread taking the back never both take the last tile.
    struct alignas(64) Block {
        std::atomic<std::uint64_t> range{0};
    };
    static std::uint64_t pack(std::uint32_t front, std::uint32_t back) {
        return static_cast<std::uint64_t>(back) << 32 | front;
    }
    // Takes the block's first position (from_front) or its last into k; false once it is empty.
    static bool claim(Block& b, bool from_front, std::uint32_t& k) {
        std::uint64_t v = b.range.load(std::memory_order_relaxed);
        while (true) {
            const auto front = static_cast<std::uint32_t>(v), back = static_cast<std::uint32_t>(v >> 32);
            if (front >= back) return false;
            const std::uint64_t rest = from_front ? pack(front + 1, back) : pack(front, back - 1);
            if (b.range.compare_exchange_weak(v, rest, std::memory_order_relaxed)) {
                k = from_front ? front : back - 1;
                return true;
            }
        }
    }

    std::unique_ptr<Block[]> blocks_;
    std::size_t capacity_ = 0;
    int threads_ = 1;
};

}  // namespace sphlab

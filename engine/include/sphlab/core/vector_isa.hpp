// Which vector instructions the engine's vectorised loops use, chosen at run time by CPU feature,
// so that one portable build (baseline x86-64: SSE2) runs its hot loops with AVX2 where the CPU
// has it. run_vectorised(f, args...) calls f(tag, args...) compiled for the chosen instruction
// set: the AVX2 copy is f's body inlined whole (flatten) into a function compiled with
// target("avx2"), so no code built for AVX2 is shared with, or reachable from, the baseline path.
// FMA is not enabled with it: a fused multiply-add rounds once, so it would change results; with
// plain AVX2 each operation rounds as on the baseline and the results are the same bitwise.
// Build variant SPHLAB_VECTOR_DISPATCH=0 (python -m sphlab.bench_levers) compiles the baseline only.
#pragma once

#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#ifndef SPHLAB_VECTOR_DISPATCH
#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
#define SPHLAB_VECTOR_DISPATCH 1
#else
#define SPHLAB_VECTOR_DISPATCH 0
#endif
#endif

namespace sphlab {

enum class VectorIsa { baseline, avx2 };

namespace detail {
inline VectorIsa& selected_vector_isa() {
#if SPHLAB_VECTOR_DISPATCH
    static VectorIsa isa = __builtin_cpu_supports("avx2") ? VectorIsa::avx2 : VectorIsa::baseline;
#else
    static VectorIsa isa = VectorIsa::baseline;
#endif
    return isa;
}
}  // namespace detail

// Whether this build and this CPU can run the AVX2 copies.
inline bool vector_isa_available(VectorIsa isa) {
    if (isa == VectorIsa::baseline) return true;
#if SPHLAB_VECTOR_DISPATCH
    return __builtin_cpu_supports("avx2");
#else
    return false;
#endif
}

inline VectorIsa vector_isa() { return detail::selected_vector_isa(); }
inline const char* vector_isa_name(VectorIsa isa) { return isa == VectorIsa::avx2 ? "avx2" : "baseline"; }

// Selects the instruction set for the whole process (for benchmarks and the tests that compare
// the copies); the default is the best the CPU has.
inline void set_vector_isa(const std::string& name) {
    VectorIsa isa;
    if (name == "baseline") isa = VectorIsa::baseline;
    else if (name == "avx2") isa = VectorIsa::avx2;
    else throw std::invalid_argument("vector_isa: unknown instruction set '" + name + "'; use 'baseline' or 'avx2'");
    if (!vector_isa_available(isa))
        throw std::invalid_argument("vector_isa: 'avx2' is not available (this CPU lacks it, or the engine was built "
                                    "with SPHLAB_VECTOR_DISPATCH=0); use 'baseline'");
    detail::selected_vector_isa() = isa;
}

// The tag run_vectorised passes first: a loop may take a code path of its own per instruction
// set (if constexpr on the tag's value; the half-pair loop's pair terms need none).
template <VectorIsa Isa>
using VectorIsaTag = std::integral_constant<VectorIsa, Isa>;

#if SPHLAB_VECTOR_DISPATCH
template <class Fn, class... Args>
[[gnu::target("avx2"), gnu::flatten]] void run_avx2(Fn& f, Args&&... args) {
    f(VectorIsaTag<VectorIsa::avx2>{}, std::forward<Args>(args)...);
}
#endif

// (noinline: a caller that is itself flattened would otherwise take a copy of f's body at every
// call site, as it cannot take the AVX2 one; one call per loop costs nothing next to the loop.)
template <class Fn, class... Args>
[[gnu::flatten, gnu::noinline]] void run_baseline(Fn& f, Args&&... args) {
    f(VectorIsaTag<VectorIsa::baseline>{}, std::forward<Args>(args)...);
}

// f(tag, args...) for the selected instruction set: f's body compiled for it. Meant for small
// loops (each gets one copy per instruction set: code size and compile time).
template <class Fn, class... Args>
inline void run_vectorised(Fn& f, Args&&... args) {
#if SPHLAB_VECTOR_DISPATCH
    if (detail::selected_vector_isa() == VectorIsa::avx2) {
        run_avx2(f, std::forward<Args>(args)...);
        return;
    }
#endif
    run_baseline(f, std::forward<Args>(args)...);
}

// f(args...) with every call in its body inlined, for the baseline instruction set (a call to
// run_vectorised in it stays a call into the selected copy). GCC would otherwise keep a loop's
// inner lambdas as separate functions, which measured 1.28x slower in the half-pair loop.
template <class Fn, class... Args>
[[gnu::flatten]] decltype(auto) run_flattened(Fn& f, Args&&... args) {
    return f(std::forward<Args>(args)...);
}

}  // namespace sphlab

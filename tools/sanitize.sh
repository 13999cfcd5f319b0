#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer run of the compiled engine (`make sanitize`).
#
# Builds the extension with -fsanitize=address,undefined into build/sanitize and installs it into
# its own venv, .venv-sanitize (the normal .venv and build/<wheel tag> are not touched), then runs
# the engine's tests and the dambreak and lamina smoke studies under the sanitizers. The first
# ASan or UBSan report stops the process and fails this script; it is printed again at the end.
#
# How: CPython is not instrumented, so the sanitizer runtimes are preloaded (LD_PRELOAD); leak
# detection is off (CPython keeps interned objects alive on purpose). ASan writes its reports to
# files under $OUT/sanitizer-logs; UBSan ignores log_path when preloaded beside ASan and writes to
# stderr, so pytest runs with -s (its capture would swallow a report printed just before the exit)
# and every output is also kept in $OUT/sanitizer-logs/*.log and searched for reports.
# The build is a Debug build (no NDEBUG: Eigen's index assertions are on) with
# -D_GLIBCXX_ASSERTIONS (bounds-checked std::vector::operator[]). engine/CMakeLists.txt appends
# -O3 after these flags, so the code runs at -O3 rather than the -O1 requested; the checks are the
# same, stack traces may show inlined frames.
#
# Before the real run, canary libraries with a deliberate heap overflow and a signed overflow are
# loaded the same way: if either goes unreported the script fails, so a clean run means the
# sanitizers were watching.
#
# Environment: PYTHON (interpreter for the venv, default python3), CXX (must be the compiler CMake
# uses, default c++), SANITIZE_OUT (results folder, default a fresh temp dir), SANITIZE_SKIP_BUILD=1
# (reuse the installed sanitized build), SANITIZE_EXTRA_TESTS (more test files, e.g.
# tests/test_property_scene.py), OMP_NUM_THREADS (default 2: exercise the parallel loops).
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
CXX=${CXX:-c++}
VENV=.venv-sanitize
BUILD_DIR=build/sanitize
OUT=${SANITIZE_OUT:-$(mktemp -d "${TMPDIR:-/tmp}/sphlab-sanitize.XXXXXX")}
LOG_DIR=$OUT/sanitizer-logs
SAN_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -O1 -g -D_GLIBCXX_ASSERTIONS"
ENGINE_TESTS=(tests/test_kernels.py tests/test_neighbours.py tests/test_conservation.py tests/test_engine_api.py
              tests/test_bodies.py ${SANITIZE_EXTRA_TESTS:-})
STUDIES=(dambreak lamina)
REPORT_PATTERN='ERROR: AddressSanitizer|runtime error:|SUMMARY: UndefinedBehaviorSanitizer|ERROR: LeakSanitizer'

start_all=$(date +%s)
phase() { echo "== sanitize: $* ($(( $(date +%s) - start_all )) s)"; }

libasan=$("$CXX" -print-file-name=libasan.so)
libubsan=$("$CXX" -print-file-name=libubsan.so)
for lib in "$libasan" "$libubsan"; do
  if [ ! -e "$lib" ]; then
    echo "sanitize: $CXX has no $(basename "$lib") (install the compiler's sanitizer runtime, e.g. libasan8/libubsan1)" >&2
    exit 2
  fi
done

if [ "${SANITIZE_SKIP_BUILD:-0}" != 1 ]; then
  phase "building into $BUILD_DIR, installing into $VENV"
  [ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
  "$VENV/bin/pip" install -q "scikit-build-core>=0.10" "pybind11>=2.12" "cmeel-eigen>=3.4" cmake ninja
  # Debug and install.strip=false keep the debug info (pybind11 and scikit-build-core strip
  # Release builds); the linker flags pull the sanitizer runtimes into the module.
  CXX="$CXX" "$VENV/bin/pip" install -q --no-build-isolation ".[test]" \
    --config-settings=build-dir="$BUILD_DIR" \
    --config-settings=cmake.build-type=Debug \
    --config-settings=install.strip=false \
    --config-settings=cmake.define.CMAKE_CXX_FLAGS="$SAN_FLAGS" \
    --config-settings=cmake.define.CMAKE_MODULE_LINKER_FLAGS="-fsanitize=address,undefined" \
    --config-settings=cmake.define.CMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined"
  phase "build done"
fi

module=$(ls "$VENV"/lib/python*/site-packages/sphlab/_engine*.so)
if ! readelf -d "$module" | grep -q 'libasan' || ! readelf -d "$module" | grep -q 'libubsan'; then
  echo "sanitize: $module is not linked against libasan and libubsan; rebuild without SANITIZE_SKIP_BUILD" >&2
  exit 2
fi
grep -qF -- "$SAN_FLAGS" "$BUILD_DIR/CMakeCache.txt" || {
  echo "sanitize: $BUILD_DIR/CMakeCache.txt does not hold the flags $SAN_FLAGS; rebuild" >&2; exit 2; }

san_env() {  # san_env LOGS command...: run command under the sanitizers, ASan reports into LOGS/
  local logs=$1; shift
  env LD_PRELOAD="$libasan:$libubsan${LD_PRELOAD:+:$LD_PRELOAD}" \
    ASAN_OPTIONS="detect_leaks=0:halt_on_error=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:log_path=$logs/asan${ASAN_OPTIONS:+:$ASAN_OPTIONS}" \
    UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}" \
    OMP_NUM_THREADS="${OMP_NUM_THREADS:-2}" MPLBACKEND=Agg "$@"
}
logged() {  # logged LOGFILE command...: run command, its output to the terminal and LOGFILE
  local log=$1; shift
  set +e
  "$@" 2>&1 | tee "$log"
  local rc=${PIPESTATUS[0]}
  set -e
  return "$rc"
}

phase "canary: the sanitizers must report a deliberate heap overflow and a signed overflow"
canary=$OUT/canary
rm -rf "$canary" && mkdir -p "$canary/logs"
cat > "$canary/canary.cpp" <<'CPP'
#include <cstdlib>
extern "C" int heap_overflow(int i) { volatile int* a = static_cast<int*>(std::malloc(4 * sizeof(int)));
                                      int v = a[i]; std::free((void*)a); return v; }
extern "C" int signed_overflow(int x) { volatile int y = x; return y + 1; }
CPP
# one sanitizer per canary, so UBSan's object-size check does not catch the overflow before ASan does
"$CXX" -shared -fPIC -fsanitize=address -fno-omit-frame-pointer -O1 -g "$canary/canary.cpp" -o "$canary/asan.so"
"$CXX" -shared -fPIC -fsanitize=undefined -O1 -g "$canary/canary.cpp" -o "$canary/ubsan.so"
if san_env "$canary/logs" "$VENV/bin/python" -c "import ctypes; ctypes.CDLL('$canary/asan.so').heap_overflow(4)" \
     > "$canary/logs/asan-canary.log" 2>&1 ||
   ! grep -q "heap-buffer-overflow" "$canary"/logs/asan.*; then
  echo "sanitize: ASan did not report the canary's heap overflow (see $canary/logs)" >&2; exit 2
fi
if san_env "$canary/logs" "$VENV/bin/python" -c "import ctypes; ctypes.CDLL('$canary/ubsan.so').signed_overflow(2**31 - 1)" \
     > "$canary/logs/ubsan-canary.log" 2>&1 ||
   ! grep -q "runtime error: signed integer overflow" "$canary/logs/ubsan-canary.log"; then
  echo "sanitize: UBSan did not report the canary's signed overflow (see $canary/logs)" >&2; exit 2
fi
echo "   both canaries were reported (ASan heap-buffer-overflow, UBSan signed integer overflow)"

mkdir -p "$LOG_DIR"
rm -f "$LOG_DIR"/asan.* "$LOG_DIR"/*.log
status=0
phase "engine tests under ASan+UBSan: ${ENGINE_TESTS[*]}"
t0=$(date +%s)
logged "$LOG_DIR/pytest.log" san_env "$LOG_DIR" "$VENV/bin/python" -m pytest -q -s -p no:cacheprovider \
  "${ENGINE_TESTS[@]}" || status=$?
echo "   engine tests: exit $status, $(( $(date +%s) - t0 )) s"

for name in "${STUDIES[@]}"; do
  [ "$status" -eq 0 ] || break
  phase "smoke study $name -> $OUT"
  t0=$(date +%s)
  logged "$LOG_DIR/study-$name.log" san_env "$LOG_DIR" "$VENV/bin/sphlab" study "$name" --preset smoke \
    --out "$OUT" --no-progress || status=$?
  echo "   study $name: exit $status, $(( $(date +%s) - t0 )) s"
done

asan_reports=$(ls -tr "$LOG_DIR"/asan.* 2>/dev/null || true)
if [ -n "$asan_reports" ]; then
  first=$(echo "$asan_reports" | head -n 1)
  echo "== sanitize: ASan report(s): $(echo "$asan_reports" | tr '\n' ' '); the first:" >&2
  cat "$first" >&2
  status=1
elif grep -Eq "$REPORT_PATTERN" "$LOG_DIR"/*.log; then
  hit=$(grep -El "$REPORT_PATTERN" "$LOG_DIR"/*.log | head -n 1)
  echo "== sanitize: sanitizer report in $hit; the first:" >&2
  grep -En -A 40 "$REPORT_PATTERN" "$hit" | head -n 60 >&2
  status=1
elif [ "$status" -ne 0 ]; then
  echo "== sanitize: a command failed without a sanitizer report (see $LOG_DIR/*.log)" >&2
fi
phase "done, exit $status (total wall time $(( $(date +%s) - start_all )) s, results in $OUT)"
exit "$status"

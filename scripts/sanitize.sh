#!/usr/bin/env bash
# Builds jamode with AddressSanitizer, LeakSanitizer and
# UndefinedBehaviorSanitizer (CMake option JAMODE_SANITIZE) and runs the whole
# test suite under them. Any finding fails the run: ASan and LSan exit nonzero,
# UBSan aborts (-fno-sanitize-recover). Prints the wall time at the end.
#
#   scripts/sanitize.sh [BUILD_DIR]     (default build-asan)
#
# RelWithDebInfo: -O2 keeps the suite's long tests within a few minutes
# each (at -O0 they take several times longer), -g gives the reports their
# file and line.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build-asan}"
start=$(date +%s)

# LSan runs at every process exit (the test runner, every jamode the CLI
# tests start, every rank of the MPI tests). HDF5, Open MPI, SUNDIALS and the
# C++ runtime are not instrumented; the leaks reported inside HDF5 and Open
# MPI are suppressed by tests/lsan.supp, each entry with what was seen and why
# it cannot hide a leak of jamode's (the tests set LSAN_OPTIONS to it). Any
# other report is jamode's leak or a new one to look at.
export ASAN_OPTIONS="detect_leaks=1:check_initialization_order=1:strict_init_order=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

cmake -S . -B "$build" -DJAMODE_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$build" -j2
built=$(date +%s)
ctest --test-dir "$build" -j2 --output-on-failure
end=$(date +%s)
echo "sanitize.sh: build $((built - start)) s, tests $((end - built)) s, total $((end - start)) s"

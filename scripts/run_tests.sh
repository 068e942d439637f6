#!/bin/sh
# Runs every test binary in DIR; prints a summary and fails if any failed.
# SANITIZE=1: OpenCL tests (those that create an OpenCL runtime) run with
# detect_leaks=0, since LeakSanitizer reports leaks inside libpocl/LLVM.
dir=${1:-build/tests}
fail=0; n=0
for t in "$dir"/test_*; do
  [ -x "$t" ] || continue
  n=$((n + 1))
  name=$(basename "$t")
  opts="detect_leaks=1"
  if grep -q "hc_cl_new\|hc_pipeline_new\|tu_cl()" "tests/$name.c" 2>/dev/null; then
    opts="detect_leaks=0"
  fi
  if [ -n "$SANITIZE" ]; then
    ASAN_OPTIONS="$opts:abort_on_error=0" UBSAN_OPTIONS=print_stacktrace=1 "$t" || { echo "FAILED: $name"; fail=$((fail + 1)); }
  else
    "$t" || { echo "FAILED: $name"; fail=$((fail + 1)); }
  fi
done
echo "== $n test programs, $fail failed"
[ "$fail" -eq 0 ]

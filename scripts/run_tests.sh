#!/bin/sh
# Runs every test binary in DIR (default build/tests of the repository);
# prints a summary and fails if any failed or none ran. The tests run from
# the repository root, whatever the caller's folder (they read firmware/
# and tests/ there), so a relative DIR is taken from the caller's folder.
# SANITIZE=1: OpenCL tests (those that create an OpenCL runtime) run with
# detect_leaks=0, since LeakSanitizer reports leaks inside libpocl/LLVM.
here=$(cd "$(dirname "$0")/.." && pwd) || exit 2
dir=${1:-$here/build/tests}
case $dir in
/*) ;;
*) dir=$(pwd)/$dir ;;
esac
if [ ! -d "$dir" ]; then
  echo "run_tests.sh: no such folder: $dir" >&2
  exit 2
fi
cd "$here" || exit 2
fail=0; n=0
for t in "$dir"/test_*; do
  [ -f "$t" ] && [ -x "$t" ] || continue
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
if [ "$n" -eq 0 ]; then
  echo "run_tests.sh: no test programs in $dir (build them: make tests)" >&2
  exit 1
fi
[ "$fail" -eq 0 ]

#!/bin/sh
# no_mujoco_test.sh EXPECT EXE...: EXPECT "without" - none of the executables has
# libmujoco among its shared libraries (ldd); "with" - each of them has (the
# control: the check can fail). Prints each executable's verdict.
set -u
expect=$1; shift
status=0
for exe in "$@"; do
  if ! libs=$(ldd "$exe" 2>&1); then echo "FAIL $exe: ldd: $libs"; status=1; continue; fi
  if printf '%s\n' "$libs" | grep -q 'libmujoco'; then has=with; else has=without; fi
  if [ "$has" = "$expect" ]; then echo "ok   $exe links $has libmujoco"; else echo "FAIL $exe links $has libmujoco, expected $expect"; status=1; fi
done
exit $status

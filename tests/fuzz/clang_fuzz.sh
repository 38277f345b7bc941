#!/bin/sh
# Compiler and linker launcher of the fuzz targets (tests/fuzz/CMakeLists.txt).
# CMake runs "clang_fuzz.sh <clang++> compile|link <configured compiler> <args>";
# this runs clang++ in place of the configured compiler (g++), with libFuzzer
# coverage, ASan and UBSan, so the fuzzers build inside the ordinary build tree
# with the targets' own include directories and libraries. Warnings are not
# errors here: clang warns about other things than the compiler the project
# is checked with.
clangxx=$1
mode=$2
shift 3
case "$mode" in
  compile) exec "$clangxx" "$@" -g -O1 -Wno-error -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined ;;
  link) exec "$clangxx" "$@" -fsanitize=fuzzer,address,undefined ;;
  *) echo "clang_fuzz.sh: mode compile or link, got '$mode'" >&2; exit 2 ;;
esac

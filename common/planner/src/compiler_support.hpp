#pragma once
// Branch layout hints and the SIMD switch of the planner's hot loops
// (private to the planner).

// A branch the hot paths rarely take, laid out away from them.
#if defined(__GNUC__)
#define UNDERTOW_RARELY(condition) __builtin_expect(static_cast<long>(condition), 0L)
#else
#define UNDERTOW_RARELY(condition) (condition)
#endif

// The SSE2 paths (x86-64). Every one has a scalar fallback with the same
// operations in the same order (the same bits); a target without SSE2 (an
// ARM vehicle computer) builds the fallbacks, and so does UNDERTOW_NO_SIMD:
// undertow_planner_scalar and its planner_scalar_test run them here.
#if defined(__SSE2__) && !defined(UNDERTOW_NO_SIMD)
#define UNDERTOW_SSE2 1
#else
#define UNDERTOW_SSE2 0
#endif

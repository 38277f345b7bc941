#pragma once
// Branch layout hints of the planner's hot loops (private to the planner).

// A branch the hot paths rarely take, laid out away from them.
#if defined(__GNUC__)
#define UNDERTOW_RARELY(condition) __builtin_expect(static_cast<long>(condition), 0L)
#else
#define UNDERTOW_RARELY(condition) (condition)
#endif

#pragma once
// Every allocation of the test binary goes through the replaced operator new of
// test_allocation_counter.cpp, which counts it here: a test compares the count before and after
// the code that must not allocate.
#include <atomic>

extern std::atomic<long long> psdtrace_test_allocations;

#pragma once
//! Counter-based randomness shared by the simulated sensors (private to the core).

#include <cstdint>

namespace psdtrace::detail {

//! splitmix64 (Steele, Lea, Flood 2014): a bijective 64-bit mix; seeds derived streams and turns
//! a counter into a well-spread hash (the simulator's noise is a function of (seed, counter), so
//! any split of a run gives the same samples).
inline std::uint64_t splitmix64(std::uint64_t z) noexcept {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace psdtrace::detail

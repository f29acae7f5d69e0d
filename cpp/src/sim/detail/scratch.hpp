#pragma once
// Fixed-capacity scratch storage whose elements are NOT constructed up front: the per-substep
// queries (Contour::touching, ContactModel::evaluate_cached) fill a few of their slots, and
// constructing every slot of a std::array of Eigen-holding structs each call cost more than
// the query itself. Elements are constructed on write (placement new) and are trivially
// destructible (checked), so nothing needs destroying.

#include <cstddef>
#include <new>
#include <type_traits>

namespace psdtrace::detail {

template <typename T, std::size_t N>
class Scratch {
  static_assert(std::is_trivially_destructible_v<T>, "Scratch holds trivially destructible types only");

 public:
  Scratch() noexcept {}  // leaves the slots unconstructed
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  //! Constructs slot k as a copy of value (ends the lifetime of what was there).
  T& put(std::size_t k, const T& value) noexcept { return *::new (static_cast<void*>(&items_[k])) T(value); }
  //! The slots (only those written by put may be read).
  T* data() noexcept { return items_; }
  static constexpr std::size_t capacity() noexcept { return N; }

 private:
  union {
    T items_[N];
  };
};

}  // namespace psdtrace::detail

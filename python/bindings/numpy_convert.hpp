#pragma once
// Shared adapters of the bindings: C++ buffers to NumPy arrays.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <vector>

#include "psdtrace/psd.hpp"

namespace psdtrace::bindings {

// Hands a std::vector to NumPy without copying: the array owns the moved vector.
template <typename T>
pybind11::array_t<T> to_numpy(std::vector<T>&& values, std::vector<pybind11::ssize_t> shape) {
  auto* owner = new std::vector<T>(std::move(values));
  pybind11::capsule release(owner, [](void* pointer) { delete static_cast<std::vector<T>*>(pointer); });
  return pybind11::array_t<T>(shape, owner->data(), release);
}

// The PSD chain's output as the dict of arrays PsdOutput and the recordings use (moved).
inline pybind11::dict psd_samples_dict(PsdSamples&& out) {
  const auto n = static_cast<pybind11::ssize_t>(out.size());
  pybind11::dict result;
  result["time"] = to_numpy(std::move(out.time), {n});
  result["u"] = to_numpy(std::move(out.u), {n});
  result["v"] = to_numpy(std::move(out.v), {n});
  result["intensity"] = to_numpy(std::move(out.intensity), {n});
  result["valid"] = to_numpy(std::move(out.valid), {n}).attr("astype")("bool");
  result["status"] = to_numpy(std::move(out.status), {n});
  result["led"] = to_numpy(std::move(out.led), {n});
  result["amplitude"] = to_numpy(std::move(out.amplitude), {n, 4});
  result["phase"] = to_numpy(std::move(out.phase), {n, 4});
  return result;
}

}  // namespace psdtrace::bindings

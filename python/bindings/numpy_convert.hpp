#pragma once
// Shared adapters of the bindings: C++ buffers to NumPy arrays.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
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

// "dtype int32, shape (3, 4)" or the Python type of a non-array: for one-line TypeErrors that
// replace pybind11's "incompatible function arguments" listing of every overload.
inline std::string describe_array(const pybind11::object& value) {
  if (pybind11::isinstance<pybind11::array>(value)) {
    const auto array = pybind11::reinterpret_borrow<pybind11::array>(value);
    std::string shape;
    for (pybind11::ssize_t axis = 0; axis < array.ndim(); ++axis) {
      shape += (axis ? ", " : "") + std::to_string(array.shape(axis));
    }
    const bool contiguous = (array.flags() & pybind11::array::c_style) != 0;
    return "dtype " + pybind11::str(array.dtype()).cast<std::string>() + ", shape (" + shape + ")" +
           (contiguous ? "" : ", not C-contiguous");
  }
  return pybind11::str(pybind11::type::of(value).attr("__name__")).cast<std::string>();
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

#pragma once
// The controller's per-tick record as the recording's groups {telemetry, follower, psd} (copies).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <type_traits>
#include <vector>

#include "numpy_convert.hpp"
#include "psdtrace/control.hpp"

namespace psdtrace::bindings {

// Rows [first, end) of a row-major buffer of `columns` columns (0: a flat vector) as a NumPy copy.
template <typename T>
pybind11::array_t<T> copy_rows(const std::vector<T>& values, pybind11::ssize_t columns, std::size_t first = 0) {
  const std::size_t width = columns == 0 ? 1 : static_cast<std::size_t>(columns);
  const std::size_t total = values.size() / width;
  const std::size_t start = std::min(first, total);
  std::vector<pybind11::ssize_t> shape{static_cast<pybind11::ssize_t>(total - start)};
  if (columns != 0) shape.push_back(columns);
  pybind11::array_t<T> array(shape);
  std::copy(values.begin() + static_cast<std::ptrdiff_t>(start * width), values.end(), array.mutable_data());
  return array;
}

inline PsdSamples psd_tail(const PsdSamples& psd, std::size_t first) {
  if (first == 0) return psd;
  PsdSamples tail;
  const std::size_t start = std::min(first, psd.size());
  auto cut = [start](const auto& v, std::size_t width) {
    using V = std::decay_t<decltype(v)>;
    return V(v.begin() + static_cast<std::ptrdiff_t>(start * width), v.end());
  };
  tail.time = cut(psd.time, 1);
  tail.u = cut(psd.u, 1);
  tail.v = cut(psd.v, 1);
  tail.intensity = cut(psd.intensity, 1);
  tail.valid = cut(psd.valid, 1);
  tail.status = cut(psd.status, 1);
  tail.led = cut(psd.led, 1);
  tail.amplitude = cut(psd.amplitude, 4);
  tail.phase = cut(psd.phase, 4);
  return tail;
}

// The record from tick `first` and PSD sample `first_psd` on (the whole record: both 0).
inline pybind11::dict controller_record_dict(const ControllerRecord& r, std::size_t first = 0,
                                             std::size_t first_psd = 0) {
  namespace py = pybind11;
  const auto joints = static_cast<py::ssize_t>(r.joint_count);
  py::dict telemetry, follower;
  telemetry["time"] = copy_rows(r.time, 0, first);
  telemetry["encoder_counts"] = copy_rows(r.encoder_counts, joints, first);
  telemetry["force_counts"] = copy_rows(r.force_counts, 2, first);
  telemetry["joint_positions"] = copy_rows(r.joint_positions, joints, first);
  telemetry["encoder_joints"] = copy_rows(r.encoder_joints, 2, first);
  telemetry["encoder_tool_centre"] = copy_rows(r.encoder_tool_centre, 2, first);
  telemetry["estimate"] = copy_rows(r.estimate, 2, first);
  telemetry["force"] = copy_rows(r.force, 2, first);
  follower["state"] = copy_rows(r.state, 0, first);
  follower["command_velocity"] = copy_rows(r.command_velocity, 2, first);
  follower["joint_rate_command"] = copy_rows(r.joint_rate_command, joints, first);
  follower["force_tared"] = copy_rows(r.force_tared, 2, first);
  follower["in_contact"] = copy_rows(r.in_contact, 0, first).attr("astype")("bool");
  py::dict groups;
  groups["telemetry"] = telemetry;
  groups["follower"] = follower;
  groups["psd"] = psd_samples_dict(psd_tail(r.psd, first_psd));
  if (!r.estimate_status.empty()) {
    py::dict estimate;
    estimate["tool_centre"] = copy_rows(r.estimate_tool_centre, 2, first);
    estimate["covariance"] = copy_rows(r.estimate_covariance, 4, first);
    estimate["led"] = copy_rows(r.estimate_led, 2, first);
    estimate["gap"] = copy_rows(r.estimate_gap, 2, first);
    estimate["status"] = copy_rows(r.estimate_status, 0, first);
    groups["estimate"] = estimate;
  }
  return groups;
}

}  // namespace psdtrace::bindings

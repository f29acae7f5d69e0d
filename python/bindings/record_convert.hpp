#pragma once
// The controller's per-tick record as the recording's groups {telemetry, follower, psd} (copies).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <vector>

#include "numpy_convert.hpp"
#include "psdtrace/control.hpp"

namespace psdtrace::bindings {

template <typename T>
pybind11::array_t<T> copy_rows(const std::vector<T>& values, pybind11::ssize_t columns) {
  const pybind11::ssize_t rows = columns == 0 ? static_cast<pybind11::ssize_t>(values.size())
                                              : static_cast<pybind11::ssize_t>(values.size()) / columns;
  std::vector<pybind11::ssize_t> shape{rows};
  if (columns != 0) shape.push_back(columns);
  pybind11::array_t<T> array(shape);
  std::copy(values.begin(), values.end(), array.mutable_data());
  return array;
}

inline pybind11::dict controller_record_dict(const ControllerRecord& r) {
  namespace py = pybind11;
  const auto joints = static_cast<py::ssize_t>(r.joint_count);
  py::dict telemetry, follower;
  telemetry["time"] = copy_rows(r.time, 0);
  telemetry["encoder_counts"] = copy_rows(r.encoder_counts, joints);
  telemetry["force_counts"] = copy_rows(r.force_counts, 2);
  telemetry["joint_positions"] = copy_rows(r.joint_positions, joints);
  telemetry["encoder_joints"] = copy_rows(r.encoder_joints, 2);
  telemetry["encoder_tip"] = copy_rows(r.encoder_tip, 2);
  telemetry["estimate"] = copy_rows(r.estimate, 2);
  telemetry["force"] = copy_rows(r.force, 2);
  follower["state"] = copy_rows(r.state, 0);
  follower["command_velocity"] = copy_rows(r.command_velocity, 2);
  follower["joint_rate_command"] = copy_rows(r.joint_rate_command, joints);
  follower["force_tared"] = copy_rows(r.force_tared, 2);
  follower["in_contact"] = copy_rows(r.in_contact, 0).attr("astype")("bool");
  py::dict groups;
  groups["telemetry"] = telemetry;
  groups["follower"] = follower;
  groups["psd"] = psd_samples_dict(PsdSamples(r.psd));
  return groups;
}

}  // namespace psdtrace::bindings

// Bindings of the sim area's world and sensor models: thin adapters, no computation.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <vector>

#include "psdtrace/error.hpp"
#include "psdtrace/sim/contact.hpp"
#include "psdtrace/sim/contour.hpp"
#include "psdtrace/sim/force_sensor.hpp"
#include "psdtrace/sim/psd_camera.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {
namespace {

using RowMatrixX3d = RowMatrix<double, 3>;
using RowMatrixX2i = RowMatrix<std::int32_t, 2>;

std::vector<LedPose> led_poses(const Eigen::Ref<const RowMatrixX2d>& positions,
                               const Eigen::Ref<const RowMatrixX3d>& axes) {
  if (axes.rows() != positions.rows()) {
    throw InvalidArgument("led_axes must have as many rows as led_positions (" +
                          std::to_string(positions.rows()) + "), got " + std::to_string(axes.rows()));
  }
  std::vector<LedPose> leds(static_cast<std::size_t>(positions.rows()));
  for (Eigen::Index k = 0; k < positions.rows(); ++k) {
    leds[static_cast<std::size_t>(k)].position = positions.row(k).transpose();
    leds[static_cast<std::size_t>(k)].axis = axes.row(k).transpose();
  }
  return leds;
}

py::array_t<std::int16_t> frames_array(std::size_t samples) {
  return py::array_t<std::int16_t>({static_cast<py::ssize_t>(samples), py::ssize_t{4}});
}

void bind_contour(py::module_& m) {
  py::class_<SinusoidContourOptions>(m, "SinusoidContourOptions")
      .def(py::init<>())
      .def_readwrite("amplitude", &SinusoidContourOptions::amplitude)
      .def_readwrite("period", &SinusoidContourOptions::period)
      .def_readwrite("y_min", &SinusoidContourOptions::y_min)
      .def_readwrite("y_max", &SinusoidContourOptions::y_max)
      .def_readwrite("segments", &SinusoidContourOptions::segments);

  py::class_<Step90ContourOptions>(m, "Step90ContourOptions")
      .def(py::init<>())
      .def_readwrite("height", &Step90ContourOptions::height)
      .def_readwrite("block_width", &Step90ContourOptions::block_width)
      .def_readwrite("block_centre", &Step90ContourOptions::block_centre)
      .def_readwrite("y_min", &Step90ContourOptions::y_min)
      .def_readwrite("y_max", &Step90ContourOptions::y_max);

  py::class_<ContourQuery>(m, "ContourQuery")
      .def_readonly("closest_point", &ContourQuery::closest_point)
      .def_readonly("normal", &ContourQuery::normal)
      .def_readonly("tangent", &ContourQuery::tangent)
      .def_readonly("signed_distance", &ContourQuery::signed_distance)
      .def_readonly("arc_length", &ContourQuery::arc_length)
      .def_readonly("segment", &ContourQuery::segment)
      .def_readonly("at_vertex", &ContourQuery::at_vertex);

  py::class_<Contour>(m, "Contour")
      .def(py::init<const Eigen::Ref<const RowMatrixX2d>&>(), py::arg("points"))
      .def_static("sinusoid", &Contour::sinusoid, py::arg("options") = SinusoidContourOptions())
      .def_static("step90", &Contour::step90, py::arg("options") = Step90ContourOptions())
      .def("closest", &Contour::closest, py::arg("point"))
      .def(
          "closest_within",
          [](const Contour& self, const Eigen::Vector2d& point, double max_distance) -> std::optional<ContourQuery> {
            ContourQuery query;
            if (!self.closest_within(point, max_distance, query)) return std::nullopt;
            return query;
          },
          py::arg("point"), py::arg("max_distance"))
      .def(
          "touching",
          [](const Contour& self, const Eigen::Vector2d& point, double radius) {
            std::array<ContourQuery, 8> touches;
            const std::size_t count = self.touching(point, radius, touches.data(), touches.size());
            return std::vector<ContourQuery>(touches.begin(), touches.begin() + static_cast<std::ptrdiff_t>(count));
          },
          py::arg("point"), py::arg("radius"))
      .def(
          "query",
          [](const Contour& self, const Eigen::Ref<const RowMatrixX2d>& points) {
            const Eigen::Index n = points.rows();
            RowMatrixX2d closest(n, 2), normals(n, 2), tangents(n, 2);
            Eigen::VectorXd distances(n), arc_lengths(n);
            {
              py::gil_scoped_release release;
              self.closest_batch(points, closest, normals, tangents, distances, arc_lengths);
            }
            return py::make_tuple(closest, normals, tangents, distances, arc_lengths);
          },
          py::arg("points").noconvert(),
          "(closest_points, normals, tangents, signed_distances, arc_lengths) for points (N, 2).")
      .def("point_at", &Contour::point_at, py::arg("arc_length"))
      .def_property_readonly("points",
                             [](const Contour& self) {
                               RowMatrixX2d points(static_cast<Eigen::Index>(self.point_count()), 2);
                               self.copy_points(points);
                               return points;
                             })
      .def_property_readonly("length", &Contour::length)
      .def_property_readonly("segment_count", &Contour::segment_count)
      .def_property_readonly("direction", &Contour::direction);
}

void bind_contact(py::module_& m) {
  py::class_<ContactOptions>(m, "ContactOptions")
      .def(py::init<>())
      .def_readwrite("tool_radius", &ContactOptions::tool_radius)
      .def_readwrite("stiffness", &ContactOptions::stiffness)
      .def_readwrite("damping", &ContactOptions::damping)
      .def_readwrite("friction_coefficient", &ContactOptions::friction_coefficient)
      .def_readwrite("friction_smoothing_velocity", &ContactOptions::friction_smoothing_velocity);

  py::class_<ContactPoint>(m, "ContactPoint")
      .def_readonly("point", &ContactPoint::point)
      .def_readonly("normal", &ContactPoint::normal)
      .def_readonly("tangent", &ContactPoint::tangent)
      .def_readonly("penetration", &ContactPoint::penetration)
      .def_readonly("penetration_rate", &ContactPoint::penetration_rate)
      .def_readonly("normal_force", &ContactPoint::normal_force)
      .def_readonly("friction_force", &ContactPoint::friction_force)
      .def_readonly("arc_length", &ContactPoint::arc_length)
      .def_readonly("at_vertex", &ContactPoint::at_vertex);

  py::class_<ContactResult>(m, "ContactResult")
      .def_readonly("force", &ContactResult::force)
      .def_readonly("in_contact", &ContactResult::in_contact)
      .def_readonly("contact_count", &ContactResult::contact_count)
      .def_property_readonly("contacts",
                             [](const ContactResult& self) {
                               return std::vector<ContactPoint>(
                                   self.contacts.begin(),
                                   self.contacts.begin() + static_cast<std::ptrdiff_t>(self.contact_count));
                             });

  py::class_<ContactModel>(m, "ContactModel")
      .def(py::init<const Contour&, const ContactOptions&>(), py::arg("contour"), py::arg("options") = ContactOptions())
      .def_property_readonly("options", &ContactModel::options)
      .def_property_readonly("contour", &ContactModel::contour)
      .def("evaluate", &ContactModel::evaluate, py::arg("centre"), py::arg("velocity"))
      .def(
          "evaluate_batch",
          [](const ContactModel& self, const Eigen::Ref<const RowMatrixX2d>& centres,
             const Eigen::Ref<const RowMatrixX2d>& velocities) {
            RowMatrixX2d forces(centres.rows(), 2);
            Eigen::VectorXd penetrations(centres.rows());
            {
              py::gil_scoped_release release;
              self.evaluate_batch(centres, velocities, forces, penetrations);
            }
            return py::make_tuple(forces, penetrations);
          },
          py::arg("centres").noconvert(), py::arg("velocities").noconvert(),
          "(forces (N, 2), deepest penetrations (N)) for tool centres and velocities (N, 2).");
}

void bind_force_sensor(py::module_& m) {
  py::class_<ForceSensorOptions>(m, "ForceSensorOptions")
      .def(py::init<>())
      .def_readwrite("noise_std", &ForceSensorOptions::noise_std)
      .def_readwrite("bias", &ForceSensorOptions::bias)
      .def_readwrite("bandwidth", &ForceSensorOptions::bandwidth)
      .def_readwrite("adc_bits", &ForceSensorOptions::adc_bits)
      .def_readwrite("full_scale", &ForceSensorOptions::full_scale)
      .def_readwrite("seed", &ForceSensorOptions::seed);

  py::class_<ForceSensor>(m, "ForceSensor")
      .def(py::init<const ForceSensorOptions&>(), py::arg("options") = ForceSensorOptions())
      .def_property_readonly("options", &ForceSensor::options)
      .def(
          "measure",
          [](ForceSensor& self, const Eigen::Vector2d& force, double tool_angle, double dt) {
            std::array<std::int32_t, 2> counts{};
            self.measure(force, tool_angle, dt, counts);
            return counts;
          },
          py::arg("force"), py::arg("tool_angle"), py::arg("dt"))
      .def(
          "measure_with_axes",
          [](ForceSensor& self, const Eigen::Vector2d& force, const Eigen::Vector2d& axis_u,
             const Eigen::Vector2d& axis_v, double dt) {
            std::array<std::int32_t, 2> counts{};
            self.measure_with_axes(force, axis_u, axis_v, dt, counts);
            return counts;
          },
          py::arg("force"), py::arg("axis_u"), py::arg("axis_v"), py::arg("dt"))
      .def(
          "measure_batch",
          [](ForceSensor& self, const Eigen::Ref<const RowMatrixX2d>& forces,
             const Eigen::Ref<const Eigen::VectorXd>& tool_angles, double dt) {
            RowMatrixX2i counts(forces.rows(), 2);
            {
              py::gil_scoped_release release;
              self.measure_batch(forces, tool_angles, dt, counts);
            }
            return counts;
          },
          py::arg("forces").noconvert(), py::arg("tool_angles").noconvert(), py::arg("dt"))
      .def("counts_to_force", &ForceSensor::counts_to_force, py::arg("counts"))
      .def_property_readonly("lsb", &ForceSensor::lsb)
      .def_property_readonly("filtered", &ForceSensor::filtered)
      .def_static("robot_to_sensor", &ForceSensor::robot_to_sensor, py::arg("force"), py::arg("tool_angle"))
      .def_static("sensor_to_robot", &ForceSensor::sensor_to_robot, py::arg("force"), py::arg("tool_angle"))
      .def(
          "reset", [](ForceSensor& self, const Eigen::Vector2d& filtered) { self.reset(filtered); },
          py::arg("filtered") = Eigen::Vector2d::Zero().eval());
}

void bind_psd_camera(py::module_& m) {
  py::enum_<AmbientFlickerShape>(m, "AmbientFlickerShape")
      .value("sine", AmbientFlickerShape::sine)
      .value("rectified", AmbientFlickerShape::rectified);

  py::class_<PsdCameraOptions>(m, "PsdCameraOptions")
      .def(py::init<>())
      .def_static("preset", &PsdCameraOptions::preset, py::arg("name"))
      .def_readwrite("camera_distance", &PsdCameraOptions::camera_distance)
      .def_readwrite("optical_axis_y", &PsdCameraOptions::optical_axis_y)
      .def_readwrite("optical_axis_z", &PsdCameraOptions::optical_axis_z)
      .def_readwrite("focal_length", &PsdCameraOptions::focal_length)
      .def_readwrite("aperture_diameter", &PsdCameraOptions::aperture_diameter)
      .def_readwrite("optical_transmission", &PsdCameraOptions::optical_transmission)
      .def_readwrite("distortion_k1", &PsdCameraOptions::distortion_k1)
      .def_readwrite("distortion_k2", &PsdCameraOptions::distortion_k2)
      .def_readwrite("formula", &PsdCameraOptions::formula)
      .def_readwrite("active_length_u", &PsdCameraOptions::active_length_u)
      .def_readwrite("active_length_v", &PsdCameraOptions::active_length_v)
      .def_readwrite("nonlinearity_scale", &PsdCameraOptions::nonlinearity_scale)
      .def_readwrite("responsivity", &PsdCameraOptions::responsivity)
      .def_readwrite("dark_current", &PsdCameraOptions::dark_current)
      .def_readwrite("led_radiant_intensity", &PsdCameraOptions::led_radiant_intensity)
      .def_readwrite("lambertian_order", &PsdCameraOptions::lambertian_order)
      .def_readwrite("led_count", &PsdCameraOptions::led_count)
      .def_readwrite("samples_per_slot", &PsdCameraOptions::samples_per_slot)
      .def_readwrite("settle_samples", &PsdCameraOptions::settle_samples)
      .def_readwrite("modulation_frequency", &PsdCameraOptions::modulation_frequency)
      .def_readwrite("modulation_phase", &PsdCameraOptions::modulation_phase)
      .def_readwrite("ambient_current", &PsdCameraOptions::ambient_current)
      .def_readwrite("ambient_flicker_depth", &PsdCameraOptions::ambient_flicker_depth)
      .def_readwrite("ambient_flicker_frequency", &PsdCameraOptions::ambient_flicker_frequency)
      .def_readwrite("ambient_flicker_phase", &PsdCameraOptions::ambient_flicker_phase)
      .def_readwrite("ambient_flicker_shape", &PsdCameraOptions::ambient_flicker_shape)
      .def_readwrite("ambient_centroid_u", &PsdCameraOptions::ambient_centroid_u)
      .def_readwrite("ambient_centroid_v", &PsdCameraOptions::ambient_centroid_v)
      .def_readwrite("shot_noise", &PsdCameraOptions::shot_noise)
      .def_readwrite("current_noise_density", &PsdCameraOptions::current_noise_density)
      .def_readwrite("transimpedance_gain", &PsdCameraOptions::transimpedance_gain)
      .def_readwrite("adc_bits", &PsdCameraOptions::adc_bits)
      .def_readwrite("adc_full_scale", &PsdCameraOptions::adc_full_scale)
      .def_readwrite("sample_rate", &PsdCameraOptions::sample_rate)
      .def_readwrite("start_time", &PsdCameraOptions::start_time)
      .def_readwrite("seed", &PsdCameraOptions::seed);

  py::class_<PsdSpot>(m, "PsdSpot")
      .def_readonly("u_ideal", &PsdSpot::u_ideal)
      .def_readonly("v_ideal", &PsdSpot::v_ideal)
      .def_readonly("u", &PsdSpot::u)
      .def_readonly("v", &PsdSpot::v)
      .def_readonly("u_apparent", &PsdSpot::u_apparent)
      .def_readonly("v_apparent", &PsdSpot::v_apparent)
      .def_readonly("cos_led", &PsdSpot::cos_led)
      .def_readonly("power", &PsdSpot::power)
      .def_readonly("photocurrent", &PsdSpot::photocurrent)
      .def_readonly("on_sensor", &PsdSpot::on_sensor)
      .def_readonly("currents", &PsdSpot::currents);

  py::class_<PsdNoiseEstimate>(m, "PsdNoiseEstimate")
      .def_readonly("amplitude", &PsdNoiseEstimate::amplitude)
      .def_readonly("amplitude_sigma", &PsdNoiseEstimate::amplitude_sigma)
      .def_readonly("sigma_u", &PsdNoiseEstimate::sigma_u)
      .def_readonly("sigma_v", &PsdNoiseEstimate::sigma_v)
      .def_readonly("correlation_uv", &PsdNoiseEstimate::correlation_uv)
      .def_readonly("sigma_y", &PsdNoiseEstimate::sigma_y)
      .def_readonly("sigma_z", &PsdNoiseEstimate::sigma_z);

  py::class_<PsdCamera>(m, "PsdCamera")
      .def(py::init<const PsdCameraOptions&>(), py::arg("options") = PsdCameraOptions())
      .def_property_readonly("options", &PsdCamera::options)
      .def("chain_options", &PsdCamera::chain_options)
      .def(
          "generate",
          [](const PsdCamera& self, const Eigen::Ref<const RowMatrixX2d>& led_positions,
             const Eigen::Ref<const RowMatrixX3d>& led_axes, std::int64_t first_sample, std::size_t samples) {
            const std::vector<LedPose> leds = led_poses(led_positions, led_axes);
            if (leds.size() != static_cast<std::size_t>(self.options().led_count)) {
              throw InvalidArgument("led_positions must have led_count (" + std::to_string(self.options().led_count) +
                                    ") rows, got " + std::to_string(leds.size()));
            }
            if (first_sample < 0) check::fail("first_sample", ">= 0", static_cast<double>(first_sample));
            py::array_t<std::int16_t> frames = frames_array(samples);
            std::int16_t* out = frames.mutable_data();
            bool ok = false;
            {
              py::gil_scoped_release release;
              ok = self.generate(leds.data(), leds.size(), first_sample, samples, out);
            }
            if (!ok) throw InvalidArgument("led_positions and led_axes must be finite");
            return frames;
          },
          py::arg("led_positions").noconvert(), py::arg("led_axes").noconvert(), py::arg("first_sample"),
          py::arg("samples"),
          "Raw frames (samples, 4) int16 for LEDs at led_positions (K, 2) with axes (K, 3).")
      .def(
          "generate_dark",
          [](const PsdCamera& self, std::int64_t first_sample, std::size_t samples) {
            if (first_sample < 0) check::fail("first_sample", ">= 0", static_cast<double>(first_sample));
            py::array_t<std::int16_t> frames = frames_array(samples);
            std::int16_t* out = frames.mutable_data();
            {
              py::gil_scoped_release release;
              self.generate_dark(first_sample, samples, out);
            }
            return frames;
          },
          py::arg("first_sample"), py::arg("samples"))
      .def("project", &PsdCamera::project, py::arg("position"))
      .def("ideal_inverse_projection", &PsdCamera::ideal_inverse_projection, py::arg("sensor"))
      .def(
          "spot",
          [](const PsdCamera& self, const Eigen::Vector2d& position, const Eigen::Vector3d& axis) {
            return self.spot(LedPose{position, axis});
          },
          py::arg("position"), py::arg("axis") = Eigen::Vector3d(1.0, 0.0, 0.0))
      .def(
          "expected_position_noise",
          [](const PsdCamera& self, const Eigen::Vector2d& position, const Eigen::Vector3d& axis,
             std::optional<PsdChainOptions> chain) {
            return self.expected_position_noise(LedPose{position, axis}, chain ? *chain : self.chain_options());
          },
          py::arg("position"), py::arg("axis") = Eigen::Vector3d(1.0, 0.0, 0.0), py::arg("chain") = py::none())
      .def(
          "electrode_currents",
          [](const PsdCamera& self, double u, double v, double photocurrent) -> std::optional<std::array<double, 4>> {
            std::array<double, 4> currents{};
            if (!self.electrode_currents(u, v, photocurrent, currents)) return std::nullopt;
            return currents;
          },
          py::arg("u"), py::arg("v"), py::arg("photocurrent"))
      .def_static("led_axis", &PsdCamera::led_axis, py::arg("yaw"), py::arg("pitch"));

  py::class_<PsdNoiseModel>(m, "PsdNoiseModel")
      .def(py::init<const PsdCamera&, const PsdChainOptions&>(), py::arg("camera"), py::arg("chain"))
      .def_property_readonly("chain_options", &PsdNoiseModel::chain_options)
      .def(
          "amplitude_statistics",
          [](const PsdNoiseModel& self, const std::array<double, 4>& lit_currents) {
            std::array<double, 4> amplitudes{}, sigmas{};
            self.amplitude_statistics(lit_currents, amplitudes, sigmas);
            return py::make_tuple(amplitudes, sigmas);
          },
          py::arg("lit_currents"), "(amplitudes, sigmas) of the chain's four channels for lit electrode currents [A].")
      .def(
          "estimate",
          [](const PsdNoiseModel& self, const Eigen::Vector2d& position, const Eigen::Vector3d& axis) {
            return self.estimate(LedPose{position, axis});
          },
          py::arg("position"), py::arg("axis") = Eigen::Vector3d(1.0, 0.0, 0.0));
}

}  // namespace

void bind_sim(py::module_& m) {
  bind_contour(m);
  bind_contact(m);
  bind_force_sensor(m);
  bind_psd_camera(m);
}

}  // namespace psdtrace::bindings

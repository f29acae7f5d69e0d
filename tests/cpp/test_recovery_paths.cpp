#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "psdtrace/error.hpp"
#include "psdtrace/kinematics.hpp"
#include "psdtrace/recovery.hpp"

using psdtrace::RowMatrixX2d;

namespace {

psdtrace::PanTiltArm paper_arm() {
  psdtrace::PanTiltArmOptions o;
  o.link_length = 0.35;
  o.plane_x = 0.35;
  return psdtrace::PanTiltArm(o);
}

//! Following ticks 1 ms apart with the tool centre at `centre` and the measured `force` [N].
void ticks_along(const std::vector<Eigen::Vector2d>& centre, const std::vector<Eigen::Vector2d>& force,
                 psdtrace::RecoveryTicks& ticks, RowMatrixX2d& centres) {
  const Eigen::Index n = static_cast<Eigen::Index>(centre.size());
  ticks.time.resize(n);
  ticks.encoder_joints = RowMatrixX2d::Zero(n, 2);
  ticks.force.resize(n, 2);
  ticks.following.assign(static_cast<std::size_t>(n), 1);
  centres.resize(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    ticks.time[i] = 1e-3 * static_cast<double>(i);
    centres.row(i) = centre[static_cast<std::size_t>(i)].transpose();
    ticks.force.row(i) = force[static_cast<std::size_t>(i)].transpose();
  }
}

}  // namespace

TEST(RecoveryPaths, EncoderCentresAreForwardKinematics) {
  const auto arm = paper_arm();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-0.3, 0.3);
  RowMatrixX2d joints(40, 2);
  for (int i = 0; i < 40; ++i) joints.row(i) << angle(rng), angle(rng);
  joints(7, 0) = std::nan("");
  const RowMatrixX2d centres = psdtrace::encoder_tool_centres(arm, joints);
  for (int i = 0; i < 40; ++i) {
    if (i == 7) {
      EXPECT_TRUE(std::isnan(centres(i, 0)) && std::isnan(centres(i, 1)));
      continue;
    }
    const Eigen::Vector2d expected = arm.forward(joints.row(i).transpose());
    EXPECT_DOUBLE_EQ(centres(i, 0), expected[0]);
    EXPECT_DOUBLE_EQ(centres(i, 1), expected[1]);
  }
}

TEST(RecoveryPaths, PsdCentresInvertTheLedOffsetTurningWithTheTool) {
  const auto arm = paper_arm();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(-0.35, 0.35);
  const double oy = 0.004, oz = 0.012;
  RowMatrixX2d joints(30, 2), led(30, 2);
  for (int i = 0; i < 30; ++i) {
    joints.row(i) << angle(rng), angle(rng);
    const Eigen::Vector2d q = joints.row(i).transpose();
    const double a = arm.tool_angle(q);
    // The plant's LED pose (Plant::led_pose), written out independently.
    led.row(i) = (arm.forward(q) + Eigen::Vector2d(std::cos(a) * oy - std::sin(a) * oz,
                                                   std::sin(a) * oy + std::cos(a) * oz)).transpose();
  }
  const RowMatrixX2d centres = psdtrace::psd_tool_centres(arm, led, joints, oy, oz);
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector2d expected = arm.forward(joints.row(i).transpose());
    EXPECT_NEAR(centres(i, 0), expected[0], 1e-15);
    EXPECT_NEAR(centres(i, 1), expected[1], 1e-15);
  }
  EXPECT_THROW(psdtrace::psd_tool_centres(arm, led.topRows(3), joints, oy, oz), psdtrace::InvalidArgument);
}

TEST(RecoveryPaths, AlignInterpolatesValidSamplesWithinTheGap) {
  // Samples of a linear motion p(t) = (1 + 2t, -3t), given out of order, one invalid, one gap.
  psdtrace::RecoveryLedTrack led;
  const std::vector<double> times = {0.0030, 0.0010, 0.0020, 0.0040, 0.0050, 0.0200, 0.0210};
  led.time = Eigen::Map<const Eigen::VectorXd>(times.data(), static_cast<Eigen::Index>(times.size()));
  led.position.resize(led.time.size(), 2);
  for (Eigen::Index k = 0; k < led.time.size(); ++k) led.position.row(k) << 1 + 2 * led.time[k], -3 * led.time[k];
  led.valid = {1, 1, 1, 0, 1, 1, 1};
  led.position.row(3) << 99.0, 99.0;  // the invalid sample must not be used
  Eigen::VectorXd ticks(6);
  ticks << 0.0005, 0.0015, 0.0030, 0.0045, 0.0100, 0.0205;
  RowMatrixX2d out(6, 2);
  std::vector<std::uint8_t> valid;
  psdtrace::align_to_ticks(led, ticks, 0.0025, out, valid);
  const std::vector<std::uint8_t> expected_valid = {0, 1, 1, 1, 0, 1};  // before the first; 15 ms gap
  EXPECT_EQ(valid, expected_valid);
  for (int i = 0; i < 6; ++i) {
    if (!valid[static_cast<std::size_t>(i)]) {
      EXPECT_TRUE(std::isnan(out(i, 0)));
      continue;
    }
    EXPECT_NEAR(out(i, 0), 1 + 2 * ticks[i], 1e-12);
    EXPECT_NEAR(out(i, 1), -3 * ticks[i], 1e-12);
  }
  EXPECT_THROW(psdtrace::align_to_ticks(led, ticks, 0.0, out, valid), psdtrace::InvalidArgument);
}

TEST(RecoveryPaths, ContactPointsLieOnTheSurfaceAlongTheForce) {
  // Tool centres on a circle of radius R + r around the origin, the force along the outward
  // normal (plus noise-free friction-free): contact points on the circle of radius R.
  const double R = 0.05, r = 0.005;
  const int n = 200;
  psdtrace::RecoveryTicks ticks;
  ticks.time.resize(n);
  ticks.encoder_joints = RowMatrixX2d::Zero(n, 2);
  ticks.force.resize(n, 2);
  ticks.following.assign(n, 1);
  RowMatrixX2d centres(n, 2);
  for (int i = 0; i < n; ++i) {
    const int k = n - 1 - i;  // rows in reverse time order: the path must come out sorted
    const double a = 0.1 + 2.5 * k / (n - 1.0);
    ticks.time[i] = 0.001 * k;
    centres.row(i) << (R + r) * std::cos(a), (R + r) * std::sin(a);
    ticks.force.row(i) << 2.0 * std::cos(a), 2.0 * std::sin(a);
  }
  ticks.following[10] = 0;                 // approach: dropped
  ticks.force.row(20) << 0.1, 0.0;         // below the threshold: dropped
  centres(30, 0) = std::nan("");           // no centre: dropped
  psdtrace::RecoveryOptions options;
  options.tool_radius = r;
  options.contact_force_threshold = 0.3;
  options.resample_spacing = 0.001;
  const auto path = psdtrace::contact_path(ticks, centres, options);
  ASSERT_EQ(path.contact_points.rows(), n - 3);
  EXPECT_EQ(path.used[10] + path.used[20] + path.used[30], 0);
  for (Eigen::Index j = 0; j < path.contact_points.rows(); ++j) {
    EXPECT_NEAR(path.contact_points.row(j).norm(), R, 1e-12);
    if (j > 0) EXPECT_GT(path.contact_time[j], path.contact_time[j - 1]);
  }
  // Resampled: points on the chords between kept contact points (at most the spacing plus one
  // contact step apart), so within that chord's sag c^2 / 8R of the circle.
  double chord = 0.0;
  for (Eigen::Index j = 1; j < path.contact_points.rows(); ++j) {
    chord = std::max(chord, (path.contact_points.row(j) - path.contact_points.row(j - 1)).norm());
  }
  chord += options.resample_spacing;
  ASSERT_GT(path.contour.rows(), 2);
  for (Eigen::Index j = 0; j < path.contour.rows(); ++j) {
    EXPECT_LE(path.contour.row(j).norm(), R + 1e-12);
    EXPECT_GE(path.contour.row(j).norm(), R - chord * chord / (8 * R) - 1e-12);
  }
  EXPECT_NEAR(path.contour(0, 0), path.contact_points(0, 0), 1e-15);
  const Eigen::Index last = path.contact_points.rows() - 1;
  EXPECT_NEAR(path.contour(path.contour.rows() - 1, 1), path.contact_points(last, 1), 1e-15);
  for (Eigen::Index j = 1; j < path.contour.rows(); ++j) {  // equal steps of at most the spacing
    EXPECT_LE((path.contour.row(j) - path.contour.row(j - 1)).norm(), options.resample_spacing + 1e-12);
  }

  options.resample_spacing = 0.0;
  EXPECT_THROW(psdtrace::contact_path(ticks, centres, options), psdtrace::InvalidArgument);
  options.resample_spacing = 0.001;
  ticks.following.pop_back();
  EXPECT_THROW(psdtrace::contact_path(ticks, centres, options), psdtrace::InvalidArgument);
}

TEST(RecoveryPaths, OverAConvexCornerThePathNormalReplacesTheFrictionLeanedForce) {
  // The tool slides along a floor (z = 0, y from +20 mm down to 0), rolls over the corner at the
  // origin (centres on a circle of radius r around it) and slides down the face y = 0. Friction
  // leans the force by atan(0.12) = 6.8 deg against the motion, below tangent_min_angle: on the
  // flats the measured direction stays (its point slides along the surface, no error), over the
  // corner the path normal is used: the contact points stay on the corner.
  const double r = 0.005, mu = 0.12, step = 2e-5;
  std::vector<Eigen::Vector2d> centre, normal;
  for (double y = 0.02; y > 0.0; y -= step) centre.emplace_back(y, r), normal.emplace_back(0.0, 1.0);
  for (double a = 0.5 * M_PI; a < M_PI; a += step / r) {
    centre.emplace_back(r * std::cos(a), r * std::sin(a));
    normal.emplace_back(std::cos(a), std::sin(a));
  }
  for (double z = 0.0; z > -0.02; z -= step) centre.emplace_back(-r, z), normal.emplace_back(-1.0, 0.0);
  std::vector<Eigen::Vector2d> force;
  for (const Eigen::Vector2d& nrm : normal) {
    const Eigen::Vector2d motion(-nrm.y(), nrm.x());  // -y on the floor, round the corner, -z down the face
    force.emplace_back(1.5 * (nrm - mu * motion));
  }
  psdtrace::RecoveryTicks ticks;
  RowMatrixX2d centres;
  ticks_along(centre, force, ticks, centres);
  psdtrace::RecoveryOptions options;
  options.tool_radius = r;
  options.resample_spacing = 0.0005;
  // The surface: the floor z = 0 (y > 0) and the face y = 0 (z < 0).
  auto off_surface = [](const Eigen::Vector2d& p) {
    if (p.y() >= 0.0 && p.x() >= 0.0) return std::abs(p.y());
    if (p.x() <= 0.0 && p.y() <= 0.0) return std::abs(p.x());
    return p.norm();  // beyond the corner: its distance to the corner
  };
  options.tangent_span = 0.0;  // the measured direction everywhere: off the corner by ~ r mu
  const auto measured = psdtrace::contact_path(ticks, centres, options);
  double worst_measured = 0.0;
  for (Eigen::Index j = 0; j < measured.contact_points.rows(); ++j) {
    worst_measured = std::max(worst_measured, off_surface(measured.contact_points.row(j).transpose()));
  }
  options.tangent_span = 0.001;
  const auto path = psdtrace::contact_path(ticks, centres, options);
  double worst = 0.0;
  for (Eigen::Index j = 0; j < path.contact_points.rows(); ++j) {
    worst = std::max(worst, off_surface(path.contact_points.row(j).transpose()));
  }
  EXPECT_GT(worst_measured, 0.5 * r * mu);
  EXPECT_LT(worst, 0.1 * r * mu) << worst;  // (the chords where the roll starts and ends lean a little)
  // On the flats away from the corner the measured direction is kept (no projection there).
  EXPECT_NEAR(path.contact_points(0, 0), centres(0, 0) - mu * r / std::hypot(1.0, mu), 1e-12);
}

TEST(RecoveryPaths, AtAConcaveCornerTheMeasuredForceIsKept) {
  // In along the floor (-y), out up the wall y = 0: the centre path has a kink at (r, r), no
  // normal there. The chords that cut the corner lean 45 deg from both faces' normals; the
  // measured force (the floor's, then the wall's, as when a free joint lifts the tool off the
  // floor) must be kept, not projected onto such a chord's normal (which would put the points
  // on the corner's bisector).
  const double r = 0.005, step = 2e-5;
  std::vector<Eigen::Vector2d> centre, force;
  for (double y = 0.02; y > r + 0.5 * step; y -= step) centre.emplace_back(y, r), force.emplace_back(0.2, 1.5);
  const std::size_t corner = centre.size();
  for (double z = r; z < 0.02; z += step) centre.emplace_back(r, z), force.emplace_back(1.5, -0.2);
  const Eigen::Index n = static_cast<Eigen::Index>(centre.size());
  psdtrace::RecoveryTicks ticks;
  RowMatrixX2d centres;
  ticks_along(centre, force, ticks, centres);
  psdtrace::RecoveryOptions options;
  options.tool_radius = r;
  options.tangent_span = 0.001;
  const auto path = psdtrace::contact_path(ticks, centres, options);
  ASSERT_EQ(path.contact_points.rows(), n);
  const Eigen::Index near = static_cast<Eigen::Index>(0.9 * options.tangent_span / step);  // chords cutting the corner
  for (Eigen::Index i = static_cast<Eigen::Index>(corner) - near; i < static_cast<Eigen::Index>(corner) + near; ++i) {
    const Eigen::Vector2d f = ticks.force.row(i).transpose();
    const Eigen::Vector2d expected = centres.row(i).transpose() - r * f / f.norm();
    const Eigen::Index from_corner = std::abs(i - static_cast<Eigen::Index>(corner));
    if (2 * from_corner < near) EXPECT_NEAR((path.contact_points.row(i).transpose() - expected).norm(), 0.0, 1e-12) << i;
    const Eigen::Vector2d p = path.contact_points.row(i).transpose();
    EXPECT_LT(std::min(std::abs(p.x()), std::abs(p.y())), 0.02 * r) << i;  // on the floor or the wall
  }
}

TEST(RecoveryPaths, NoContactGivesAnEmptyContour) {
  psdtrace::RecoveryTicks ticks;
  ticks.time = Eigen::VectorXd::LinSpaced(10, 0.0, 0.009);
  ticks.encoder_joints = RowMatrixX2d::Zero(10, 2);
  ticks.force = RowMatrixX2d::Zero(10, 2);
  ticks.following.assign(10, 1);
  const auto path = psdtrace::recover_encoder_path(paper_arm(), ticks, psdtrace::RecoveryOptions{});
  EXPECT_EQ(path.contact_points.rows(), 0);
  EXPECT_EQ(path.contour.rows(), 0);
  EXPECT_EQ(path.tool_centre.rows(), 10);
}

TEST(RecoveryPaths, OptionsAreValidated) {
  psdtrace::RecoveryOptions o;
  EXPECT_NO_THROW(psdtrace::validate(o));
  o.tool_radius = -1e-3;
  EXPECT_THROW(psdtrace::validate(o), psdtrace::InvalidArgument);
  o = {};
  o.contact_force_threshold = 0.0;
  EXPECT_THROW(psdtrace::validate(o), psdtrace::InvalidArgument);
  o = {};
  o.max_psd_gap = std::nan("");
  EXPECT_THROW(psdtrace::validate(o), psdtrace::InvalidArgument);
}

TEST(RecoveryPaths, JitterIsDecimatedAndNoisyPathsAreNotInflated) {
  // A straight 10 cm run sampled every 0.1 mm with +-1 mm noise across it: its arc length is
  // ~20x the run's; the contour must not have more points than the contact points.
  const int n = 1000;
  psdtrace::RecoveryTicks ticks;
  ticks.time = Eigen::VectorXd::LinSpaced(n, 0.0, 0.999);
  ticks.encoder_joints = RowMatrixX2d::Zero(n, 2);
  ticks.force = RowMatrixX2d::Zero(n, 2);
  ticks.force.col(1).setConstant(1.5);
  ticks.following.assign(n, 1);
  RowMatrixX2d centres(n, 2);
  for (int i = 0; i < n; ++i) centres.row(i) << -1e-4 * i, (i % 2 ? 1e-3 : -1e-3);
  psdtrace::RecoveryOptions options;
  options.resample_spacing = 5e-4;
  const auto noisy = psdtrace::contact_path(ticks, centres, options);
  EXPECT_LE(noisy.contour.rows(), n);
  // Quantisation jitter (one 65 um count back and forth) on a slow run: decimated away.
  for (int i = 0; i < n; ++i) centres.row(i) << -1e-4 * i, (i % 2 ? 6.5e-5 : 0.0);
  const auto jitter = psdtrace::contact_path(ticks, centres, options);
  const double length = (jitter.contour.row(0) - jitter.contour.row(jitter.contour.rows() - 1)).norm();
  EXPECT_NEAR(length, 0.0999, 1e-4);
  EXPECT_LE(jitter.contour.rows(), static_cast<Eigen::Index>(std::ceil(0.1 / 5e-4 * 1.01)) + 1);
}

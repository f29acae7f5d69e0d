"""Contact forces against a NumPy reference of the penalty + regularised Coulomb law."""

import numpy as np
import pytest

from psdtrace import sim


def flat():
    return sim.contour(np.array([[0.12, 0.0], [-0.12, 0.0]]))


def reference_force(centre, velocity, radius, k, c, mu, v_eps):
    """Flat floor z = 0, material below: normal +z, tangent -y (direction of travel)."""
    penetration = radius - centre[1]
    if penetration <= 0:
        return np.zeros(2)
    normal_force = max(0.0, k * penetration - c * velocity[1])
    sliding = -velocity[0]
    friction = -mu * normal_force * sliding / np.sqrt(sliding**2 + v_eps**2)
    return np.array([-friction, normal_force])


def test_force_matches_reference_on_a_floor():
    options = dict(tool_radius=0.004, stiffness=1.5e4, damping=30.0, friction_coefficient=0.25,
                   friction_smoothing_velocity=2e-3)
    model = sim.contact_model(flat(), **options)
    rng = np.random.default_rng(4)
    centres = np.column_stack([rng.uniform(-0.1, 0.1, 500), rng.uniform(0.0, 0.006, 500)])
    velocities = rng.uniform(-0.03, 0.03, (500, 2))
    forces, penetrations = model.evaluate_batch(centres, velocities)
    reference = np.array([reference_force(p, v, 0.004, 1.5e4, 30.0, 0.25, 2e-3) for p, v in zip(centres, velocities)])
    np.testing.assert_allclose(forces, reference, atol=1e-9)
    np.testing.assert_allclose(penetrations, np.maximum(0.004 - centres[:, 1], 0.0), atol=1e-15)
    single = model.evaluate(centres[0], velocities[0])
    np.testing.assert_allclose(single.force, forces[0])


def test_static_force_is_stiffness_times_penetration_on_the_sinusoid():
    from shapely.geometry import LineString, Point
    from shapely.ops import nearest_points

    options = sim.ContactOptions()
    model = sim.ContactModel(sim.contour("sinusoid"), options)
    line = LineString(model.contour.points)
    rng = np.random.default_rng(8)
    for y in rng.uniform(-0.1, 0.1, 100):
        surface = 0.02 * np.sin(2 * np.pi * y / (0.2 / 1.5))
        centre = np.array([y, surface + rng.uniform(0.0045, 0.0049)])
        # Reference (shapely): penetration and direction from the nearest point of the polyline.
        nearest = np.asarray(nearest_points(line, Point(centre))[0].coords[0])
        distance = np.linalg.norm(centre - nearest)
        result = model.evaluate(centre, np.zeros(2))
        assert result.in_contact and result.contact_count == 1
        expected = options.stiffness * (options.tool_radius - distance) * (centre - nearest) / distance
        np.testing.assert_allclose(result.force, expected, rtol=1e-7, atol=1e-9)
        assert result.contacts[0].penetration == pytest.approx(options.tool_radius - distance, abs=1e-12)
        assert result.force[1] > 0  # the surface below pushes up


def test_no_force_out_of_contact_and_friction_opposes_sliding():
    model = sim.contact_model(sim.contour("step90"), friction_coefficient=0.3, damping=0.0)
    assert not model.evaluate([0.0, 0.05], [0.01, -0.01]).in_contact
    assert np.all(model.evaluate([0.0, 0.05], [0.01, -0.01]).force == 0.0)
    top = 0.03 - 0.03 * 0.08 / 0.22
    for speed in (-0.02, -0.001, 0.001, 0.02):
        result = model.evaluate([0.0, top + 0.0049], [speed, 0.0])
        assert result.force[0] * speed < 0
        assert abs(result.force[0]) <= 0.3 * result.force[1] + 1e-12


def test_bad_options_name_the_field():
    with pytest.raises(ValueError, match="stiffness must be > 0"):
        sim.contact_model(flat(), stiffness=-1.0)
    with pytest.raises(ValueError, match="friction_coefficient"):
        sim.contact_model(flat(), friction_coefficient=-0.1)
    with pytest.raises(ValueError, match="unknown key contact.mu"):
        sim.contact_model(flat(), mu=0.1)

"""The three cones against the paper's numbers and against their cubes."""

import numpy as np
import pytest

from planner.cones import CUBE_VERTICES, dynamics_cone, no_slip_cone, velocity_cone


def test_velocity_cone_points(robot):
    c = velocity_cone(robot)
    assert c.translational_max == pytest.approx(1.18, abs=0.005)
    assert c.rotational_max == pytest.approx(16.86, abs=0.005)
    c58 = velocity_cone(robot, 58.0)
    assert c58.translational_max == pytest.approx(1.16, abs=0.005)
    assert c58.rotational_max == pytest.approx(16.57, abs=0.005)
    # the closed forms of READING-NOTES
    u, r, L = robot.wheel_speed_limit_rad_s, robot.wheel_radius_m, robot.wheel_distance_m
    assert c.translational_max == pytest.approx(r * u)
    assert c.rotational_max == pytest.approx(r * u / L)
    line = c.limit_line()
    assert line["slope"] == pytest.approx(16.86 / 1.18, rel=1e-3)


def test_velocity_cone_extremes_of_the_whole_polytope(robot):
    c = velocity_cone(robot)
    u, r = robot.wheel_speed_limit_rad_s, robot.wheel_radius_m
    assert np.hypot(c.vertices[:, 0], c.vertices[:, 1]).max() == pytest.approx(4 * r * u / 3)
    # hexagon vertex at zero rotation: 2 r u / sqrt(3)
    d = np.array([1.0, 0.0, 0.0])
    A, b = c.inequalities()
    s = A @ d
    assert np.min(b[s > 0] / s[s > 0]) == pytest.approx(2 * r * u / np.sqrt(3))


def test_dynamics_cone_at_zero_speed(robot):
    c = dynamics_cone(robot)
    assert c.translational_max == pytest.approx(7.89, abs=0.01)
    assert c.rotational_max == pytest.approx(333, abs=0.5)
    # the printed line phi'' + (333/7.9) a = 333
    assert c.limit_line()["slope"] == pytest.approx(333 / 7.9, rel=0.005)


def test_no_slip_cone(robot):
    c = no_slip_cone(robot)
    g, mu = robot.gravity_m_s2, robot.friction
    assert c.translational_max == pytest.approx(1.226, abs=0.0005)
    assert c.translational_max == pytest.approx(mu * g / 2)
    assert c.rotational_max == pytest.approx(88.1, abs=0.05)
    paper = no_slip_cone(robot.replace(inertia_kg_m2=0.4 * robot.mass_kg * robot.wheel_distance_m**2))
    assert paper.rotational_max == pytest.approx(87.6, abs=0.05)
    assert np.hypot(c.vertices[:, 0], c.vertices[:, 1]).max() == pytest.approx(2 * mu * g / 3)


def test_no_slip_cone_is_independent_of_mass_and_radius(robot):
    a = no_slip_cone(robot)
    b = no_slip_cone(robot.replace(mass_kg=7.0, inertia_kg_m2=robot.inertia_kg_m2 * 7 / 2.36, wheel_radius_m=0.05))
    np.testing.assert_allclose(a.vertices, b.vertices, rtol=1e-12)


@pytest.mark.parametrize("make", [velocity_cone, dynamics_cone, no_slip_cone])
def test_vertices_are_images_of_the_cube(robot, make):
    c = make(robot)
    A, b = c.inequalities()
    # each vertex is on exactly three facets and inside all others
    for v in c.vertices:
        slack = b - A @ v
        assert np.all(slack > -1e-9)
        assert np.sum(np.abs(slack) < 1e-9 * np.abs(b).max()) == 3
    # mapping back gives the cube's vertices
    np.testing.assert_allclose(c.cube_coordinates(c.vertices), CUBE_VERTICES, atol=1e-12)
    # margin is 0 on the boundary, 1 at the centre, negative outside
    assert np.allclose(c.margin(c.vertices), 0, atol=1e-12)
    assert c.margin(np.zeros(3)) == pytest.approx(1.0)
    assert c.margin(1.01 * c.vertices[0]) < 0


def test_rotation_invariant_cone_is_inside_the_polytope_at_every_heading(robot):
    rng = np.random.default_rng(0)
    for make in (velocity_cone, no_slip_cone, dynamics_cone):
        c = make(robot)
        inv = c.invariant
        # points on the invariant cone's surface, at random headings
        z = rng.uniform(-1, 1, 400) * inv.apex
        th = rng.uniform(0, 2 * np.pi, 400)
        rad = inv.limit(z)
        pts = np.column_stack([rad * np.cos(th), rad * np.sin(th), z])
        assert np.all(c.ratio(pts) <= 1 + 1e-9)
        # and it touches the polytope (it is the largest such cone)
        np.testing.assert_allclose(c.inradius_at(np.array([0.0, 0.5 * inv.apex])), inv.limit([0.0, 0.5 * inv.apex]))


def test_inscribed_polygon_is_inside_the_cone(robot):
    inv = velocity_cone(robot).invariant
    A, b = inv.polygon(16)
    assert A.shape == (32, 3)
    # polygon vertices at each level lie on the cone's circle
    z = 0.3 * inv.apex
    theta = 2 * np.pi * (np.arange(16) + 0.5) / 16
    verts = np.column_stack([inv.limit(z) * np.cos(theta), inv.limit(z) * np.sin(theta), np.full(16, z)])
    np.testing.assert_allclose((A @ verts.T).max(axis=0), b[0], rtol=1e-12)
    assert np.allclose(inv.margin(verts), 0, atol=1e-12)


def test_dynamics_cone_shrinks_with_speed(robot):
    still = dynamics_cone(robot)
    w = robot.wheel_speeds([0.0, 1.0, 0.0])
    moving = dynamics_cone(robot, w)
    # at speed the back-EMF leaves less forward acceleration
    assert moving.D_prime[1] < still.D_prime[1]
    # the cone is the exact image of the voltage cube through the EOM at that state
    for Ec in CUBE_VERTICES:
        acc = robot.body_velocity(robot.wheel_accel(w, Ec * robot.voltage_max_V))
        assert moving.ratio(acc) == pytest.approx(1.0)

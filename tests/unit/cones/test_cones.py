"""The three cones against the paper's numbers and against their cubes."""

import numpy as np
import pytest

from planner.cones.cones import CUBE_VERTICES, LinearCone, dynamics_cone, no_slip_cone, velocity_cone
from planner.robot.model import TWIST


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
    np.testing.assert_allclose(a.vertices, b.vertices, rtol=1e-12, atol=1e-12)  # J's cos(90 deg) ~ 6e-17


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
    v = np.array([0.0, 1.0, 0.0])
    moving = dynamics_cone(robot, v)
    # at speed the back-EMF leaves less forward acceleration
    assert moving.ray([0.0, 1.0, 0.0])[1] < still.D_prime[1]
    # the cone is the exact image of the voltage cube through the EOM at that state
    state = np.concatenate([np.zeros(3), v])
    for Ec in CUBE_VERTICES:
        acc = robot.f(state, Ec * robot.voltage_max_V)[TWIST]
        assert moving.ratio(acc) == pytest.approx(1.0)


def test_paper_points_best_translations_and_traction_limit(robot):
    u, r, L = robot.wheel_speed_limit_rad_s, robot.wheel_radius_m, robot.wheel_distance_m
    mu, g, m, J = robot.friction, robot.gravity_m_s2, robot.mass_kg, robot.inertia_kg_m2
    vc, dc, nc = velocity_cone(robot), dynamics_cone(robot), no_slip_cone(robot)
    assert u == pytest.approx(59.00, abs=0.005)
    # D' on the facet nearest +y (six facets are equally near), P' on the rotational axis
    np.testing.assert_allclose(vc.D_prime, [0.0, r * u, 0.0], atol=1e-12)
    np.testing.assert_allclose(vc.P_prime, [0.0, 0.0, r * u / L], rtol=1e-12)
    assert vc.rotational_max == pytest.approx(16.857, abs=5e-4)
    np.testing.assert_allclose(nc.D_prime, [0.0, mu * g / 2, 0.0], atol=1e-12)
    assert nc.rotational_max == pytest.approx(mu * g * m * L / J, rel=1e-12)
    assert nc.rotational_max == pytest.approx(88.08, abs=0.005)
    assert dc.translational_max == pytest.approx(7.895, abs=5e-4)
    assert dc.rotational_max == pytest.approx(333.1, abs=0.05)
    assert dc.D_prime[1] == pytest.approx(dc.translational_max, rel=1e-12)
    # the largest zero-rotation translation over all directions: the hexagons' vertices
    assert vc.best_translation == pytest.approx(2 * r * u / np.sqrt(3), rel=1e-12)
    assert vc.best_translation == pytest.approx(1.362, abs=1e-3)   # 1.3625 (READING-NOTES: 1.362)
    assert nc.best_translation == pytest.approx(mu * g / np.sqrt(3), rel=1e-12)
    assert nc.best_translation == pytest.approx(1.416, abs=5e-4)
    assert robot.traction_limit_N == pytest.approx(mu * m * g / 3)
    assert nc.actuator_limit == robot.traction_limit_N and dc.actuator_limit == robot.voltage_max_V
    assert vc.actuator_limit == u


@pytest.mark.parametrize("make", [velocity_cone, dynamics_cone, no_slip_cone])
def test_three_wheel_cones_are_parallelepipeds(robot, make):
    c = make(robot)
    # the rows are G^-1's, in wheel order: row i is actuator i at its limit
    np.testing.assert_allclose(c.rows, np.linalg.inv(c.G), rtol=1e-12, atol=1e-15 * np.abs(c.rows).max())
    # the general vertex enumeration finds the same eight vertices as the cube's image
    general = LinearCone(c.name, c.rows, c.offset)
    assert general.G is None and len(general.vertices) == 8
    d = np.abs(general.vertices[:, None, :] - c.vertices[None, :, :]).max(axis=2) / np.abs(c.vertices).max()
    assert d.min(axis=0).max() < 1e-12 and d.min(axis=1).max() < 1e-12
    # six quadrilateral faces: face k holds the cube vertices with c_k = +1 (k < 3) or -1
    assert len(c.faces) == 6
    for k, face in enumerate(c.faces):
        assert sorted(face.tolist()) == np.flatnonzero(CUBE_VERTICES[:, k % 3] == (1 if k < 3 else -1)).tolist()

"""The MuJoCo model equals the DH kinematics; the die and camera are as specified."""

import math

import mujoco
import numpy as np
import pytest

from servonet.errors import ConfigError
from servonet.kinematics import MECA500, forward_kinematics, geometric_jacobian
from servonet.sim import SimWorld, WorldConfig
from servonet.sim.mjcf import m_to_mm
from servonet.sim.model import build_mjcf, endoscope_intrinsics
from servonet.sim.parts import DIE_FACE_PIPS


@pytest.fixture(scope="module")
def world():
    w = SimWorld(WorldConfig())
    yield w
    w.close()


def _random_q(rng):
    lim = MECA500.joint_limits_deg.copy()
    lim[5] = [-400.0, 400.0]
    return rng.uniform(lim[:, 0], lim[:, 1])


def test_site_pose_equals_forward_kinematics(world):
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = _random_q(rng)
        world.set_joints(q)
        np.testing.assert_allclose(world.tcp_matrix(), forward_kinematics(q), atol=1e-9)


def test_home_tcp_and_qpos_units(world):
    world.set_joints(np.zeros(6))
    np.testing.assert_allclose(world.tcp_matrix()[:3, 3], [245.0, 0.0, 253.0], atol=1e-9)
    world.set_joints([10, 20, 30, 40, 50, 60])
    np.testing.assert_allclose(world.data.qpos[:6], np.deg2rad([10, 20, 30, 40, 50, 60]))


def test_mujoco_site_jacobian_equals_geometric_jacobian(world):
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = _random_q(rng)
        world.set_joints(q)
        np.testing.assert_allclose(world.site_jacobian(), geometric_jacobian(q), atol=1e-8)


def test_joint_ranges_come_from_table(world):
    np.testing.assert_allclose(np.rad2deg(world.model.jnt_range[:6]), MECA500.joint_limits_deg)


def test_die_pips_standard_layout(world):
    counts = dict(DIE_FACE_PIPS)
    for normal, n in counts.items():
        opposite = tuple(-c for c in normal)
        assert n + counts[opposite] == 7
    assert counts[(0, 0, 1)] == 5
    names = [world.model.geom(i).name for i in range(world.model.ngeom)]
    assert sum(name.startswith("pip") for name in names) == 21
    # Top-face pips stand proud of the face.
    world.place_die(255.0, 0.0, 0.0)
    top = [i for i, name in enumerate(names) if name.startswith("pip5_")]
    z_top_mm = np.array([_mesh_vertices_mm(world, i)[:, 2].max() for i in top])
    assert np.all(z_top_mm > 16.05) and np.all(z_top_mm < 16.5)


def test_pips_are_prism_meshes_centred_on_their_faces(world):
    """Each pip: pip_segments-gon prism, vertices on the rim circles of radius pip_radius_mm."""
    d = world.cfg.die
    world.place_die(255.0, 0.0, 0.0)
    pips = [i for i in range(world.model.ngeom) if world.model.geom(i).name.startswith("pip")]
    for i in pips:
        assert world.model.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH
        verts = _mesh_vertices_mm(world, i)
        assert len(verts) == 2 * d.pip_segments
        centre = m_to_mm(world.data.geom_xpos[i])
        np.testing.assert_allclose(verts.mean(axis=0), centre, atol=1e-6)
        # The axis is the die face normal, a base axis at yaw 0: the radius is in its plane.
        axis = np.argmax(np.ptp(verts, axis=0) < 1.0)
        rim = np.delete(verts - centre, axis, axis=1)
        np.testing.assert_allclose(np.linalg.norm(rim, axis=1), d.pip_radius_mm, atol=1e-5)
        np.testing.assert_allclose(np.abs(verts[:, axis] - centre[axis]), d.pip_proud_mm, atol=1e-5)
        # Centred on a face: half an edge from the die centre along the axis.
        offset = np.abs(centre - [255.0, 0.0, d.size_mm / 2])[axis]
        assert offset == pytest.approx(d.size_mm / 2, abs=1e-6)


def test_pip_segments_below_three_is_a_config_error():
    cfg = WorldConfig()
    cfg.die.pip_segments = 2
    with pytest.raises(ConfigError, match="pip_segments"):
        build_mjcf(cfg)


def _mesh_vertices_mm(world, geom_id):
    """World positions of a mesh geom's vertices, mm."""
    m = world.model
    mesh = m.geom_dataid[geom_id]
    verts = m.mesh_vert[m.mesh_vertadr[mesh] : m.mesh_vertadr[mesh] + m.mesh_vertnum[mesh]]
    rot = world.data.geom_xmat[geom_id].reshape(3, 3)
    return m_to_mm(verts.astype(float) @ rot.T + world.data.geom_xpos[geom_id])


def test_die_yaw_and_removal(world):
    world.place_die(220.0, 30.0, 90.0)
    np.testing.assert_allclose(world.die_xy_mm(), [220.0, 30.0])
    i = world.model.body("die").id
    rot = world.data.xmat[i].reshape(3, 3)
    np.testing.assert_allclose(rot[:, 0], [0.0, 1.0, 0.0], atol=1e-12)
    world.remove_die()
    assert world.die_xy_mm() is None and world.tcp_die_error_mm() is None


def test_fovy_from_diagonal_fov():
    intr = endoscope_intrinsics(WorldConfig())
    half_diag = math.hypot(intr["width"] / 2, intr["height"] / 2) / intr["fx"]
    assert math.degrees(2 * math.atan(half_diag)) == pytest.approx(67.0, abs=1e-9)
    assert intr["fovy_deg"] == pytest.approx(43.32, abs=0.01)

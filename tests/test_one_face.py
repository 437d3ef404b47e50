"""One-face laws: tables that hold a plate's two faces apart, and the engine acting on every face.

A plate table is the force of both faces of a plate; a one-face table (rft.backends.table) holds
the upper face's law in ``alpha`` and the lower face's in ``lower_alpha``, and the engine then
integrates every wetted face, trailing ones included, with weight 1.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import rft
from rft.angles import element_angles, local_frame, on_beta_cut
from rft.backends.table import FACE_LAW, LOWER_ALPHA
from rft.tables.schema import TableError, read_table, save_table

from _table_helpers import li_table, li_values, one_face_table
from naive_engine import naive_wrench

STEP = 5.0


def _laws(beta, gamma):
    """Two different smooth laws for the upper and lower faces (N/m^3)."""
    li = li_values(beta, gamma)
    b, g = np.meshgrid(beta, gamma, indexing="ij")
    lower = 0.3 * li + 1.0e4 * np.stack([np.sin(b + 0.3) * np.cos(g), np.cos(2 * b) + g], -1)
    return 0.7 * li, lower


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    root = tmp_path_factory.mktemp("one_face")
    beta, gamma, plate = li_table(root / "plate.h5", step=STEP)
    upper, lower = _laws(beta, gamma)
    one_face_table(root / "faces.h5", upper, lower, step=STEP)
    half = 0.5 * plate
    one_face_table(root / "halves.h5", half, half, step=STEP)
    return root


def _elements(m, rng):
    """Unit normals and velocities in every relation: leading, trailing, tangential-ish, vertical
    normals and motions, normals in the plane of motion."""
    n = rng.normal(size=(m, 3))
    v = rng.normal(size=(m, 3))
    k = m // 6
    n[:k] = [0.0, 0.0, -1.0]
    n[k:2 * k] = [0.0, 0.0, 1.0]
    n[2 * k:3 * k, 2] = 0.0
    v[3 * k:4 * k, :2] = 0.0
    n /= np.linalg.norm(n, axis=1)[:, None]
    return n, v


def _reference(backend, normals, velocities):
    """Slow oracle: angles and frame from rft.angles, the upper law for n_z >= 0 and the lower
    one otherwise, the sign-cut mean of beta and -beta."""
    beta, gamma, _ = element_angles(normals, velocities)
    r_hat, _, z_hat = local_frame(normals, velocities)
    upper = normals[:, 2] >= 0
    out = np.zeros((len(normals), 2))
    cut = on_beta_cut(normals, velocities)
    for face, rows in (("upper", upper), ("lower", ~upper)):
        ax, az = backend.rfp(beta[rows], gamma[rows], face=face)
        mx, mz = backend.rfp(-beta[rows], gamma[rows], face=face)
        c = cut[rows]
        out[rows, 0] = np.where(c, 0.5 * (ax + mx), ax)
        out[rows, 1] = np.where(c, 0.5 * (az + mz), az)
    return -out[:, :1] * r_hat + out[:, 1:] * z_hat


@pytest.mark.parametrize("method", ["linear", "cubic"])
def test_each_face_takes_its_own_law_leading_or_trailing(tables, method):
    backend = rft.get_backend("table", path=tables / "faces.h5", method=method)
    assert backend.one_face
    rng = np.random.default_rng(4)
    n, v = _elements(3000, rng)
    got = backend.alpha(n, v)
    np.testing.assert_allclose(got, _reference(backend, n, v), rtol=0, atol=1e-9 * 2e5)
    trailing = np.einsum("ij,ij->i", n, v) < 0
    assert trailing.sum() > 500 and np.abs(got[trailing]).max() > 1e3  # trailing faces act


def test_the_plate_law_of_a_one_face_table_is_the_sum_of_its_faces(tables):
    backend = rft.get_backend("table", path=tables / "faces.h5")
    b, g = np.radians([-80.0, -20.0, 0.0, 35.0, 90.0]), np.radians([-90.0, -10.0, 0.0, 50, 90])
    plate = np.array(backend.rfp(b, g))
    faces = np.array(backend.rfp(b, g, face="upper")) + np.array(backend.rfp(b, g, face="lower"))
    np.testing.assert_allclose(plate, faces, rtol=1e-12)
    with pytest.raises(ValueError, match="face"):
        backend.rfp(b, g, face="front")
    with pytest.raises(ValueError, match="beta in"):
        backend.rfp(2.0, 0.3, face="upper")
    plate_table = rft.get_backend("table", path=tables / "plate.h5")
    assert not plate_table.one_face
    with pytest.raises(ValueError, match="one-face table"):
        plate_table.rfp(b, g, face="upper")


def _bodies():
    return {"box": trimesh.creation.box(extents=(0.04, 0.03, 0.02)),
            "sphere": trimesh.creation.icosphere(subdivisions=2, radius=0.015),
            "cylinder": trimesh.creation.cylinder(radius=0.01, height=0.04, sections=16)}


@pytest.mark.parametrize("name", sorted(_bodies()))
def test_the_engine_integrates_every_face_of_a_one_face_law(tables, name):
    """rft.wrench against the face-by-face oracle, poses crossing the surface and rotating."""
    backend = rft.get_backend("table", path=tables / "faces.h5")
    body = rft.Body(_bodies()[name])
    rng = np.random.default_rng(7)
    for _ in range(4):
        rotation = trimesh.transformations.random_rotation_matrix(rng.random(3))[:3, :3]
        position = np.array([0.0, 0.0, -0.01 * rng.uniform(0.2, 3.0)])
        v, w = rng.normal(size=3) * 0.1, rng.normal(size=3)
        got = rft.wrench(body, backend, position=position, rotation=rotation, velocity=v,
                         angular_velocity=w)
        force, torque, _ = naive_wrench(body, backend, position, rotation, v, w)
        scale = np.abs(force).max()
        np.testing.assert_allclose(got.force, force, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(got.torque, torque, rtol=0, atol=1e-9 * scale * 0.05)
    # the trailing faces carry force: a plate law on the same faces differs
    details = rft.wrench(body, backend, position=(0, 0, -0.05), velocity=(0.01, 0, -0.01),
                         details=True)
    trailing = np.einsum("fj,j->f", body.normals, (0.01, 0, -0.01)) < 0
    assert details.weight[trailing].min() == 1.0
    assert np.abs(details.face_force[trailing]).sum() > 0.05 * np.abs(details.force).sum()


def test_occlusion_shadows_leading_faces_only(tables):
    """A trailing face looks into its own body along the velocity: it is never occluded, so a
    convex body's force does not change with occlusion on; a concave one (an L of two boxes)
    loses its shadowed leading faces only, as the face-by-face oracle says."""
    backend = rft.get_backend("table", path=tables / "faces.h5")
    v = np.array([0.01, 0.0, -0.004])
    sphere = rft.Body(_bodies()["sphere"])
    plain = rft.wrench(sphere, backend, position=(0, 0, -0.05), velocity=v)
    shaded = rft.wrench(sphere, backend, position=(0, 0, -0.05), velocity=v, occlusion="numpy")
    np.testing.assert_allclose(shaded.force, plain.force, rtol=1e-12)
    with pytest.warns(UserWarning, match="watertight"):  # two touching boxes, not a union
        ell = rft.Body(trimesh.util.concatenate([
            trimesh.creation.box(extents=(0.04, 0.02, 0.01)),
            trimesh.creation.box(extents=(0.01, 0.02, 0.03),
                                 transform=trimesh.transformations.translation_matrix(
                                     (0.015, 0.0, 0.02)))]))
    got = rft.wrench(ell, backend, position=(0, 0, -0.08), velocity=v, occlusion="numpy",
                     details=True)
    force, _, _ = naive_wrench(ell, backend, (0, 0, -0.08), velocity=v, occlusion=True)
    np.testing.assert_allclose(got.force, force, rtol=0, atol=1e-9 * np.abs(force).max())
    assert got.occluded.any()


def test_a_thin_plate_gets_the_plate_law_from_halves_of_it(tables):
    """Upper and lower laws each half the plate table: a thin plate (a closed 0.1 mm box) gets
    from the one-face table the force the plate table gives its leading face, in every
    direction, the edgewise one included (where the plate law needs tangential_weight 0.5)."""
    halves = rft.get_backend("table", path=tables / "halves.h5")
    plate = rft.get_backend("table", path=tables / "plate.h5")
    body = rft.Body(trimesh.creation.box(extents=(0.04, 0.04, 1e-4)))
    for tilt in np.radians([0.0, 20.0, 45.0, 80.0]):
        rotation = trimesh.transformations.rotation_matrix(tilt, (0, 1, 0))[:3, :3]
        for angle in np.radians([-90.0, -30.0, 0.0, 10.0, 60.0, 90.0]):
            v = 0.01 * np.array([np.cos(angle), 0.0, -np.sin(angle)])
            a = rft.wrench(body, halves, position=(0, 0, -0.06), rotation=rotation, velocity=v)
            b = rft.wrench(body, plate, position=(0, 0, -0.06), rotation=rotation, velocity=v)
            # the 0.1 mm edge faces differ (both laws act on them): 4 edges of 1e-4 / 0.04
            np.testing.assert_allclose(a.force, b.force, rtol=0,
                                       atol=0.02 * np.abs(b.force).max())


def test_a_scene_uses_one_face_laws_body_by_body(tables):
    faces = rft.get_backend("table", path=tables / "faces.h5")
    plate = rft.get_backend("table", path=tables / "plate.h5")
    sphere = rft.Body(_bodies()["sphere"])
    scene = rft.Scene([sphere, sphere], [faces, plate])
    position = np.array([[0.0, 0.0, -0.05], [0.1, 0.0, -0.05]])
    velocity = np.array([[0.01, 0.0, -0.01]] * 2)
    got = scene.wrench(position, np.stack([np.eye(3)] * 2), velocity, np.zeros((2, 3)))
    for k, law in enumerate((faces, plate)):
        alone = rft.wrench(sphere, law, position=position[k], velocity=velocity[k])
        np.testing.assert_allclose(got.force[k], alone.force, rtol=1e-10)


def test_a_one_face_table_without_its_lower_law_is_refused(tables, tmp_path):
    table = read_table(tables / "faces.h5")
    from dataclasses import replace

    broken = tmp_path / "broken.h5"
    save_table(replace(table, extra={}), broken)
    with pytest.raises(TableError, match=LOWER_ALPHA):
        rft.get_backend("table", path=broken)
    bad = np.array(table.extra[LOWER_ALPHA])
    bad[3, 4, 1] = np.nan
    save_table(replace(table, extra={LOWER_ALPHA: bad}), tmp_path / "nan.h5")
    with pytest.raises(TableError, match="NaN"):
        rft.get_backend("table", path=tmp_path / "nan.h5")
    assert table.attrs[FACE_LAW]

"""Tests of rft.Body: per-face data, file input, origin, mesh checks and repairs."""

import warnings

import numpy as np
import pytest
import trimesh

import rft


def box():
    return trimesh.creation.box((0.1, 0.06, 0.02))


def test_face_data_matches_trimesh():
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    body = rft.Body(mesh)
    f = len(mesh.faces)
    assert body.n_faces == f
    for name, shape in [("triangles", (f, 3, 3)), ("centroids", (f, 3)), ("normals", (f, 3)),
                        ("areas", (f,))]:
        array = getattr(body, name)
        assert array.shape == shape and array.dtype == np.float64 and array.flags.c_contiguous
        assert not array.flags.writeable
    np.testing.assert_allclose(body.normals, mesh.face_normals, atol=1e-12)
    np.testing.assert_allclose(body.areas, mesh.area_faces, rtol=1e-12)
    np.testing.assert_allclose(body.centroids, mesh.triangles_center, atol=1e-15)
    np.testing.assert_allclose(body.area, mesh.area, rtol=1e-12)
    np.testing.assert_array_equal(body.vertices[body.faces], body.triangles)


def test_origin_shifts_vertices_only():
    mesh = box()
    origin = np.array([0.01, -0.02, 0.03])
    body = rft.Body(mesh, origin=origin)
    np.testing.assert_array_equal(body.origin, origin)
    np.testing.assert_allclose(body.triangles, mesh.triangles - origin, atol=1e-15)
    np.testing.assert_allclose(body.centroids, mesh.triangles_center - origin, atol=1e-15)
    np.testing.assert_allclose(body.normals, rft.Body(mesh).normals)
    moved = body.with_origin((0, 0, 0))
    np.testing.assert_allclose(moved.triangles, mesh.triangles, atol=1e-15)
    assert moved.mesh is body.mesh or np.array_equal(moved.mesh.vertices, body.mesh.vertices)
    np.testing.assert_array_equal(rft.Body(mesh).origin, np.zeros(3))


def test_input_mesh_is_not_modified():
    mesh = box()
    mesh.invert()
    before = mesh.faces.copy()
    with pytest.warns(UserWarning, match="inward normals"):
        rft.Body(mesh)
    np.testing.assert_array_equal(mesh.faces, before)


@pytest.mark.parametrize("suffix", ["stl", "obj", "ply"])
def test_reads_mesh_files(tmp_path, suffix):
    mesh = trimesh.creation.icosphere(subdivisions=1, radius=0.05)
    path = tmp_path / f"shape.{suffix}"
    mesh.export(path)
    for source in (path, str(path)):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a clean file gives no warning
            body = rft.Body(source)
        assert body.n_faces == len(mesh.faces)
        np.testing.assert_allclose(body.area, mesh.area, rtol=1e-6)


def test_unreadable_input():
    with pytest.raises(TypeError, match="mesh must be a trimesh.Trimesh or a mesh file path"):
        rft.Body(np.zeros((3, 3)))


def test_empty_mesh():
    with pytest.raises(ValueError, match="mesh has no faces"):
        rft.Body(trimesh.Trimesh(vertices=np.zeros((0, 3)), faces=np.zeros((0, 3), int)))


def test_non_finite_vertices():
    mesh = box()
    vertices = mesh.vertices.copy()
    vertices[0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        rft.Body(trimesh.Trimesh(vertices, mesh.faces, process=False))


def test_only_degenerate_faces():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float)
    with pytest.raises(ValueError, match="only degenerate"):
        rft.Body(trimesh.Trimesh(vertices, [[0, 1, 2]], process=False))


def test_some_degenerate_faces_are_dropped():
    mesh = box()
    # add a sliver: three collinear points along an edge of the box
    a, b = mesh.vertices[mesh.faces[0, 0]], mesh.vertices[mesh.faces[0, 1]]
    vertices = np.vstack([mesh.vertices, 0.5 * (a + b)])
    faces = np.vstack([mesh.faces, [mesh.faces[0, 0], mesh.faces[0, 1], len(vertices) - 1]])
    with pytest.warns(UserWarning, match="dropping 1 degenerate"):
        body = rft.Body(trimesh.Trimesh(vertices, faces, process=False))
    assert body.n_faces == 12
    np.testing.assert_allclose(body.area, mesh.area)


def test_inconsistent_winding_is_repaired():
    mesh = box()
    faces = mesh.faces.copy()
    faces[3] = faces[3, ::-1]
    broken = trimesh.Trimesh(mesh.vertices, faces, process=False)
    with pytest.warns(UserWarning, match="inconsistent face winding: repaired"):
        body = rft.Body(broken)
    np.testing.assert_allclose(np.sort(body.normals, axis=0), np.sort(mesh.face_normals, axis=0),
                               atol=1e-12)
    with pytest.warns(UserWarning, match="used as given"):
        kept = rft.Body(broken, fix_normals=False)
    assert not np.allclose(kept.normals, rft.Body(mesh).normals)


def test_inside_out_mesh_is_repaired():
    mesh = trimesh.creation.icosphere(subdivisions=1)
    mesh.invert()
    with pytest.warns(UserWarning, match="inward normals"):
        body = rft.Body(mesh)
    # outward: normals point away from the centre
    assert np.all(np.einsum("ij,ij->i", body.normals, body.centroids) > 0)


def test_open_mesh_warns():
    mesh = box()
    mesh.update_faces(np.arange(len(mesh.faces)) != 0)
    with pytest.warns(UserWarning, match="not watertight"):
        body = rft.Body(mesh)
    assert body.n_faces == 11


def test_bad_origin():
    with pytest.raises(ValueError, match=r"origin must have shape \(3,\), got \(2,\)"):
        rft.Body(box(), origin=(0, 0))
    with pytest.raises(ValueError, match="origin must be finite"):
        rft.Body(box(), origin=(0, np.inf, 0))


def test_ray_intersector_is_cached():
    body = rft.Body(box())
    numpy_rays = body.ray_intersector("numpy")
    assert body.ray_intersector("numpy") is numpy_rays
    assert type(numpy_rays).__module__.endswith("ray_triangle")
    if trimesh.ray.has_embree:
        assert type(body.ray_intersector("auto")).__module__.endswith("ray_pyembree")
    with pytest.raises(ValueError, match="ray engine must be"):
        body.ray_intersector("optix")


def test_repr():
    assert "n_faces=12" in repr(rft.Body(box()))

"""Projection math against hand-computed values."""

import math

import numpy as np
import pytest

from foveate.geometry import (
    EyePose,
    PixelRect,
    TangentWindow,
    View,
    angle_between_deg,
    angles_to_tangent,
    box_centres_and_halves,
    boxes_in_frustum,
    boxes_inside_frustum,
    direction_to_tangent,
    frustum_planes,
    look_at,
    ndc_to_tangent,
    off_axis_projection,
    quat_from_axis_angle,
    quat_from_matrix,
    quat_from_yaw_pitch,
    quat_multiply,
    quat_to_matrix,
    tangent_to_angles,
    tangent_to_direction,
    tangent_to_ndc,
    transform_aabbs,
)


def test_symmetric_window_from_fov():
    w = TangentWindow.symmetric(90.0, 2.0)
    assert w.left == pytest.approx(-1.0) and w.right == pytest.approx(1.0)
    assert w.bottom == pytest.approx(-0.5) and w.top == pytest.approx(0.5)


def test_asymmetric_fov_round_trip():
    w = TangentWindow.from_fov_deg(50.0, 26.0, 32.0, 32.0)
    assert w.left == pytest.approx(-math.tan(math.radians(50)))
    assert w.right == pytest.approx(math.tan(math.radians(26)))
    assert w.fov_deg() == pytest.approx((50.0, 26.0, 32.0, 32.0))


@pytest.mark.parametrize("values", [(1, -1, -1, 1), (-1, 1, 1, -1), (float("nan"), 1, -1, 1)])
def test_invalid_windows_rejected(values):
    with pytest.raises(ValueError, match="TangentWindow"):
        TangentWindow(*values)


def test_fov_out_of_range_rejected():
    with pytest.raises(ValueError, match="within ±89"):
        TangentWindow.from_fov_deg(95, 45, 45, 45)


def test_pixel_tangent_mapping_hand_values():
    w = TangentWindow(-1.0, 1.0, -0.5, 0.5)
    size = (200, 100)
    tx, ty = w.pixel_to_tangent(np.array([0, 100, 200]), np.array([0, 50, 100]), size)
    assert tx == pytest.approx([-1.0, 0.0, 1.0])
    assert ty == pytest.approx([0.5, 0.0, -0.5])  # image y grows downwards
    px, py = w.tangent_to_pixel(tx, ty, size)
    assert px == pytest.approx([0, 100, 200]) and py == pytest.approx([0, 50, 100])


def test_sub_window_of_pixel_rect():
    w = TangentWindow(-1.0, 1.0, -1.0, 1.0)
    sub = w.sub_window(PixelRect(50, 0, 50, 25), (100, 100))
    assert (sub.left, sub.right, sub.bottom, sub.top) == pytest.approx((0.0, 1.0, 0.5, 1.0))
    with pytest.raises(ValueError, match="empty"):
        w.sub_window(PixelRect(0, 0, 0, 10), (100, 100))


def test_ndc_round_trip_and_corners():
    w = TangentWindow(-0.5, 1.5, -1.0, 0.0)
    nx, ny = tangent_to_ndc(w, np.array([-0.5, 1.5]), np.array([-1.0, 0.0]))
    assert nx == pytest.approx([-1, 1]) and ny == pytest.approx([-1, 1])
    tx, ty = ndc_to_tangent(w, 0.0, 0.0)
    assert (tx, ty) == pytest.approx((0.5, -0.5))


def test_off_axis_projection_maps_window_edges_to_ndc():
    w = TangentWindow(-0.2, 0.6, -0.3, 0.1)
    proj = off_axis_projection(w, 0.5, 100.0)
    for depth in (0.5, 3.0, 80.0):
        for tx, ty, ex, ey in ((-0.2, -0.3, -1, -1), (0.6, 0.1, 1, 1), (0.2, -0.1, 0, 0)):
            clip = proj @ np.array([tx * depth, ty * depth, -depth, 1.0])
            assert clip[:2] / clip[3] == pytest.approx([ex, ey])
    near = proj @ np.array([0, 0, -0.5, 1.0])
    far = proj @ np.array([0, 0, -100.0, 1.0])
    assert near[2] / near[3] == pytest.approx(-1.0) and far[2] / far[3] == pytest.approx(1.0)


def test_sub_window_projection_is_crop_of_full():
    """A pixel seen through a sub-window lands at the same place as in the full window."""
    full = TangentWindow(-1.0, 1.0, -0.75, 0.75)
    size = (160, 120)
    rect = PixelRect(40, 30, 40, 60)
    sub = full.sub_window(rect, size)
    point = np.array([0.3 * 5.0, 0.2 * 5.0, -5.0, 1.0])
    px_full, py_full = full.tangent_to_pixel(0.3, 0.2, size)
    clip = off_axis_projection(sub, 0.1, 50.0) @ point
    nx, ny = clip[:2] / clip[3]
    px_sub = rect.x + (nx + 1) / 2 * rect.width
    py_sub = rect.y + (1 - ny) / 2 * rect.height
    assert (px_sub, py_sub) == pytest.approx((float(px_full), float(py_full)))


def test_direction_and_angle_conversions():
    tx, ty = direction_to_tangent(np.array([[1.0, 0.0, -1.0], [0.0, 1.0, 1.0]]))
    assert tx[0] == pytest.approx(1.0) and ty[0] == pytest.approx(0.0)
    assert np.isnan(tx[1]) and np.isnan(ty[1])
    d = tangent_to_direction(1.0, 0.0)
    assert d == pytest.approx([math.sqrt(0.5), 0.0, -math.sqrt(0.5)])
    tx, ty = angles_to_tangent(30.0, 20.0)
    assert float(tx) == pytest.approx(math.tan(math.radians(30)))
    assert float(ty) == pytest.approx(math.tan(math.radians(20)) / math.cos(math.radians(30)))
    az, el = tangent_to_angles(tx, ty)
    assert (float(az), float(el)) == pytest.approx((30.0, 20.0))
    # The elevation is the true angle above the horizontal plane of the eye.
    direction = tangent_to_direction(tx, ty)
    assert math.degrees(math.asin(direction[1])) == pytest.approx(20.0)
    assert float(angle_between_deg([1, 0, 0], [0, 1, 0])) == pytest.approx(90.0)
    assert float(angle_between_deg([1, 0, 0], [1, 1e-9, 0])) == pytest.approx(5.7e-8, rel=0.01)


def test_quaternions_rotate_as_right_hand_rule():
    q = quat_from_axis_angle([0, 1, 0], math.pi / 2)
    assert quat_to_matrix(q) @ np.array([1.0, 0, 0]) == pytest.approx([0, 0, -1])
    composed = quat_multiply(q, q)
    assert quat_to_matrix(composed) @ np.array([1.0, 0, 0]) == pytest.approx([-1, 0, 0])
    m = quat_to_matrix(quat_from_yaw_pitch(37.0, -12.0, 5.0))
    assert quat_to_matrix(quat_from_matrix(m)) == pytest.approx(m)


def test_yaw_right_turns_view_to_plus_x():
    pose = EyePose(orientation=quat_from_yaw_pitch(90.0, 0.0))
    assert pose.world_direction([0, 0, -1]) == pytest.approx([1, 0, 0])
    pose = EyePose(orientation=quat_from_yaw_pitch(0.0, 30.0))
    forward = pose.world_direction([0, 0, -1])
    assert forward == pytest.approx([0, 0.5, -math.sqrt(3) / 2])


def test_view_matrix_inverts_pose():
    pose = EyePose([1.0, 2.0, 3.0], quat_from_yaw_pitch(40.0, 10.0, 3.0))
    assert pose.view_matrix() @ pose.world_matrix() == pytest.approx(np.eye(4))
    point = np.array([4.0, -1.0, 7.0])
    assert pose.to_eye(point) == pytest.approx((pose.view_matrix() @ np.append(point, 1))[:3])


def test_look_at_points_minus_z_at_target():
    pose = look_at([0, 5, 10], [0, 0, 0])
    forward = pose.world_direction([0, 0, -1])
    assert forward == pytest.approx(np.array([0, -5, -10]) / math.hypot(5, 10))
    assert pose.world_direction([1, 0, 0])[1] == pytest.approx(0.0)
    with pytest.raises(ValueError, match="parallel"):
        look_at([0, 5, 0], [0, 0, 0])


def test_frustum_planes_and_aabb_culling():
    view = View(EyePose(), TangentWindow(-1, 1, -1, 1), near=1.0, far=100.0)
    planes = frustum_planes(view.view_projection())
    # Signed distance of the origin-ahead point to the left plane x = -(-z): x + (-z)... at 45°
    p = np.array([0.0, 0.0, -10.0, 1.0])
    assert planes @ p == pytest.approx([10 / math.sqrt(2)] * 4 + [9.0, 90.0])
    mins = np.array([[-1, -1, -11], [20, -1, -11], [-1, -1, 5], [9.5, -1, -11], [-1, -1, -120]])
    boxes = box_centres_and_halves(mins, mins + 2.0)
    assert boxes_in_frustum(planes, *boxes).tolist() == [True, False, False, True, False]


def test_transform_aabbs_rotated_box():
    m = np.eye(4)[None].repeat(2, axis=0)
    m[1, :3, :3] = quat_to_matrix(quat_from_axis_angle([0, 1, 0], math.pi / 4))
    m[1, :3, 3] = [10, 0, 0]
    lo, hi = transform_aabbs(np.array([-1.0, -1, -1]), np.array([1.0, 1, 1]), m)
    assert lo[0] == pytest.approx([-1, -1, -1])
    assert hi[1] == pytest.approx([10 + math.sqrt(2), 1, math.sqrt(2)])


def test_pixel_rect_ops():
    a, b = PixelRect(0, 0, 10, 10), PixelRect(5, 5, 10, 10)
    assert a.intersect(b) == PixelRect(5, 5, 5, 5)
    assert a.intersect(PixelRect(20, 20, 1, 1)).area == 0
    assert a.contains(PixelRect(2, 2, 3, 3)) and not a.contains(b)
    with pytest.raises(ValueError):
        PixelRect(0, 0, -1, 2)


def test_boxes_wholly_inside_a_frustum():
    view = View(EyePose(), TangentWindow(-1, 1, -1, 1), near=1.0, far=100.0)
    planes = frustum_planes(view.view_projection())
    mins = np.array([[-1, -1, -11], [8.5, -1, -11], [20, -1, -11]])
    boxes = box_centres_and_halves(mins, mins + 2.0)
    assert boxes_inside_frustum(planes, *boxes).tolist() == [True, False, False]
    # A box straddling a side plane is in the frustum but not inside it.
    assert boxes_in_frustum(planes, *boxes).tolist() == [True, True, False]


def test_eye_pose_is_immutable_so_its_matrices_are_computed_once():
    position = np.array([1.0, 2.0, 3.0])
    pose = EyePose(position, quat_from_yaw_pitch(40.0, 10.0, 3.0))
    position[0] = 99.0  # the caller's array is copied, not kept
    assert pose.position.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="read-only"):
        pose.position[0] = 5.0
    with pytest.raises(ValueError, match="read-only"):
        pose.rotation[0, 0] = 5.0
    assert pose.rotation is pose.rotation
    assert np.allclose(pose.rotation, quat_to_matrix(pose.orientation))
    view = View(pose, TangentWindow(-1, 1, -1, 1))
    assert view.view_projection() is view.view_projection()
    assert np.allclose(view.view_projection(), view.projection() @ pose.view_matrix())

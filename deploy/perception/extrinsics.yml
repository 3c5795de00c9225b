# pose_base_camera: the OpenCV camera frame (x right, y down, z forward) in the robot base
# frame [m, xyzw]. The camera stands 0.9 m above the table at x = 0.95 m, opposite the robot,
# and looks at (0.48, 0.03, 0) on the table, 28° off the vertical: the 5 cm markers of the
# bundled example are ~1 m away (sub-millimetre accuracy, docs/perception.md). It sees the table
# from x ≈ -0.1 m to 0.86 m and y ≈ ±0.6 m.
# Computed by shared.perception.frames.look_at((0.95, 0.03, 0.9), (0.48, 0.03, 0.0)).
pose: [0.95, 0.03, 0.9, 0.686733, 0.686733, -0.168516, -0.168516]

%YAML 1.2
---
# The simulated camera of `make up` (services.perception --source synthetic): 1280x720 px,
# f = 900 px, principal point at the centre, no distortion. Replace it with `pbd calibrate`'s
# output for a real camera.
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 900., 0., 639.5, 0., 900., 359.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]

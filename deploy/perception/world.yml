# The simulated world of `make up` (python -m services.perception --source synthetic): where
# each object of the marker map stands at start, in the robot base frame [m, xyzw] (here the
# demonstrated scene of shared/examples/pick_place.json, and a box out of the way), and how the
# simulated camera's images are degraded. `pbd scene move` moves these objects while the
# simulation runs: `pbd scene move box --xyz 0.46 0.04 0.15` puts the box in the task's way.
references:
  cup: [0.5, -0.15, 0.045, 0.0, 0.0, 0.25881904510252074, 0.9659258262890683]
  tray: [0.42, 0.22, 0.015, 0.0, 0.0, 0.0, 1.0]
  box: [0.3, -0.35, 0.04, 0.0, 0.0, 0.0, 1.0]
noise: 1.0      # image noise σ [grey levels, 0-255]
blur_px: 0.5    # Gaussian blur σ [px] (defocus)
seed: 0         # of the noise generator: runs are repeatable

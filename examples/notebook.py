# %% [markdown]
# # The cell from a notebook
#
# Paste the cells into Jupyter (or run this file: `.venv/bin/python examples/notebook.py`).
# A notebook keeps the connection open across cells, so it is opened without `with` and closed
# in the last cell. Units: metres, seconds, degrees where a name says `_deg`; poses
# `[x, y, z, qx, qy, qz, qw]` in the robot base frame.

# %%
import os

from shared.client import connect

cell = connect(os.environ.get("PBD_CONNECT"), timeout_s=10.0)
print(cell.alive())

# %%
moved = cell.scene.move("cup", [0.52, -0.12, 0.045], rpy_deg=[0, 0, 45])
traj = cell.engine.wait_converged(timeout_s=20.0, scene_seq=moved.scene.seq)
traj.positions[::50].round(3)  # every 50th tool position [m]

# %%
status = cell.engine.status()
print(status.state, status.scene_seq, dict(status.errors))

# %%
cell.close()

# What `make up` runs (python -m services.launcher), in start order, and what each process sends
# and receives. The hub starts first; each service is up once its liveliness token is.
#
#   {endpoint}    the hub's endpoint (launcher --endpoint, default tcp/127.0.0.1:7447)
#   {recordings}  the recordings directory (launcher --recordings, default recordings)
#   {run_id}      this run's id, new per make up: record to {recordings}/{run_id}/<service>.rrd
#   {viewer}      a live Rerun viewer's host:port (make up VIEWER=...), empty when there is none
# `make up MODE=simulate` (launcher --engine-mode) overrides the engine's --mode below.
# Once the stack is up the launcher keeps a warm spare of each service (imported, waiting; its
# `preload` calls made) and restarts a service that dies from it (docs/reliability.md).
#
# Keys are relative to the topic prefix (pbd/...), schemas are the SCHEMA tags of
# shared/contract. tests/unit/services/test_launcher_manifest.py checks that every subscription and
# query has someone publishing or answering it, that the schemas agree with
# shared/contract/catalog.py, and that every module and pbd command exists.

hub:
  name: hub
  module: services.hub
  args: [--listen, "{endpoint}"]

services:
  - name: demostore
    module: services.demostore
    args: [--db, "{recordings}/demos.sqlite", --connect, "{endpoint}"]
    queryables:
      demostore/put: {request: pbd.demonstration/1, reply: pbd.demo_ref/1}
      demostore/get: {request: pbd.demo_ref/1, reply: pbd.demonstration/1}
      demostore/list: {request: null, reply: pbd.demo_catalog/1}
      demostore/delete: {request: pbd.demo_ref/1, reply: pbd.demo_deleted/1}

  - name: engine
    module: services.engine
    args: [--connect, "{endpoint}", --mode, solve,
           --run-id, "{run_id}", --recordings, "{recordings}", "--viewer={viewer}"]
    subscribes:
      scene/update: pbd.scene_update/1
      robot/state: pbd.robot_state/1  # the resting arm's tool pose: the start of a scene without one
    publishes:
      engine/trajectory: pbd.adapted_trajectory/1
      engine/status: pbd.engine_status/1
    queryables:
      engine/control/load: {request: pbd.demo_ref/1, reply: pbd.demo_ref/1}
      engine/scene: {request: null, reply: pbd.scene_update/1}
      engine/trajectory: {request: null, reply: pbd.adapted_trajectory/1}
      engine/status: {request: null, reply: pbd.engine_status/1}
    queries: [demostore/get]
    # The launcher's warm spare of the engine loads the compiled kernels before it is needed.
    preload: ["shared.engine.fast:available"]

  # The camera: with --source synthetic it renders the simulated world (deploy/perception/
  # world.yml) whose objects `pbd scene move` moves, so `make up` needs no camera. For a real
  # one: --source camera:0 with its calibration, extrinsics and marker map (docs/perception.md).
  - name: perception
    module: services.perception
    args:
      - --connect
      - "{endpoint}"
      - --source
      - synthetic
      - --camera
      - deploy/perception/camera.yml
      - --extrinsics
      - deploy/perception/extrinsics.yml
      - --markers
      - deploy/perception/markers.yml
      - --world
      - deploy/perception/world.yml
      - --run-id
      - "{run_id}"
      - --recordings
      - "{recordings}"
      - "--viewer={viewer}"
    subscribes:
      engine/status: pbd.engine_status/1
      engine/trajectory: pbd.adapted_trajectory/1  # projected into the recorded image only
    publishes:
      perception/references: pbd.reference_poses/1
      scene/update: pbd.scene_update/1
    queryables:
      sim/world: {request: null, reply: pbd.scene_update/1}
      sim/world/set: {request: pbd.scene_update/1, reply: pbd.scene_update/1}

  # The arm: the kinematic simulator (--backend sim), resting at 0.45 m in front, 0.35 m up.
  # It executes a trajectory on `pbd robot execute` (add --follow to execute every converged
  # one), records teaching (`pbd teach`) and is moved by `pbd guide` (docs/messages.md).
  - name: robot
    module: services.robot
    args: [--connect, "{endpoint}", --backend, sim,
           --run-id, "{run_id}", --recordings, "{recordings}", "--viewer={viewer}"]
    subscribes:
      engine/trajectory: pbd.adapted_trajectory/1
      robot/command: pbd.robot_command/1
    publishes:
      robot/state: pbd.robot_state/1
      robot/status: pbd.robot_status/1
    queryables:
      robot/status: {request: null, reply: pbd.robot_status/1}
      robot/teach/start: {request: pbd.teach_start/1, reply: pbd.robot_status/1}
      robot/teach/stop: {request: null, reply: pbd.demonstration/1}
      robot/guide: {request: pbd.demonstration/1, reply: pbd.robot_status/1}
    queries: [engine/trajectory]

# Clients that are not started but publish and query while the services run.
tools:
  - name: pbd
    commands: [scene, demo, engine, watch, status, robot, teach, guide]
    publishes:
      scene/update: pbd.scene_update/1
      robot/command: pbd.robot_command/1
    subscribes:
      engine/trajectory: pbd.adapted_trajectory/1
      engine/status: pbd.engine_status/1
      robot/state: pbd.robot_state/1
    queries:
      - engine/control/load
      - engine/scene
      - engine/trajectory
      - engine/status
      - demostore/put
      - demostore/get
      - demostore/list
      - sim/world
      - sim/world/set
      - robot/status
      - robot/teach/start
      - robot/teach/stop
      - robot/guide

# pbd commands run once every service is up, in order (PBD_CONNECT is the hub's endpoint).
setup:
  - [demo, import, shared/examples/pick_place.json, --if-changed]
  - [engine, load, pick_place]

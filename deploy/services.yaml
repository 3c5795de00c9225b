# What `make up` runs (python -m services.launcher), in start order, and what each process sends
# and receives. The hub starts first; each service is up once its liveliness token is.
#
#   {endpoint}    the hub's endpoint (launcher --endpoint, default tcp/127.0.0.1:7447)
#   {recordings}  the recordings directory (launcher --recordings, default recordings)
#
# Keys are relative to the topic prefix (pbd/...), schemas are the SCHEMA tags of
# shared/contract. tests/services/test_launcher_manifest.py checks that every subscription and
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
    args: [--connect, "{endpoint}", --mode, solve]
    subscribes:
      scene/update: pbd.scene_update/1
    publishes:
      engine/trajectory: pbd.adapted_trajectory/1
      engine/status: pbd.engine_status/1
    queryables:
      engine/control/load: {request: pbd.demo_ref/1, reply: pbd.demo_ref/1}
      engine/scene: {request: null, reply: pbd.scene_update/1}
      engine/trajectory: {request: null, reply: pbd.adapted_trajectory/1}
      engine/status: {request: null, reply: pbd.engine_status/1}
    queries: [demostore/get]

  # A robot driver, once it exists, is one more entry:
  # - name: robot
  #   module: services.robot
  #   args: [--connect, "{endpoint}"]
  #   subscribes: {engine/trajectory: pbd.adapted_trajectory/1, robot/command: pbd.robot_command/1}
  #   publishes: {robot/state: pbd.robot_state/1}

# Clients that are not started but publish and query while the services run.
tools:
  - name: pbd
    commands: [scene, demo, engine, watch, status]
    publishes:
      scene/update: pbd.scene_update/1
    subscribes:
      engine/trajectory: pbd.adapted_trajectory/1
      engine/status: pbd.engine_status/1
    queries:
      - engine/control/load
      - engine/scene
      - engine/trajectory
      - engine/status
      - demostore/put
      - demostore/get
      - demostore/list

# pbd commands run once every service is up, in order (PBD_CONNECT is the hub's endpoint).
setup:
  - [demo, import, shared/examples/pick_place.json, --if-changed]
  - [engine, load, pick_place]

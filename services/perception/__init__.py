"""The perception service: reference poses from ArUco markers, published over Zenoh.

Frames from a camera, a video, an image folder or the simulated world (``--source synthetic``,
with its ``sim/world`` queryables) go through :class:`shared.perception.PerceptionPipeline`; the
service publishes ``ReferencePoses`` every frame and a ``SceneUpdate`` for the engine when the
scene changed. See docs/perception.md, "The service".
"""

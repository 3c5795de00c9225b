"""The engine service: adapts a stored demonstration to the scene, online, over Zenoh."""

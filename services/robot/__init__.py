"""The robot service: a RobotDriver behind Zenoh (state stream, execution, teaching, sim hand)."""

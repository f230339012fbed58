"""The one error type of the fallback, apart from the modules that need rclpy: `ros2 run`
and `ros2 launch` load only this (a node started through `ros2 run` does not pay for
rclpy and NumPy twice)."""


class CliError(Exception):
    """Printed to stderr; the command exits 1 (as ros2cli does with a returned string)."""

"""A faithful subset of ros2cli for machines that only have the Jazzy wheels."""

"""The simulator's rclpy node: ``SimNode`` (``pcpg-sim``)."""

__all__: list[str] = []

"""The message layer's one exception type."""

from __future__ import annotations

__all__ = ["MsgsError"]


class MsgsError(ValueError):
    """A message, value or bag was refused; the text shows the bad value.

    Errors of the libraries below (rosbags, mcap, rclpy serialization) are re-raised as
    this type at the boundary of this package.
    """

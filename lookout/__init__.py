"""LookOut: scripted, tracker-driven control of a handheld camera gimbal."""

__version__ = "0.1.0"

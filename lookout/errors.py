"""The one error hierarchy of LookOut: every error the package raises derives from LookOutError."""

from __future__ import annotations


class LookOutError(Exception):
    """Root of every error LookOut raises on purpose."""


class ConfigError(LookOutError):
    """A settings file, variable or flag is invalid."""


class DataError(LookOutError):
    """Footage, annotations or another input file is missing or malformed."""


class ScriptError(LookOutError):
    """A script file is invalid; `issues` lists every problem as (json_path, message)."""

    def __init__(self, issues: list[tuple[str, str]], source: str = "<script>") -> None:
        self.issues = issues
        self.source = source
        lines = [f"{source}: {path}: {message}" for path, message in issues]
        super().__init__("\n".join(lines) if lines else f"{source}: invalid script")


class HardwareError(LookOutError):
    """A piece of hardware (gimbal, camera, microphone, speaker, zoom) failed."""


class GimbalError(HardwareError):
    """The gimbal link failed or the board refused a command."""


class GimbalConnectionError(GimbalError):
    """The gimbal's serial port could not be opened or went away."""


class GimbalTimeoutError(GimbalError):
    """The gimbal did not answer in time."""


class GimbalProtocolError(GimbalError):
    """The gimbal sent something the protocol does not allow, or answered with ERROR."""


class CameraError(HardwareError):
    """The guide camera could not be opened or stopped delivering frames."""


class AudioError(HardwareError):
    """A microphone, speaker or recogniser failed."""


class VisionError(LookOutError):
    """Detection or embedding failed."""


class ModelError(VisionError):
    """A model file is missing, corrupt or does not match its manifest."""


class ModelBuildError(ModelError):
    """Building a model from its registry package failed."""


class InferenceStalledError(VisionError):
    """Inference took longer than its deadline."""


class BenchError(LookOutError):
    """A benchmark could not run as asked."""


class PeerUnavailableError(BenchError):
    """A peer tracker's package is not installed or lacks what the adapter needs."""


class ChannelClosedError(LookOutError):
    """A value was put into a runtime channel that has been closed."""

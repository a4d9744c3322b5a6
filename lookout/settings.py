"""Settings: a pydantic model read from flags, then LOOKOUT_* variables, then a TOML file."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Literal

from pydantic import (
    BaseModel,
    Field,
    SecretStr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_settings import (
    BaseSettings,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
    TomlConfigSettingsSource,
)

from lookout.errors import ConfigError
from lookout.gimbal.failsafe import board_timeout_problem

REPO_ROOT = Path(__file__).resolve().parents[1]
"""The checkout this package runs from (meaningful for a development install)."""


def default_config_file() -> Path:
    """The TOML file read when no other is named: $LOOKOUT_CONFIG, else ./lookout.toml if present."""
    env = os.environ.get("LOOKOUT_CONFIG")
    if env:
        return Path(env)
    local = Path("lookout.toml")
    if local.exists():
        return local
    return Path.home() / ".config" / "lookout" / "lookout.toml"


class GimbalSettings(BaseModel):
    """How to reach and drive the gimbal."""

    protocol: Literal["simplebgc", "dji", "mavlink"] = Field(
        "simplebgc",
        description="simplebgc (serial port), dji (DJI R SDK over CAN: slcan:/dev/ttyACM0, socketcan:can0)"
        " or mavlink (MAVLink gimbal protocol v2: udp:0.0.0.0:14550, udpout:HOST:PORT, a serial port)",
    )
    port: str | None = Field(
        None,
        description="Where the gimbal is: a serial port (/dev/ttyUSB0); for dji slcan:PATH or socketcan:IF;"
        " for mavlink udp:HOST:PORT (listen), udpout:HOST:PORT or a serial port",
    )
    baud: int = Field(115200, gt=0)
    control_hz: float = Field(80.0, gt=0, le=200)
    max_speed_dps: float = Field(180.0, gt=0)
    max_accel_dps2: float = Field(720.0, gt=0)
    watchdog_ms: float = Field(100.0, gt=0)
    board_timeout_ms: int = Field(
        250,
        description="Board-side CONTROL timeout, the last fail-safe: 50-250 ms, at least 3 control periods;"
        " 0 (off) is refused",
    )
    telemetry_hz: float = Field(50.0, gt=0, le=500)
    control_loop: Literal["process", "thread", "asyncio"] = "process"
    accept_v1: bool = Field(
        False, description="accept SimpleBGC v1 frames (old firmware); off: line noise can fake a v1 checksum"
    )
    roll_limits_deg: tuple[float, float] | None = (-40.0, 40.0)
    pitch_limits_deg: tuple[float, float] | None = (-85.0, 55.0)
    yaw_limits_deg: tuple[float, float] | None = (-160.0, 160.0)
    axis_signs: tuple[float, float, float] = Field((1.0, 1.0, 1.0), description="roll, pitch, yaw: +1 or -1")

    @field_validator("axis_signs")
    @classmethod
    def _unit_signs(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        if any(v not in (1.0, -1.0) for v in value):
            raise ValueError(f"each axis sign must be 1 or -1, got {value}")
        return value

    @field_validator("roll_limits_deg", "pitch_limits_deg", "yaw_limits_deg")
    @classmethod
    def _ordered_limits(cls, value: tuple[float, float] | None) -> tuple[float, float] | None:
        if value is not None and not value[0] < value[1]:
            raise ValueError(f"joint limits must be (low, high) with low < high, got {value}")
        return value

    @field_validator("board_timeout_ms")
    @classmethod
    def _board_timeout_on(cls, value: int, info: ValidationInfo) -> int:
        problem = board_timeout_problem(value, info.data.get("control_hz", 80.0))
        if problem is not None:
            raise ValueError(problem)
        return value


Precision = Literal["fp32", "int8", "mixed"]
PRECISIONS: tuple[Precision, ...] = ("fp32", "int8", "mixed")
"""vision.precision's choices (lookout.vision.factory.detector_models)."""


class VisionSettings(BaseModel):
    """Detector and embedder settings."""

    threads: int = Field(2, ge=1, description="onnxruntime intra-op threads of the detector")
    embedder_threads: int | None = Field(
        None, ge=1, description="onnxruntime intra-op threads of the CNN embedder (None: as `threads`)"
    )
    precision: Precision = Field(
        "fp32",
        description="detector model: fp32, int8 (static quantization, built by `lookout models build`), or"
        " mixed (the int8 full-frame pass, fp32 ROI passes)",
    )
    spinning: bool = Field(False, description="let onnxruntime threads spin while waiting for work")
    overlap: bool = Field(
        True, description="detect the next frame while the current one is embedded and associated"
    )
    detector_input: int = Field(416, ge=32, multiple_of=32, description="full-frame pass input (long side)")
    roi_input: int = Field(224, ge=32, multiple_of=32, description="region-of-interest pass input side")
    roi_scale: float = Field(1.5, gt=1, description="ROI side in box heights around a predicted actor")
    score_threshold: float = Field(0.25, ge=0, le=1, description="full-frame pass score threshold")
    roi_score_threshold: float = Field(0.1, ge=0, le=1, description="ROI pass score threshold")
    nms_iou: float = Field(0.45, gt=0, le=1)
    detector_budget: int = Field(
        170_000,
        ge=0,
        description="network-input pixels per frame the detector passes may average (never less than a"
        " full-frame pass plus one ROI pass); when short, lost actors' wide regions give way to the"
        " full-frame pass, and it to the other ROI passes (sized for 25 fps with 3 actors on 2 x86"
        " cores); 0: no limit",
    )
    embedder: Literal["histogram", "cnn", "fused"] = Field(
        "fused", description="appearance embedder (fused: histogram and CNN, chosen by `lookout bench embed`)"
    )
    embedder_input: tuple[int, int] = Field((128, 64), description="CNN embedder crop size (height, width)")


class AudioSettings(BaseModel):
    """Microphone, recogniser and speech feedback."""

    voice: str = Field("en-us", description="espeak-ng voice of the speech feedback")
    words_per_minute: int = Field(160, ge=80, le=450)
    input_device: str | None = Field(None, description="sounddevice input: index or name; None: default")
    output_device: str | None = Field(None, description="sounddevice output: index or name; None: default")
    porcupine_access_key: SecretStr | None = Field(None, description="Picovoice AccessKey; enables Porcupine")
    porcupine_keywords: list[Path] = Field(default_factory=list, description="Porcupine .ppn keyword files")


class CameraSettings(BaseModel):
    """The guide camera."""

    source: str = Field("0", description="device index, device path, stream URL, video file or image folder")
    fps: float | None = Field(None, gt=0, description="requested rate; replays default to 30 or the file's")
    width: int | None = Field(None, gt=0)
    height: int | None = Field(None, gt=0)
    hfov_deg: float = Field(
        90.0, gt=0, lt=180, description="horizontal field of view (the paper's guide camera: 90 deg)"
    )
    focal_px: float | None = Field(
        None, gt=0, description="focal length in pixels (`lookout camera calibrate`); overrides hfov_deg"
    )
    focal_width: int | None = Field(None, gt=0, description="frame width at which focal_px was measured")
    # The vertical field of view follows from the frames the camera delivers (square pixels).

    @model_validator(mode="after")
    def _focal_with_width(self) -> CameraSettings:
        if (self.focal_px is None) != (self.focal_width is None):
            raise ValueError("camera.focal_px and camera.focal_width go together (lookout camera calibrate)")
        return self


class ControlSettings(BaseModel):
    """The controller."""

    controller: Literal["full", "standard", "binary-weights"] = Field(
        "full", description="full, or an ablation: standard (raw points to PID) or binary-weights"
    )
    framing_filter: Literal["speed", "target"] = Field(
        "speed",
        description="framing smoothing: speed (low-pass on the framing speed, inside the camera's loop) or "
        "target (the target filtered outside the loop, with reacquire_speed; docs/benchmarks.md, issue 14)",
    )


def _data_home() -> Path:
    return Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share") / "lookout"


class TakeSettings(BaseModel):
    """Where `lookout run` keeps each take's log and what it records."""

    folder: Path = Field(default_factory=lambda: _data_home() / "takes", description="takes go under here")
    guide_video: bool = Field(True, description="record the guide camera (guide.mjpeg) for --retrack")
    guide_quality: int = Field(85, ge=10, le=100, description="JPEG quality of the recorded guide video")


class Settings(BaseSettings):
    """Every setting of LookOut; precedence: flags > LOOKOUT_* environment > TOML file > defaults."""

    model_config = SettingsConfigDict(
        env_prefix="LOOKOUT_", env_nested_delimiter="__", extra="forbid", validate_default=True
    )

    data: Path = Field(REPO_ROOT.parent / "shared" / "data", description="Shared footage root")
    cache: Path = Field(Path.home() / ".cache" / "lookout", description="Downloads and caches")
    models: Path = Field(REPO_ROOT / "models", description="Built model files and manifest")
    log_level: str = "INFO"
    gimbal: GimbalSettings = GimbalSettings()
    vision: VisionSettings = VisionSettings()
    audio: AudioSettings = AudioSettings()
    camera: CameraSettings = CameraSettings()
    take: TakeSettings = TakeSettings()
    control: ControlSettings = ControlSettings()

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        """Flags (init kwargs) win over the environment, which wins over the TOML file."""
        toml_file = _CONFIG_FILE_OVERRIDE or default_config_file()
        return (init_settings, env_settings, TomlConfigSettingsSource(settings_cls, toml_file))


_CONFIG_FILE_OVERRIDE: Path | None = None


def load_settings(config_file: Path | None = None, **overrides: Any) -> Settings:
    """Settings from `config_file` (or the default one), the environment and `overrides`."""
    global _CONFIG_FILE_OVERRIDE
    if config_file is not None and not config_file.exists():
        raise ConfigError(f"{config_file}: no such settings file")
    _CONFIG_FILE_OVERRIDE = config_file
    try:
        return Settings(**overrides)
    except ValidationError as exc:
        where = str(config_file or default_config_file())
        details = "; ".join(f"{'.'.join(str(p) for p in err['loc'])}: {err['msg']}" for err in exc.errors())
        raise ConfigError(f"invalid settings ({where} or LOOKOUT_* variables): {details}") from exc
    except Exception as exc:  # a TOML syntax error surfaces as a decoder error
        raise ConfigError(f"{config_file or default_config_file()}: {exc}") from exc
    finally:
        _CONFIG_FILE_OVERRIDE = None

"""Figures like the paper's: commanded yaw/pitch speed traces per controller, leniency curves per radius."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt

from lookout.control.leniency import leniency_gain, params_from_radius

LENIENCY_RADII = (0.02, 0.05, 0.1, 0.2, 0.3)

SpeedTrace = tuple[Sequence[float], Sequence[float], Sequence[float]]
"""(t, yaw_dps, pitch_dps) of one run."""

LeniencyCurve = Callable[[float, npt.NDArray[np.float64]], npt.NDArray[np.float64]]
"""h(d) / eta for leniency radius r, at discrepancies d (screen fractions)."""


def plot_speed_traces(traces: Mapping[str, SpeedTrace], path: Path, title: str = "") -> Path:
    """Yaw (top) and pitch (bottom) commanded camera-frame speeds of each run, overlaid."""
    fig, (ax_yaw, ax_pitch) = plt.subplots(2, 1, sharex=True, figsize=(9, 5.5))
    for label, (t, yaw, pitch) in traces.items():
        ax_yaw.plot(t, yaw, label=label, linewidth=1.0)
        ax_pitch.plot(t, pitch, label=label, linewidth=1.0)
    ax_yaw.set_ylabel("yaw speed (deg/s)")
    ax_pitch.set_ylabel("pitch speed (deg/s)")
    ax_pitch.set_xlabel("time (s)")
    for ax in (ax_yaw, ax_pitch):
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    if title:
        ax_yaw.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def paper_leniency_curve(r: float, d: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The controller's h / eta for radius r: clamp(0, 1, exp(q (d - a)) + v) with (a, v, q) from r."""
    params = params_from_radius(r)
    return np.array([leniency_gain(float(x), params) for x in d])


def plot_leniency_curves(
    path: Path,
    radii: Sequence[float] = LENIENCY_RADII,
    curve: LeniencyCurve = paper_leniency_curve,
    d_max: float = 0.4,
) -> Path:
    """h / eta against the tracked-to-augmented discrepancy d, one curve per leniency radius."""
    d = np.linspace(0.0, d_max, 400)
    fig, ax = plt.subplots(figsize=(7, 4))
    for r in radii:
        ax.plot(d, curve(r, d), label=f"r = {r:g}")
    ax.set_xlabel("discrepancy d (fraction of the frame)")
    ax.set_ylabel("h / eta")
    ax.set_ylim(-0.02, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_framing(
    traces: Mapping[str, tuple[Sequence[float], Sequence[float | None]]], path: Path, title: str = ""
) -> Path:
    """The controller's framing error (|augmented - required|, screen fractions) of each run over time."""
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for label, (t, error) in traces.items():
        ax.plot(t, [np.nan if e is None else e for e in error], label=label, linewidth=1.0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("framing error (frame fraction)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_command_comparison(
    t: Sequence[float],
    recorded: Sequence[Sequence[float]],
    replayed: Sequence[Sequence[float]],
    path: Path,
    title: str = "",
) -> Path:
    """Recorded against replayed yaw (top) and pitch (middle) speeds, and their difference (bottom)."""
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 7))
    rec, rep = (
        np.asarray(recorded, dtype=float).reshape(-1, 3),
        np.asarray(replayed, dtype=float).reshape(-1, 3),
    )
    for axis, (ax, name) in enumerate(zip(axes[:2], ("yaw", "pitch"), strict=True)):
        ax.plot(t, rec[:, axis], label="recorded", linewidth=1.0)
        ax.plot(t, rep[:, axis], label="replayed", linewidth=1.0, linestyle="--")
        ax.set_ylabel(f"{name} speed (deg/s)")
    axes[2].plot(t, rep[:, 0] - rec[:, 0], label="yaw", linewidth=1.0)
    axes[2].plot(t, rep[:, 1] - rec[:, 1], label="pitch", linewidth=1.0)
    axes[2].set_ylabel("replayed - recorded (deg/s)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path

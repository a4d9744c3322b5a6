"""The soak's fault record and progress line, summary (by kind, task deaths, RSS, timing, verdict), tables."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

RSS_BUDGET_MB = 10.0
"""The issue's bound, in MB (10^6 bytes); RSS is reported in MiB, so it is compared as RSS_BUDGET_MIB."""
RSS_BUDGET_MIB = RSS_BUDGET_MB * 1e6 / 2**20
STALL_KINDS = frozenset({"camera_stall", "inference_stall"})
STATS = (
    "zero_ms",
    "first_zero_ms",
    "after_last_control_ms",
    "after_last_result_ms",
    "stopped_ms",
    "recovered_s",
)
WARM_UP_S = 60.0
Rss = tuple[float, float | None, float | None]


@dataclass(slots=True)
class FaultRecord:
    """One injected fault and what the board and the daemon did."""

    index: int
    kind: str
    at_s: float
    needs_zero: bool
    target_before_dps: float
    zero_ms: float | None = None  # injection to every target speed zero at the board, for good
    first_zero_ms: float | None = None  # injection to the first sample with every target speed zero
    after_last_result_ms: float | None = None  # stalls: zero after the last tracking result came
    after_last_control_ms: float | None = None  # link faults: zero after the injection or, if later, the
    # last CONTROL the board took during the fault
    stopped_ms: float | None = None  # injection to every actual speed below 1 deg/s
    peak_after_zero_dps: float = 0.0  # the largest target speed between zero and the fault's end
    recovered_s: float | None = None  # fault cleared to the loop running again (holds gone, data flowing)
    automatic_by: str = "already"  # how automatic mode came back before this fault: voice, command
    note: str = ""
    board_gap_ms: float = 0.0  # the longest the board monitor went without a sample before zero
    result_age_ms: float | None = None  # since the last tracking result, at injection
    window: tuple[float, float] = (0.0, 0.0)  # perf_counter span from injection to recovery


def fault_line(r: FaultRecord) -> str:
    """One line of progress: when the fault came, what it was, the board's zero and stop times, recovery."""

    def ms(v: float | None) -> str:
        return "never" if v is None else f"{v:.0f} ms"

    rec = "not recovered" if r.recovered_s is None else f"recovered in {r.recovered_s:.1f} s"
    return (
        f"{r.at_s:7.1f} s  fault {r.index:3d} {r.kind:<16} turning {r.target_before_dps:5.1f} deg/s  "
        f"zero {ms(r.zero_ms):>8}  stopped {ms(r.stopped_ms):>8}  {rec}  {r.note}"
    )


def _trend(t: np.ndarray, mb: np.ndarray) -> float | None:
    """Median RSS over the run's last 5 minutes (a quarter of a shorter run) less the median over its first
    minute: growth that sample-to-sample swings (buffers mapped and unmapped) do not inflate."""
    span = float(t[-1] - t[0])
    if span <= 0.0:
        return None
    first = mb[t < t[0] + min(60.0, span / 4)]
    last = mb[t >= t[-1] - min(300.0, span / 4)]
    return float(np.median(last) - np.median(first))


def _rss(samples: list[Rss], column: int) -> dict[str, float | None]:
    """RSS (MiB) after the warm-up minute, at the end, its growth (highest sample less the first), its
    trend (see _trend) and its fitted slope per 10 minutes."""
    points = [(s[0], s[column]) for s in samples if s[column] is not None]
    if not points:
        return {"after_warm_up_mb": None, "end_mb": None, "max_mb": None, "growth_mb": None, "trend_mb": None}
    after = [p for p in points if p[0] >= WARM_UP_S] or points  # a short run: from the first sample
    t = np.array([p[0] for p in after])
    mb = np.array([float(p[1]) for p in after])  # type: ignore[arg-type]
    slope = float(np.polyfit(t, mb, 1)[0] * 600.0) if len(after) >= 3 else None
    return {
        "after_warm_up_mb": float(mb[0]),
        "end_mb": float(mb[-1]),
        "max_mb": float(mb.max()),
        "growth_mb": float(mb.max() - mb[0]),
        "trend_mb": _trend(t, mb),
        "slope_mb_per_10min": slope,
        "from_s": float(t[0]),
    }


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"min": None, "median": None, "max": None}
    a = np.asarray(values, dtype=np.float64)
    return {"min": float(a.min()), "median": float(np.median(a)), "max": float(a.max())}


def _late(f: dict[str, Any], budget_s: float) -> bool:
    """A fault that takes control away whose board did not come to zero within the budget, counted from
    the injection itself, for every kind."""
    if not f["needs_zero"]:
        return False
    return f["zero_ms"] is None or f["zero_ms"] > budget_s * 1e3


def _by_kind(faults: list[dict[str, Any]], budget_s: float) -> dict[str, dict[str, Any]]:
    kinds: dict[str, dict[str, Any]] = {}
    for f in faults:
        k = kinds.setdefault(
            f["kind"], {"count": 0, "recovered": 0, "needs_zero": f["needs_zero"], "late": 0}
        )
        k["count"] += 1
        k["recovered"] += f["recovered_s"] is not None
        k["late"] += _late(f, budget_s)
        for name in STATS:
            if f.get(name) is not None:
                k.setdefault(name, []).append(f[name])
    for k in kinds.values():
        k["never_zero"] = k["count"] - len(k.get("zero_ms", []))
        for name in STATS:
            k[name] = _stats(k.get(name, []))
    return kinds


def summarise(
    *,
    config: dict[str, Any],
    faults: list[dict[str, Any]],
    tasks: list[dict[str, Any]],
    safe_stop: str | None,
    errors: list[str],
    rss: list[Rss],
    lags: Sequence[float],
    results: Sequence[float],
    control: dict[str, Any],
    elapsed_s: float,
    heard_go: int,
    events: int,
    budget_s: float,
    ttl_gaps: int,
) -> dict[str, Any]:
    """The soak's JSON result; `passed` when no task died, every fault that takes control away was
    followed by zero speed within the budget, every fault was recovered from, every malformed script was
    refused with a ScriptError, and RSS grew < 10 MB (RSS_BUDGET_MIB) after the warm-up minute."""
    deaths = [t for t in tasks if t["status"] != "running" or t["restarts"]]
    intervals = np.diff(np.asarray(results)) if len(results) > 1 else np.zeros(0)
    lag = np.asarray(lags) if lags else np.zeros(1)
    host = _rss(rss, 1)
    needing = [f for f in faults if f["needs_zero"]]
    late = [f for f in needing if _late(f, budget_s)]
    unrecovered = [f for f in faults if f["recovered_s"] is None]
    growth = host["growth_mb"]
    reloads = [f for f in faults if f["kind"] == "bad_reload"]
    criteria = {
        "no_task_death": not deaths and safe_stop is None and not errors,
        "zero_within_budget": not late,
        "all_recovered": not unrecovered,
        "rss_growth_under_budget": growth is not None and growth < RSS_BUDGET_MIB,
        "malformed_scripts_refused": all(": refused" in f["note"] for f in reloads),
    }
    return {
        "passed": all(criteria.values()),
        "criteria": criteria,
        "elapsed_s": elapsed_s,
        "faults_injected": len(faults),
        "faults_survived": len(faults) - len(unrecovered),
        "zero_budget_ms": budget_s * 1e3,
        "rss_budget_mib": RSS_BUDGET_MIB,
        "late_faults": [f["index"] for f in late],
        "by_kind": _by_kind(faults, budget_s),
        "task_deaths": deaths,
        "tasks": tasks,
        "safe_stop": safe_stop,
        "task_errors": errors,
        "rss_host": host,
        "rss_control_process": _rss(rss, 2),
        "rss_samples": [[round(t, 1), host_mb, control_mb] for t, host_mb, control_mb in rss],  # every 5 s
        "timing": {
            "control": control,
            "results": len(results),
            "results_per_s": float(len(results) / elapsed_s) if elapsed_s > 0 else None,
            "result_interval_median_ms": float(np.median(intervals) * 1e3) if intervals.size else None,
            "result_interval_p99_ms": float(np.percentile(intervals, 99) * 1e3) if intervals.size else None,
            "result_gaps_over_ttl_outside_faults": ttl_gaps,
            "event_loop_lag_p99_ms": float(np.percentile(lag, 99) * 1e3),
            "event_loop_lag_max_ms": float(lag.max() * 1e3),
        },
        "heard_go": heard_go,
        "operator_events": events,
        "config": config,
        "faults": faults,
    }


def _ms(v: float | None) -> str:
    return "-" if v is None else f"{v:.0f}"


def print_report(result: dict[str, Any]) -> None:
    """The soak's result as rich tables."""
    console = Console()
    table = Table(title=f"faults ({result['faults_injected']} in {result['elapsed_s'] / 60:.1f} min)")
    for col in ("fault", "n", "recovered", "zero ms from injection min/med/max",
                "ms after last CONTROL or result, max", "late", "stopped ms max"):  # fmt: skip
        table.add_column(col, justify="left" if col == "fault" else "right")
    for kind, k in result["by_kind"].items():
        z, stop = k["zero_ms"], k["stopped_ms"]
        st = k["after_last_result_ms"] if kind in STALL_KINDS else k["after_last_control_ms"]
        table.add_row(
            kind, str(k["count"]), str(k["recovered"]),
            f"{_ms(z['min'])}/{_ms(z['median'])}/{_ms(z['max'])}" if k["needs_zero"] else "not needed",
            _ms(st["max"]), f"{k['late']}" if k["needs_zero"] else "-", _ms(stop["max"]),
        )  # fmt: skip
    console.print(table)
    tasks = Table(title="tasks")
    for col in ("task", "status", "restarts", "error"):
        tasks.add_column(col)
    for t in result["tasks"]:
        tasks.add_row(t["name"], t["status"], str(t["restarts"]), t["error"] or "")
    console.print(tasks)
    timing, host, ctrl = result["timing"], result["rss_host"], result["rss_control_process"]
    control = timing["control"]
    other = Table(title="memory and timing", show_header=False)
    other.add_column("what")
    other.add_column("value", justify="right")
    rows = [
        (f"host RSS after warm-up / end / growth (MiB; budget {result['rss_budget_mib']:.2f} MiB = 10 MB)",
         f"{host['after_warm_up_mb'] or 0:.1f} / {host['end_mb'] or 0:.1f} / {host['growth_mb'] or 0:.2f}"),
        ("host RSS trend: last 5 min's median less the first minute's (MiB)", f"{host['trend_mb'] or 0:.2f}"),
        ("control process RSS growth (MiB)", f"{ctrl['growth_mb'] or 0:.2f}"),
        ("control period mean / p99 |err| (ms), missed ticks",
         f"{control.get('period_mean_ms', 0):.2f} / {control.get('period_p99_abs_error_ms', 0):.2f}, "
         f"{control.get('missed_ticks', 0)}"),
        ("tracking results per s, interval median / p99 (ms)",
         f"{timing['results_per_s'] or 0:.1f}, {_ms(timing['result_interval_median_ms'])} / "
         f"{_ms(timing['result_interval_p99_ms'])}"),
        ("result gaps over command_ttl_s outside faults", str(timing["result_gaps_over_ttl_outside_faults"])),
        ("event loop lag p99 / max (ms)",
         f"{timing['event_loop_lag_p99_ms']:.1f} / {timing['event_loop_lag_max_ms']:.1f}"),
        ("'lookout go' heard", str(result["heard_go"])),
    ]  # fmt: skip
    for what, value in rows:
        other.add_row(what, value)
    console.print(other)
    verdict = "PASSED" if result["passed"] else "FAILED"
    failed = [name for name, ok in result["criteria"].items() if not ok]
    console.print(f"soak {verdict}" + (f": {', '.join(failed)}" if failed else ""))

# Copyright 2026 The hvtir_vibration authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The replay's numbers as text (like the paper's Table 3, plus the added metrics), JSON and CSV."""
from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path

from hvtir_vibration.compare import PairMetrics
from hvtir_vibration.compare.metrics import NORMAL_IQR_PER_SIGMA
from hvtir_vibration.dlpf import dlpf_setting
from hvtir_vibration.model import GRIPPERS
from hvtir_vibration.mpu6050.sensor_model import VERTICAL_OFFSET_TOLERANCE_MPS2
from hvtir_vibration.observe.nis import nis_verdict
from hvtir_vibration.observe.unbalance import unbalance_mismatch
from hvtir_vibration.paths import write_all_whole
from hvtir_vibration.replay.errors import ReplayError
from hvtir_vibration.replay.run import ReplayResult
from hvtir_vibration.replay.salvage import Cut

METRIC_NAMES: tuple[str, ...] = tuple(f.name for f in fields(PairMetrics))


def _pct(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{100.0 * x:+.2f}%"


def _num(x: float, digits: int = 4) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.{digits}f}"


def settings_summary(result: ReplayResult) -> dict[str, object]:
    comparator = result.comparator
    settings = result.settings
    return {
        "dt_s": settings.dt_s,
        "dlpf_cfg": settings.dlpf_cfg,
        "still_interval_s": list(result.still_s) if result.still_s else None,
        "still_kind": result.still_kind,
        "window_s": list(result.window_s),
        "window_kind": result.window_kind,
        "max_lag_s": comparator.max_lag_s,
        "lowpass_hz": comparator.lowpass_hz,
        "command_topic": settings.command_topic,
    }


def text_report(result: ReplayResult, config_path: str | Path) -> str:
    """Per pair: Table 3's max / (Q1, Q3) / IQR with their ratios, then RMSE, r, lag and Q-Q r."""
    settings = result.settings
    filtered = "unfiltered" if settings.dlpf_cfg is None else (
        f"DLPF_CFG {settings.dlpf_cfg} ({dlpf_setting(settings.dlpf_cfg).accel_bandwidth_hz:g} Hz)")
    t0, t1 = result.window_s
    max_lag_s = result.comparator.max_lag_s
    lag = "as stamped" if max_lag_s is None else f"best lag within ±{1e3 * max_lag_s:g} ms"
    skipped = (f" ({result.commands.skipped} skipped: {result.commands.first_skip_reason})"
               if result.commands.skipped else "")
    lines = [
        f"bag {result.bag}: {len(result.commands)} rotor commands{skipped}, {result.duration_s:.3f} s of model time",
        *([cut_line(result.cut, result.origin_ns)] if result.cut is not None else []),
        f"model {config_path}: dt {1e3 * settings.dt_s:g} ms, virtual IMUs {filtered}",
        f"window {t0:.3f}-{t1:.3f} s after the first command ({result.window_kind}), {lag}",
        ("bias: " + (f"mean over {result.still_s[0]:.3f}-{result.still_s[1]:.3f} s ({result.still_kind})"
                     if result.still_s else result.still_kind)),
        "vertical vibration in m/s^2 (sim = model, exp = measured)",
        "",
        (f"{'pair':<20} {'max sim':>8} {'max exp':>8} {'max ratio':>10} {'(Q1, Q3) sim':>18} {'IQR sim':>8} "
         f"{'(Q1, Q3) exp':>18} {'IQR exp':>8} {'IQR ratio':>10}"),
    ]
    for pair in result.pairs:
        m = pair.metrics
        lines.append(
            f"{pair.pair.sensor + ' ~ ' + pair.pair.point:<20} {_num(m.max_pred):>8} {_num(m.max_meas):>8} "
            f"{_pct(m.max_ratio):>10} {'(' + _num(m.q1_pred) + ', ' + _num(m.q3_pred) + ')':>18} {_num(m.iqr_pred):>8} "
            f"{'(' + _num(m.q1_meas) + ', ' + _num(m.q3_meas) + ')':>18} {_num(m.iqr_meas):>8} {_pct(m.iqr_ratio):>10}"
        )
    lines += [
        "",
        (f"{'pair':<20} {'RMSE':>8} {'NRMSE':>8} {'r':>7} {'lag ms':>7} {'QQ r sim':>9} {'QQ r exp':>9} "
         f"{'n':>7} {'skipped':>8} {'bias':>8}"),
    ]
    for pair in result.pairs:
        m = pair.metrics
        skipped = f"{m.skipped}+{pair.skipped_messages}" if pair.skipped_messages else f"{m.skipped}"
        lines.append(
            f"{pair.pair.sensor + ' ~ ' + pair.pair.point:<20} {_num(m.rmse):>8} {_num(m.nrmse, 3):>8} "
            f"{_num(m.pearson_r, 3):>7} {1e3 * m.lag_s:>7.1f} {_num(m.qq_r_pred, 3):>9} {_num(m.qq_r_meas, 3):>9} "
            f"{m.n:>7} {skipped:>8} {_num(pair.bias_mps2, 3):>8}"
        )
    lines += [f"{f.pair.sensor:<20} not compared: {f.reason}" for f in result.failures]
    noise = result.settings.noise_stddev_mps2
    lines += [f"{p.pair.sensor}: below noise: the prediction's IQR {p.metrics.iqr_pred:.4f} m/s^2 is within the "
              f"sensor noise's ({NORMAL_IQR_PER_SIGMA * noise:.4f}, 1 sigma {noise:g}): no ratios, r or NRMSE"
              for p in result.pairs if p.below_noise]
    for pair in result.pairs:
        if pair.live is not None:
            c = pair.live
            lines.append(f"{pair.pair.sensor}: the bag's live prediction {c.topic} against replay's: "
                         f"max |difference| {c.max_abs_mps2:.2e} m/s^2 (at {c.at_s:.3f} s), RMS {c.rms_mps2:.2e} "
                         f"over {c.samples} samples")
    lines += observer_lines(result)
    lines += [f"note: {n}" for n in result.notes]
    lines += [f"warning: {w}" for w in bias_warnings(result)]
    lines += [
        "",
        "ratios are (|exp| - |sim|) / |sim|; lag > 0: the measurement lags the model; skipped: sample pairs",
        "outside the prediction (+ Imu messages dropped for non-finite values); bias: vertical offset removed",
        "from each measurement over the still interval (m/s^2)",
    ]
    return "\n".join(lines)


def cut_line(cut: Cut, origin_ns: int) -> str:
    return (f"bag cut at {cut_at_s(cut, origin_ns):.3f} s after the first command: compared up to there "
            f"({cut.messages} messages read before the cut: {cut.reason})")


def bag_notes(bag: Path, cut: Cut | None, origin_ns: int, notes: Sequence[str]) -> tuple[str, ...]:
    """What replay's report says of how a bag was read, for reports of many bags: identify and fleet
    runs gave a cut-short bag's shorter window's figures without a word (a review's finding).  Each
    note names its bag: across a fleet, a mounting note of two bags read the same."""
    named = tuple(note if note.startswith(f"{bag}") else f"{bag}: {note}" for note in notes)
    return ((f"{bag}: {cut_line(cut, origin_ns)}",) if cut is not None else ()) + named


def cut_at_s(cut: Cut, origin_ns: int) -> float:
    """s after the first command (``origin_ns``) of the last message a cut-short bag still held."""
    assert cut.last_log_time_ns is not None
    return (cut.last_log_time_ns - origin_ns) / 1e9


def observer_lines(result: ReplayResult) -> list[str]:
    """The contact force observer's estimate against the open-loop prediction, and its NIS per sensor."""
    observed = result.observed
    if observed is None:
        return []
    lines = ["", "contact force observer over the window: estimate - open-loop prediction, RMS N (the static part",
             "is the model's: accelerometers cannot see it; the dynamic part is the force less its 50 ms mean)"]
    for g, whole, dynamic, sigma in zip(GRIPPERS, observed.rms_difference_n, observed.rms_dynamic_difference_n,
                                        observed.mean_sigma_n):
        lines.append(f"  contact_{g}: whole {whole:.3f}, dynamic {dynamic:.3f}, estimate's 1 sigma {sigma:.3f}")
    for sensor, nis, (low, high) in zip(observed.sensors, observed.window_nis, observed.nis_bands):
        verdict = nis_verdict(nis, (low, high))
        lines.append(f"  {sensor}: mean NIS {nis:.2f}, 95 % band {low:.2f}-{high:.2f}: {verdict}" if math.isfinite(nis)
                     else f"  {sensor}: {verdict}")
    (a, b), (sa, sb) = observed.unbalance_error, observed.unbalance_sigma
    lines.append(f"  rotors' unbalance error learned by the window's start: in phase {a:+.3f} +- {sa:.3f}, "
                 f"in quadrature {b:+.3f} +- {sb:.3f} (the robot's unbalance is {math.hypot(1 + a, b):.3f} times "
                 f"the model's, lagging it by {math.degrees(math.atan2(b, 1 + a)):+.1f} deg)")
    mismatch = unbalance_mismatch((a, b), (sa, sb))
    lines.append(f"  model mismatch: {mismatch}" if mismatch else "  no unbalance mismatch: the model's explains it")
    return lines


def bias_warnings(result: ReplayResult) -> list[str]:
    """A bias beyond the datasheet's tolerance, per pair."""
    return [
        f"{pair.pair.sensor}: bias {pair.bias_mps2:+.3f} m/s^2 is beyond the MPU6050's datasheet tolerance "
        f"(+-{VERTICAL_OFFSET_TOLERANCE_MPS2:.2f} m/s^2): is the mounting right, and was it still then?"
        for pair in result.pairs if abs(pair.bias_mps2) > VERTICAL_OFFSET_TOLERANCE_MPS2
    ]


def json_report(result: ReplayResult) -> dict[str, object]:
    return {
        "warnings": bias_warnings(result),
        "cut": None if result.cut is None else {"at_s": cut_at_s(result.cut, result.origin_ns),
                                                "messages_read": result.cut.messages,
                                                "reason": result.cut.reason},
        "notes": list(result.notes),
        "bag": str(result.bag),
        "origin_ns": result.origin_ns,
        "settings": settings_summary(result),
        "commands": {"count": len(result.commands), "skipped": result.commands.skipped,
                     "first_skip_reason": result.commands.first_skip_reason},
        "pairs": {
            p.pair.sensor: {
                "point": p.pair.point,
                "topic": p.pair.topic,
                "mounting": {"up_in_sensor": p.pair.mounting.up_in_sensor.tolist(), "source": p.mounting_source},
                "bias_mps2": p.bias_mps2,
                "skipped_messages": p.skipped_messages,
                "live_prediction": None if p.live is None else p.live.to_dict(),
                "below_noise": p.below_noise,
                "metrics": p.metrics.to_dict(),
            }
            for p in result.pairs
        },
        "not_compared": {f.pair.sensor: f.reason for f in result.failures},
        "observer": None if result.observed is None else result.observed.to_dict(),
    }


def csv_rows(result: ReplayResult) -> list[dict[str, object]]:
    rows: list[dict[str, object]] = []
    for p in result.pairs:
        metrics = {k: ("" if v is None else v) for k, v in p.metrics.to_dict().items()}
        rows.append({"sensor": p.pair.sensor, "point": p.pair.point, "topic": p.pair.topic, **metrics,
                     "below_noise": p.below_noise, "skipped_messages": p.skipped_messages,
                     "live_prediction": None if p.live is None else p.live.to_dict(), "bias_mps2": p.bias_mps2,
                     "reason": ""})
    # a sensor not compared is a row with its reason, not a row missing: a dead sensor is not an unset one
    rows += [{"sensor": f.pair.sensor, "point": f.pair.point, "topic": f.pair.topic, "reason": f.reason}
             for f in result.failures]
    return rows


def write_reports(result: ReplayResult, out_dir: Path, text: str) -> list[Path]:
    """report.txt, metrics.json and metrics.csv in ``out_dir``, all three or none; the paths written."""
    rows = csv_rows(result)
    table = io.StringIO(newline="")
    writer = csv.DictWriter(table, fieldnames=list(rows[0]), restval="")
    writer.writeheader()
    writer.writerows(rows)
    files = {out_dir / "report.txt": text + "\n",
             out_dir / "metrics.json": json.dumps(json_report(result), indent=2, allow_nan=False) + "\n",
             out_dir / "metrics.csv": table.getvalue()}
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        write_all_whole(files)
    except OSError as exc:
        raise ReplayError(f"cannot write the report in {out_dir}: {exc.strerror or exc} (an earlier run's "
                          "outputs there are kept)") from None
    return list(files)

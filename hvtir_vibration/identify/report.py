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

"""identify's findings as text, JSON and a fitted model YAML."""
from __future__ import annotations

import json
import math
from pathlib import Path

from hvtir_vibration.compare.metrics import finite_or_none
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.identify.fit import MAX_CORRELATION, Estimate
from hvtir_vibration.identify.run import IdentifyResult
from hvtir_vibration.model.config import config_to_yaml
from hvtir_vibration.paths import output_folder, write_all_whole

#: The paper's metrics (and two of ours) shown before -> after for every bag and sensor.
SCORED = ("max_ratio", "iqr_ratio", "rmse", "pearson_r")


def _interval(e: Estimate) -> str:
    low, high = e.interval95
    return "not determined" if not math.isfinite(low) else f"[{low:.4g}, {high:.4g}]"


def estimate_lines(result: IdentifyResult) -> list[str]:
    lines = [f"{'key':<28} {'nominal':>11} {'fitted':>11} {'95 % interval':>25} {'factor':>8}  verdict"]
    for e in result.fit.estimates:
        verdict = "identifiable" if e.identifiable else f"NOT identifiable: {e.why_not}"
        lines.append(f"{e.key:<28} {e.nominal:>11.4g} {e.value:>11.4g} {_interval(e):>25} {e.factor:>8.4f}  {verdict}")
    return lines


def correlation_lines(result: IdentifyResult) -> list[str]:
    keys = result.fit.keys
    width = max(len(k) for k in keys)
    lines = [" " * width + "".join(f" {i:>7}" for i in range(1, len(keys) + 1))]
    for i, key in enumerate(keys):
        row = "".join(f" {c:>+7.3f}" for c in result.fit.correlation[i])
        lines.append(f"{key:<{width}}{row}   ({i + 1})")
    return lines


def _metric(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:+.4f}"


def metric_lines(result: IdentifyResult) -> list[str]:
    lines = [f"{'bag':<24} {'sensor':<8} " + " ".join(f"{m + ' before -> after':>30}" for m in SCORED)]
    for bag, before, after in zip(result.bags, result.before, result.after):
        for sensor, metrics in before.items():
            fitted = after.get(sensor)
            cells = []
            for name in SCORED:
                a = getattr(metrics, name)
                b = math.nan if fitted is None else getattr(fitted, name)
                cells.append(f"{_metric(a) + ' -> ' + _metric(b):>30}")
            lines.append(f"{bag.name:<24} {sensor:<8} " + " ".join(cells))
    return lines


def text_report(result: IdentifyResult, config_path: str | Path) -> str:
    fit = result.fit
    noise = sorted({p.noise_mps2 for bag in fit.nominal for p in bag.pairs})
    lines = [
        f"identify: {len(result.bags)} bag(s), model {config_path}, fitted {', '.join(fit.keys)}; "
        f"per sensor and bag: {', '.join(result.nuisances) or 'no'} nuisance parameters",
        f"residual RMS in units of the sensors' noise ({', '.join(f'{n:.4g}' for n in noise)} m/s², datasheet): "
        f"nominal {fit.cost_nominal:.3f} -> fitted {fit.cost_fitted:.3f} "
        f"({fit.model_runs} model runs; best of {fit.local_fits} local fits "
        f"{'converged' if fit.converged else 'DID NOT CONVERGE'}: {fit.message})",
        f"the residuals' lag-one autocorrelation is {fit.residual_correlation:.4f}: the covariance is widened "
        f"x{fit.variance_factor:.1f} for it (AR(1) approximation)",
        *(f"note: {note}" for note in result.notes),
        "",
        *estimate_lines(result),
        "",
        f"correlation of the estimates (|r| > {MAX_CORRELATION} cannot be told apart):",
        *correlation_lines(result),
        "",
    ]
    if result.held_out:
        lines += ["leave one bag out (residual RMS of a bag under a fit of the others, noise units):",
                  *(f"  {h.bag:<24} nominal {h.rms_nominal:.3f} -> fitted {h.rms_fitted:.3f}" for h in result.held_out),
                  ""]
    lines += ["replay's metrics over each landing window, nominal -> fitted:", *metric_lines(result), "",
              f"verdict: {result.verdict}"]
    return "\n".join(lines)


def json_report(result: IdentifyResult) -> dict[str, object]:
    fit = result.fit
    finite = finite_or_none
    return {
        "bags": [str(b) for b in result.bags],
        "notes": list(result.notes),
        "nuisances": list(result.nuisances),
        "estimates": [
            {"key": e.key, "nominal": e.nominal, "fitted": e.value, "factor": e.factor,
             "factor_stderr": finite(e.factor_stderr), "interval95": [finite(v) for v in e.interval95],
             "identifiable": e.identifiable, "why_not": e.why_not}
            for e in fit.estimates
        ],
        "correlation": [[finite(float(c)) for c in row] for row in fit.correlation],
        "residual_rms": {"nominal": fit.cost_nominal, "fitted": fit.cost_fitted},
        "residual_lag_one_correlation": fit.residual_correlation,
        "covariance_widening": fit.variance_factor,
        "optimiser": {"converged": fit.converged, "message": fit.message, "model_runs": fit.model_runs,
                      "local_fits": fit.local_fits},
        "leave_one_bag_out": [{"bag": h.bag, "rms_nominal": h.rms_nominal, "rms_fitted": h.rms_fitted}
                              for h in result.held_out],
        "metrics": {
            bag.name: {sensor: {"before": before[sensor].to_dict(),
                                "after": after[sensor].to_dict() if sensor in after else None}
                       for sensor in before}
            for bag, before, after in zip(result.bags, result.before, result.after)
        },
        "accepted": result.accepted,
        "verdict": result.verdict,
    }


def fitted_yaml(result: IdentifyResult, config_path: str | Path) -> str:
    """The fitted config, headed by where it came from and how sure each value is."""
    header = [f"Fitted by hvtir_vibration identify to {len(result.bags)} bag(s): "
              + ", ".join(b.name for b in result.bags), f"starting from {config_path}."]
    for e in result.fit.estimates:
        sure = "identifiable" if e.identifiable else f"NOT identifiable ({e.why_not})"
        header.append(f"{e.key}: {e.value:.6g} (x{e.factor:.4f}), 95 % {_interval(e)}, {sure}")
    header.append(f"Validation: {result.verdict}")
    return config_to_yaml(result.fit.config, "\n".join(header))


def write_reports(result: IdentifyResult, out_dir: Path, text: str, config_path: str | Path) -> list[Path]:
    """identify_report.txt, identify.json and, when the fit is accepted, fitted_model.yaml (when it is
    not, an earlier run's is removed: beside a refusal it would be taken for this fit's)."""
    fitted = out_dir / "fitted_model.yaml"
    files = {out_dir / "identify_report.txt": text + "\n",
             out_dir / "identify.json": json.dumps(json_report(result), indent=2, allow_nan=False) + "\n"}
    if result.accepted:
        files[fitted] = fitted_yaml(result, config_path)
    try:
        output_folder(out_dir)
        write_all_whole(files)  # all or none: a full disk left a new report beside a cut JSON
        if not result.accepted:
            fitted.unlink(missing_ok=True)
    except OSError as exc:
        raise HvtirError(f"cannot write the report in {out_dir}: {exc.strerror or exc}") from None
    return list(files)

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

"""identify: parameters of a known offset model come back from synthetic landings, or are said not to.

The bags are synthetic (``replay.samplebag``): the lab model with known factors on some
keys, measured through the MPU6050 sensor model, shortened to keep the fits quick.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hvtir_vibration.cli import main
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.identify.fit import HeldOut, checked_keys
from hvtir_vibration.identify.report import write_reports
from hvtir_vibration.identify.run import IdentifyResult, identify
from hvtir_vibration.model import load_config
from hvtir_vibration.model.offsets import apply_offsets
from hvtir_vibration.paths import shipped_config
from hvtir_vibration.replay.samplebag import SampleBagRecipe, write_sample_bag
from hvtir_vibration.replay.settings import ReplaySettings, load_settings
from test_replay_cli import hand_bag

LAB = shipped_config("hvtir_lab.yaml")
SAMPLE_BAG = Path(__file__).resolve().parents[1] / "bags" / "landing_synthetic"
TRUTH = {"rotors.unbalance_amplitude": 1.2, "line.segment_stiffness": 0.8}


def _settings() -> ReplaySettings:
    return dataclasses.replace(load_settings(shipped_config("replay.yaml")), observer=False)


def _short_bag(path: Path, seed: int, truth: dict[str, float]) -> Path:
    """A synthetic landing of the lab model with ``truth`` factors and exact sensor gains, 2.4 s long."""
    sensors = tuple(dataclasses.replace(s, vertical_gain_error=0.0) for s in SampleBagRecipe().sensors)
    recipe = SampleBagRecipe(seed=seed, extra_hover_s=0.6, landing_hold_s=0.3, landing_ramp_s=1.0,
                             landing_stopped_s=0.5, perturbation=tuple(truth.items()), sensors=sensors)
    write_sample_bag(path, recipe, LAB)
    return path


@pytest.fixture(scope="module")
def two_landings(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    folder = tmp_path_factory.mktemp("identify")
    return [_short_bag(folder / f"landing_{seed}", seed, TRUTH) for seed in (1, 2)]


@pytest.fixture(scope="module")
def joint(two_landings: list[Path]) -> IdentifyResult:
    return identify(two_landings, load_config(LAB), _settings(), list(TRUTH))


def test_identifiable_parameters_come_back_within_5_percent(joint: IdentifyResult) -> None:
    assert joint.fit.converged
    for estimate in joint.fit.estimates:
        true = TRUTH[estimate.key]
        assert estimate.identifiable, estimate.why_not
        assert estimate.factor == pytest.approx(true, rel=0.05)
        low, high = estimate.interval95
        assert low <= true * estimate.nominal <= high


def test_the_fit_explains_the_landings_down_to_the_sensor_noise(joint: IdentifyResult) -> None:
    assert joint.fit.cost_nominal > 2.0  # the nominal model is visibly wrong
    assert joint.fit.cost_fitted < 1.1  # residuals of about the datasheet noise: nothing left to explain


def test_every_bag_is_validated_by_a_fit_of_the_others(joint: IdentifyResult, two_landings: list[Path]) -> None:
    assert [h.bag for h in joint.held_out] == [b.name for b in two_landings]
    assert all(h.rms_fitted < h.rms_nominal for h in joint.held_out)
    assert joint.accepted
    for before, after in zip(joint.before, joint.after):
        for sensor, metrics in before.items():
            assert abs(after[sensor].max_ratio) < abs(metrics.max_ratio)


def test_a_fit_that_is_worse_on_held_out_bags_is_refused(joint: IdentifyResult) -> None:
    worse = dataclasses.replace(joint, held_out=(HeldOut("a", 1.0, 1.5), HeldOut("b", 1.0, 0.9)))
    assert not worse.accepted
    assert "keep the nominal model" in worse.verdict


def test_a_parameter_the_data_cannot_pin_down_is_reported_as_such() -> None:
    # the shipped sample bag: its contact stiffness is 20 % off, but the nominal model already
    # explains the landing to within the sensors' noise, so the stiffness is not determined
    result = identify([SAMPLE_BAG], load_config(LAB), _settings(), ["contact.stiffness"])
    (estimate,) = result.fit.estimates
    assert not estimate.identifiable
    assert "interval" in estimate.why_not or "bound" in estimate.why_not
    assert result.held_out == ()
    assert "no out-of-sample check" in result.verdict


def test_keys_are_checked_before_any_model_runs() -> None:
    lab = load_config(LAB)
    with pytest.raises(ConfigError, match="no key 'contact.stifness'"):
        checked_keys(lab, ["contact.stifness"])
    with pytest.raises(ConfigError, match="a count"):
        checked_keys(lab, ["line.segments"])
    with pytest.raises(ConfigError, match="nothing to fit"):
        checked_keys(lab, [])


def test_cli_writes_a_fitted_config_that_loads_as_a_model_config(
        tmp_path: Path, two_landings: list[Path], capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "out"
    # a few iterations: this is about the files, the fits are tested above
    code = main(["identify", str(two_landings[0]), "--fit", "rotors.unbalance_amplitude",
                 "--out", str(out), "--max-iterations", "3"])
    assert code == 0
    assert "rotors.unbalance_amplitude" in capsys.readouterr().out
    fitted = load_config(out / "fitted_model.yaml")
    factor = fitted.rotors.unbalance_amplitude / load_config(LAB).rotors.unbalance_amplitude
    assert fitted == apply_offsets(load_config(LAB), [f"rotors.unbalance_amplitude*={factor!r}"])
    assert (out / "identify.json").is_file() and (out / "identify_report.txt").is_file()
    pytest.importorskip("matplotlib")
    assert (out / f"fit_{two_landings[0].name}.png").is_file() and (out / "residual_spectra.png").is_file()


def test_an_earlier_runs_outputs_need_overwrite_and_a_failed_fit_keeps_them(
        tmp_path: Path, two_landings: list[Path], capsys: pytest.CaptureFixture) -> None:
    """A second run replaced an accepted fitted_model.yaml, or a refused one removed it, without a
    word, and left the first run's figures beside its report."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "fitted_model.yaml").write_text("an accepted fit")
    (out / "fit_a.png").write_bytes(b"an earlier figure")
    quick = ["identify", str(two_landings[0]), "--fit", "rotors.unbalance_amplitude", "--out", str(out),
             "--max-iterations", "2", "--no-plots"]
    assert main(quick) == 2
    err = capsys.readouterr().err
    assert "fit_a.png, fitted_model.yaml" in err and "--overwrite" in err and err.strip().count("\n") == 0
    assert (out / "fitted_model.yaml").read_text() == "an accepted fit" and not (out / "identify.json").exists()
    dead = hand_bag(tmp_path / "b", dead=("gripper",))  # a fit that stops: the earlier outputs stay
    assert main(["identify", str(dead), *quick[2:], "--overwrite"]) == 2
    assert (out / "fitted_model.yaml").read_text() == "an accepted fit"
    assert main([*quick, "--overwrite"]) in (0, 3)
    assert not (out / "fit_a.png").exists() and (out / "identify.json").is_file()


def test_reports_that_cannot_be_written_keep_the_earlier_run(
        tmp_path: Path, two_landings: list[Path], capsys: pytest.CaptureFixture,
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The earlier outputs were removed before the new reports were written: on a full disk an
    accepted fit and its reports were gone, nothing in their place (a review's finding)."""
    import errno

    from hvtir_vibration.identify import report

    out = tmp_path / "out"
    out.mkdir()
    earlier = {"fitted_model.yaml": "an accepted fit", "identify.json": "{}", "fit_a.png": "an earlier figure"}
    for name, text in earlier.items():
        (out / name).write_text(text)

    def full_disk(files: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(report, "write_all_whole", full_disk)
    code = main(["identify", str(two_landings[0]), "--fit", "rotors.unbalance_amplitude", "--out", str(out),
                 "--max-iterations", "2", "--no-plots", "--overwrite"])
    assert code == 2 and "No space left on device" in capsys.readouterr().err
    assert {p.name: p.read_text() for p in out.iterdir()} == earlier


def test_a_sensor_that_cannot_be_compared_stops_the_fit(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """Fitted on the others, the fit and its reports left it out without a word, exit 0; replay
    says it cannot compare it and exits 2."""
    bag = hand_bag(tmp_path / "b", dead=("gripper",))
    code = main(["identify", str(bag), "--fit", "contact.stiffness", "--out", str(tmp_path / "out"),
                 "--max-iterations", "2", "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2 and "sensor 'gripper'" in err and err.strip().count("\n") == 0
    assert not (tmp_path / "out" / "fitted_model.yaml").exists()


def test_cli_names_a_bad_key_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    code = main(["identify", str(SAMPLE_BAG), "--fit", "contact.stifness", "--out", str(tmp_path)])
    assert code == 2
    assert capsys.readouterr().err.strip().count("\n") == 0


def test_a_refused_fit_removes_an_earlier_runs_fitted_config(joint: IdentifyResult, tmp_path: Path) -> None:
    """Beside a refusal, an accepted run's fitted_model.yaml would be taken for this fit's."""
    write_reports(joint, tmp_path, "accepted", LAB)
    assert (tmp_path / "fitted_model.yaml").is_file()
    refused = dataclasses.replace(joint, held_out=(HeldOut("a", 1.0, 1.5),))
    written = write_reports(refused, tmp_path, "refused", LAB)
    assert not (tmp_path / "fitted_model.yaml").exists() and all(p.is_file() for p in written)


def test_the_residual_spectra_are_filed_under_their_own_sensor(
        joint: IdentifyResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A bag where the gripper was not compared holds fewer pairs: matched by position, its line_e was
    drawn as the gripper's and its line_f not at all."""
    plt = pytest.importorskip("matplotlib.pyplot")
    from hvtir_vibration.identify.plots import _spectra_figure

    def without_gripper(bags):
        return (bags[0], dataclasses.replace(bags[1], pairs=tuple(p for p in bags[1].pairs if p.sensor != "gripper")))

    fit = dataclasses.replace(joint.fit, nominal=without_gripper(joint.fit.nominal),
                              fitted=without_gripper(joint.fit.fitted))
    drawn = []
    monkeypatch.setattr(plt.Figure, "savefig", lambda fig, *a, **k: drawn.append(fig))  # keep it to read its lines
    _spectra_figure(dataclasses.replace(joint, fit=fit), plt, tmp_path / "spectra.png")
    (figure,) = drawn
    labels = [[line.get_label() for line in ax.get_lines()] for ax in figure.axes]
    second = joint.fit.nominal[1].bag
    assert not any(second in label for label in labels[0])  # the gripper's: the first bag's only
    assert all(sum(second in label for label in axis) == 2 for axis in labels[1:])  # nominal and fitted


def test_two_bags_of_one_name_are_refused_before_any_model_runs(tmp_path: Path) -> None:
    """The reports know a bag by its folder's name: day1/landing's metrics and figure were replaced by day2's."""
    bags = [tmp_path / day / "landing" for day in ("day1", "day2")]
    with pytest.raises(ConfigError, match="share the name 'landing'"):
        identify(bags, load_config(LAB), _settings(), ["contact.stiffness"])


def test_cli_refuses_an_output_that_is_a_file_before_any_fit(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """It raised FileExistsError after the whole fit, which was then lost."""
    (tmp_path / "file").write_text("")
    code = main(["identify", str(SAMPLE_BAG), "--fit", "contact.stiffness", "--out", str(tmp_path / "file")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: cannot write into") and err.count("\n") == 1


def test_cli_refuses_no_iterations(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["identify", str(SAMPLE_BAG), "--fit", "contact.stiffness", "--max-iterations", "0"])
    assert exit_.value.code == 2 and "expected a whole number >= 1, got '0'" in capsys.readouterr().err


def test_on_a_dask_cluster_the_fit_is_the_one_made_in_this_process(two_landings: list[Path]) -> None:
    distributed = pytest.importorskip("distributed")
    from hvtir_vibration.identify.engine import ClusterMapper

    args = (two_landings, load_config(LAB), _settings(), ["rotors.unbalance_amplitude"])
    here = identify(*args, max_iterations=4)
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        there = identify(*args, mapper=ClusterMapper(client), max_iterations=4)
    assert [e.factor for e in there.fit.estimates] == [e.factor for e in here.fit.estimates]
    assert there.fit.model_runs == here.fit.model_runs
    assert [h.rms_fitted for h in there.held_out] == [h.rms_fitted for h in here.held_out]


def test_a_rotor_keys_factors_stay_where_the_model_takes_the_grid_step() -> None:
    """rotors.diameter's start points went down to 0.52 (a 655 rad/s hover), which the model
    refuses at a 1 ms step, and the fit stopped there."""
    from hvtir_vibration.identify.fit import LOWER, UPPER, factor_bounds
    from hvtir_vibration.model.simulator import MAX_UNBALANCE_TURN_RAD

    lab = load_config(LAB)
    keys = ["rotors.diameter", "contact.stiffness", "rotors.hover_lift"]
    lower, upper = factor_bounds(lab, keys, 1e-3)
    assert (lower[1], upper[1]) == (LOWER, UPPER)  # no rotor key: the model takes any
    for j, factor in ((0, lower[0]), (2, upper[2])):
        hover = apply_offsets(lab, [f"{keys[j]}*={float(factor)!r}"]).rotors.hover_speed
        assert hover * 1e-3 == pytest.approx(MAX_UNBALANCE_TURN_RAD, rel=1e-4)  # clear of it by 1e-5
    assert 0.6 < lower[0] < 0.8 and upper[0] == UPPER and lower[2] == LOWER and 3.5 < upper[2] < 4.5


def test_the_fit_stays_where_the_model_takes_the_grid_step_at_its_bounds_and_its_start_points() -> None:
    """At 1e-9 of the edge, the Jacobian's forward step from a bound went past it; with two keys that
    move the hover together, a corner of the bounds' box was refused: both stopped the fit."""
    from hvtir_vibration.identify.fit import DIFF_STEP, factor_bounds, scaled, start_candidates
    from hvtir_vibration.model.simulator import takes_grid_step

    lab = load_config(LAB)
    _, upper = factor_bounds(lab, ["rotors.hover_lift"], 1e-3)
    assert takes_grid_step(scaled(lab, ["rotors.hover_lift"], [upper[0] * (1.0 + DIFF_STEP)]), 1e-3)
    keys = ["rotors.diameter", "rotors.lift_coefficient"]
    bounds = factor_bounds(lab, keys, 1e-3)
    candidates = start_candidates(lab, keys, bounds, 1e-3)
    assert np.array_equal(candidates[0], [1.0, 1.0]) and len(candidates) > 3
    assert all(takes_grid_step(scaled(lab, keys, c), 1e-3) for c in candidates)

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

"""``identify``: bags in, a fitted model config and the evidence for it out.

Reads each bag once (``replay.run.read_landing``, the same pairing, windows, lag and DLPF
as replay), fits the named keys jointly (``identify.fit``), checks the fit on bags it did
not see (leave one bag out) and scores every bag before and after with replay's metrics.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from hvtir_vibration.compare import PairMetrics
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.identify.fit import FitResult, HeldOut, Mapper, fit, leave_one_bag_out, sequential
from hvtir_vibration.identify.problem import NUISANCES, BagProblem, bag_problem
from hvtir_vibration.model import ModelConfig
from hvtir_vibration.replay.report import bag_notes
from hvtir_vibration.replay.run import compare_landing, predict, read_landing
from hvtir_vibration.replay.settings import ReplaySettings

#: sensor -> its replay metrics, for one bag and one config
BagMetrics = dict[str, PairMetrics]


@dataclass(frozen=True)
class IdentifyResult:
    bags: tuple[Path, ...]
    fit: FitResult
    held_out: tuple[HeldOut, ...]  # empty with one bag
    before: tuple[BagMetrics, ...]  # per bag, the nominal config
    after: tuple[BagMetrics, ...]  # per bag, the fitted config
    nuisances: tuple[str, ...]
    notes: tuple[str, ...] = ()  # what replay's report would say of each bag read (a cut, a missing metadata.yaml)

    @property
    def validation(self) -> tuple[float, float] | None:
        """Mean held-out residual RMS (nominal, fitted); None with one bag."""
        if not self.held_out:
            return None
        n = len(self.held_out)
        return sum(h.rms_nominal for h in self.held_out) / n, sum(h.rms_fitted for h in self.held_out) / n

    @property
    def accepted(self) -> bool:
        """False when the fit made the error on bags it did not see worse than the nominal model's."""
        validation = self.validation
        return validation is None or validation[1] <= validation[0]

    @property
    def verdict(self) -> str:
        validation = self.validation
        if validation is None:
            return ("one bag: no out-of-sample check; the fit can only be as good as the fitted bag is typical "
                    "(give several bags to validate it)")
        nominal, fitted = validation
        if not self.accepted:
            return (f"the fit makes the error on held-out bags worse ({fitted:.3f} > {nominal:.3f} noise RMS): "
                    "keep the nominal model; no fitted config is written")
        return f"the fit lowers the error on held-out bags from {nominal:.3f} to {fitted:.3f} noise RMS"


def _problem(task: tuple[Path, ModelConfig, ReplaySettings, tuple[str, ...]]) -> BagProblem:
    bag, base, settings, nuisances = task
    return bag_problem(read_landing(bag, settings, base), base, settings, nuisances)


def _metrics(task: tuple[BagProblem, ModelConfig]) -> BagMetrics:
    problem, config = task
    prediction = predict(problem.landing, config, problem.settings).samples
    compared = compare_landing(problem.landing, prediction, config, problem.settings)
    return {result.pair.sensor: result.metrics for result in compared.pairs}


def _check_names_differ(bags: Sequence[Path]) -> None:
    """The reports and figures name each bag by its folder's name: two of one name (day1/landing and
    day2/landing) left one's metrics and figure in place of the other's."""
    seen: dict[str, Path] = {}
    for bag in map(Path, bags):
        if bag.name in seen:
            raise ConfigError(f"identify: {seen[bag.name]} and {bag} share the name {bag.name!r}, by which the "
                              "reports know a bag: rename one, or give it under another name (a link)")
        seen[bag.name] = bag


def identify(bags: Sequence[Path], base: ModelConfig, settings: ReplaySettings, keys: Sequence[str],
             nuisances: Sequence[str] = ("bias",), mapper: Mapper = sequential,
             max_iterations: int = 30) -> IdentifyResult:
    """Fit ``keys`` to ``bags`` jointly, validate, and score before and after."""
    _check_names_differ(bags)
    chosen = tuple(n for n in NUISANCES if n in nuisances)
    problems = mapper(_problem, [(Path(b), base, settings, chosen) for b in bags])
    joint = fit(problems, base, keys, mapper, max_iterations=max_iterations)
    held_out = leave_one_bag_out(problems, base, keys, joint, mapper, max_iterations)
    after = mapper(_metrics, [(p, joint.config) for p in problems])
    notes = tuple(note for p in problems
                  for note in bag_notes(p.landing.bag, p.landing.cut, p.landing.origin_ns, p.landing.notes))
    return IdentifyResult(tuple(Path(b) for b in bags), joint, held_out, tuple(p.nominal_metrics for p in problems),
                          tuple(after), chosen, notes)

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

"""Replay: the model on a bag's recorded rotor commands, compared with each recorded IMU.

The model is the live node's streaming core: it starts in steady hover at the first
command's speeds at the first command's stamp and is advanced in chunks over the
commands, each held until the next stamp (as live).  Its virtual IMUs go through the
same DLPF stand-in as the sensors, so like is compared with like.  Times are seconds
since the first command's stamp (``origin_ns``).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.compare import (
    AlignedPair,
    Comparator,
    MeasuredVibration,
    PairMetrics,
    Series,
    below_noise,
    deceleration,
    first_steady_stretch_end,
    predicted_vibration,
    steady_hover,
    without_ratios,
)
from hvtir_vibration import topics
from hvtir_vibration.conversions import NS_PER_S, Mounts, SensorMount, UnusableMount
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.messages import IMU
from hvtir_vibration.model import (
    CommandTrack,
    ModelConfig,
    ModelSamples,
    VibrationModel,
)
from hvtir_vibration.model.simulator import ModelCheckpoint
from hvtir_vibration.replay.bagio import BagReader, CommandRecord, ImuRecord
from hvtir_vibration.replay.errors import ReplayError
from hvtir_vibration.replay.observed import ObservedLanding, observe
from hvtir_vibration.replay.salvage import Cut, SkippedChunk
from hvtir_vibration.replay.progress import Progress, SilentProgress
from hvtir_vibration.replay.settings import AUTO, ReplaySettings, SensorPair


@dataclass(frozen=True)
class LiveCheck:
    """The bag's live prediction of a pair's point (model_node's ``hvtir/model/<point>/imu``) against replay's own."""

    topic: str
    samples: int  # recorded samples on replay's grid
    max_abs_mps2: float  # largest |live - offline| vertical specific force
    at_s: float  # where it is (s after the first command)
    rms_mps2: float

    def to_dict(self) -> dict[str, float | int | str]:
        return dataclasses.asdict(self)


def live_check(topic: str, record: ImuRecord, pair: SensorPair, prediction: ModelSamples,
               origin_ns: int) -> LiveCheck | None:
    """Replay's prediction at the recorded live prediction's stamps (both on the same grid); None if
    none lands on it."""
    t = relative_s(record.stamp_ns, origin_ns)
    grid = prediction.time_s
    dt = float(grid[1] - grid[0]) if len(grid) > 1 else 0.0
    if not dt:
        return None
    index = np.rint((t - grid[0]) / dt).astype(np.int64)
    on_grid = (index >= 0) & (index < len(grid))
    on_grid[on_grid] &= np.abs(grid[index[on_grid]] - t[on_grid]) < 0.1 * dt
    if not np.any(on_grid):
        return None
    live = pair.mounting.vertical(record.accel_mps2[on_grid])
    difference = live - prediction.specific_force(pair.point)[index[on_grid]]
    worst = int(np.argmax(np.abs(difference)))
    return LiveCheck(topic, int(difference.size), float(abs(difference[worst])), float(t[on_grid][worst]),
                     float(np.sqrt(np.mean(difference ** 2))))


@dataclass(frozen=True)
class PairResult:
    """One measured sensor against its model point."""

    pair: SensorPair
    metrics: PairMetrics
    predicted: Series  # vertical vibration m/s², model grid
    measured: Series  # vertical vibration m/s², sensor stamps, bias removed
    bias_mps2: float  # vertical bias removed from the measurement (still interval)
    skipped_messages: int  # Imu messages left out: linear_acceleration not finite, or past conversions.MAX_ACCEL_MPS2
    #: the sensor's frame (as its messages name it) on its parent, rotated by pair.mounting: /tf_static's, if the
    #: bag has its frame there, else the settings' mounting on its point's link
    mount: SensorMount
    mounting_source: str = "settings"  # where pair.mounting came from: the settings or the bag's /tf_static
    below_noise: bool = False  # the prediction buried in the sensor noise: its ratios left out (nan)
    live: LiveCheck | None = None  # the bag's own live prediction of the point, if it holds one


@dataclass(frozen=True)
class PairFailure:
    """A sensor that could not be compared; the other pairs are still reported."""

    pair: SensorPair
    reason: str


@dataclass(frozen=True)
class ReplayResult:
    bag: Path
    origin_ns: int  # stamp of the first command: time 0
    window_s: tuple[float, float]  # compared window
    prediction: ModelSamples
    commands: CommandRecord
    pairs: tuple[PairResult, ...]
    comparator: Comparator
    settings: ReplaySettings
    failures: tuple[PairFailure, ...] = ()
    window_kind: str = "as set"  # how window_s was chosen
    still_s: tuple[float, float] | None = None  # where the bias was taken; None: no bias removed
    still_kind: str = "as set"  # how still_s was chosen
    notes: tuple[str, ...] = ()  # what the bag said that the settings did not (mountings)
    observed: ObservedLanding | None = None  # the contact force observer over the landing (settings.observer)
    cut: Cut | None = None  # what a cut-short bag still held (None: the bag is whole)

    @property
    def duration_s(self) -> float:
        return float(self.prediction.time_s[-1] - self.prediction.time_s[0]) if len(self.prediction) else 0.0

    def aligned(self, pair: PairResult) -> AlignedPair:
        """The pair on the measured times after lag and low-pass, over the whole record (for plots)."""
        return self.comparator.align(pair.predicted, pair.measured)


def relative_s(stamp_ns: IntArray, origin_ns: int) -> FloatArray:
    """Seconds since ``origin_ns``, from integer ns (exact before the conversion to float)."""
    return (np.asarray(stamp_ns, dtype=np.int64) - origin_ns) / NS_PER_S


def replay_model(config: ModelConfig, settings: ReplaySettings, track: CommandTrack,
                 origin_ns: int = 0) -> VibrationModel:
    """The model replay steps, at its start: hovering at the first command, its grid on the bag's clock.

    Its grid and rotor phases are on the bag's clock (``origin_ns`` is time 0 of ``track``),
    as live: the grid on whole multiples of dt from the first one at or after the first
    command (a lift step placed a fraction of a millisecond apart changes what the
    lightly damped modes do), the phases as if the rotors had turned since time 0.
    """
    dt_ns = round(settings.dt_s * NS_PER_S)
    start_s = float(track.time_s[0]) + (-(origin_ns + round(float(track.time_s[0]) * NS_PER_S)) % dt_ns) / NS_PER_S
    return VibrationModel(
        config, dt=settings.dt_s, start_time_s=start_s,
        initial_speeds_rads=track.speeds_rads[0], dlpf_cfg=settings.dlpf_cfg,
        phase_clock_s=origin_ns / NS_PER_S + start_s,
    )


def run_model(
    model: VibrationModel, settings: ReplaySettings, track: CommandTrack, end_s: float, progress: Progress,
) -> ModelSamples:
    """``model`` (:func:`replay_model`) stepped over ``track`` to ``end_s``, in chunks of ``chunk_s``."""
    start_s = model.time_s
    progress.stage("model", end_s - start_s)
    parts = []
    t = start_s
    while t < end_s:
        t = min(t + settings.chunk_s, end_s)
        parts.append(model.advance_to(t, track))
        progress.update(t - start_s)
    samples = [p for p in parts if len(p)]
    if not samples:
        raise ReplayError(f"the IMU data ends before one model step of {settings.dt_s} s after the first command")
    return ModelSamples.concatenate(samples)


#: The landing found in the commands (``compare.deceleration``): (start, stop or None), or None.
Deceleration = tuple[float, float | None] | None


def _still(settings: ReplaySettings, track: CommandTrack, end_s: float,
           landing: Deceleration) -> tuple[tuple[float, float] | None, str]:
    """Where the sensors' bias is taken, and how that was chosen."""
    if settings.still_interval_s != AUTO:
        return settings.still_interval_s, "as set" if settings.still_interval_s is not None else "none: as set"
    if landing is not None:
        before, where = landing[0], "before the landing"
    else:  # no landing: the first steady stretch, and at most the first half of the data, so some is left to compare
        change = first_steady_stretch_end(track.time_s, track.speeds_rads)
        half = 0.5 * (float(track.time_s[0]) + end_s)
        before, where = (half if change is None else min(change, half)), "at the start (the rotors never stop)"
    hover = steady_hover(track.time_s, track.speeds_rads, min(before, end_s))
    if hover is None:
        return None, f"none: the commands hold no steady hover {where}, so no bias is removed"
    return hover, f"the steady hover {where}, from the commands"


def _window(settings: ReplaySettings, end_s: float, still: tuple[float, float] | None,
            landing: Deceleration) -> tuple[tuple[float, float], str]:
    """The compared window and how it was chosen."""
    if settings.window_s is not None:
        first, last = settings.window_s
        if first < end_s < last:  # said so: the report gave the window as set, its n alone showing less
            return (first, end_s), f"as set, cut at the end of the data: asked to {last:g} s"
        return settings.window_s, "as set"
    if landing is not None and landing[0] < end_s:
        start, stop = landing
        if stop is not None:
            return (start, min(stop, end_s)), "the deceleration, from the commands"
        return (start, end_s), "the deceleration up to the end of the data: the rotors had not stopped"
    start = still[1] if still is not None else 0.0
    if not start < end_s:
        raise ReplayError(
            f"nothing to compare: the data ends at {end_s:.3f} s, before the still interval ends at {start:.3f} s"
        )
    return (start, end_s), "after the still interval (the rotors never stop)"


#: Mountings whose up directions differ by more than this disagree (rad).
MOUNTING_TOLERANCE_RAD = math.radians(1.0)


def settings_mount(pair: SensorPair, record: ImuRecord) -> SensorMount:
    """The sensor's frame (its messages', else the live default) on its point's link, as the settings mount it."""
    return SensorMount(topics.mount_link(pair.point), record.frame_id or topics.imu_frame(pair.sensor), pair.mounting)


def bag_mounting(pair: SensorPair, record: ImuRecord,
                 mounts: Mounts) -> tuple[SensorPair, SensorMount, str, str | None]:
    """``pair`` with the mounting of its frame on the bag's /tf_static, if the bag has one; the mount used; its
    source; a note when it disagrees with the settings' (the recording says how the robot was built: it wins)."""
    mount = mounts.get(record.frame_id)
    if mount is None:
        return pair, settings_mount(pair, record), "settings", None
    if isinstance(mount, UnusableMount):
        raise ReplayError(f"sensor {pair.sensor!r}: the bag's /tf_static transform {mount.parent} -> "
                          f"{mount.child}, its frame, is no rotation: {mount.reason}")
    note = None
    if mount.mounting.up_angle_to(pair.mounting) > MOUNTING_TOLERANCE_RAD:
        note = (f"{pair.sensor}: the bag's /tf_static mounts {record.frame_id} on {mount.parent} "
                f"{mount.mounting.describe()}, the settings say {pair.mounting.describe()}: the bag's is used")
    return dataclasses.replace(pair, mounting=mount.mounting), mount, f"/tf_static ({mount.parent})", note


def compare_pair(
    pair: SensorPair, record: ImuRecord, prediction: ModelSamples, origin_ns: int,
    comparator: Comparator, still_s: tuple[float, float] | None, gravity_mps2: float,
    mount: SensorMount | None = None, mounting_source: str = "settings", noise_stddev_mps2: float = 0.0,
) -> PairResult:
    """``pair``'s metrics over ``comparator``'s window; below ``noise_stddev_mps2`` (1 sigma, m/s²)
    the prediction's vibration gets no ratios (``compare.below_noise``), as live. ``mount``: the one
    :func:`bag_mounting` found (default: the settings')."""
    if pair.point not in prediction.imu_names:
        raise ReplayError(f"sensor {pair.sensor!r}: model point {pair.point!r} is not one of {prediction.imu_names}")
    if record.unusable:
        raise ReplayError(f"sensor {pair.sensor!r}: {record.unusable}")
    stamp_s = relative_s(record.stamp_ns, origin_ns)
    vibration = MeasuredVibration(pair.mounting, gravity_mps2, still_s)
    try:
        measured = Series(stamp_s, vibration(stamp_s, record.accel_mps2))
        predicted = Series(prediction.time_s, predicted_vibration(prediction.specific_force(pair.point), gravity_mps2))
        metrics = comparator.compare_pair(predicted, measured)
        buried = below_noise(metrics, noise_stddev_mps2)
        return PairResult(
            pair=pair,
            metrics=without_ratios(metrics) if buried else metrics,
            below_noise=buried,
            predicted=predicted,
            measured=measured,
            bias_mps2=vibration.bias_mps2(stamp_s, record.accel_mps2),
            skipped_messages=record.skipped,
            mount=mount or settings_mount(pair, record),
            mounting_source=mounting_source,
        )
    except HvtirError as exc:  # CompareError, or a setting these samples cannot take (a low-pass past their Nyquist)
        raise ReplayError(f"sensor {pair.sensor!r} on {pair.topic!r}: {exc}") from None


@dataclass(frozen=True)
class Landing:
    """What a bag holds for replay, read once: no open file, so it pickles (``identify``, fleet runs).

    Times are s after the first command (``origin_ns``); ``records`` holds every IMU
    topic read: the pairs' (``topic_of``) and the bag's live predictions (``live_of``).
    """

    bag: Path
    commands: CommandRecord
    records: dict[str, ImuRecord]
    topic_of: dict[str, str]  # sensor -> its Imu topic in the bag
    live_of: dict[str, str]  # sensor -> the topic of model_node's prediction of its point, if recorded
    mounts: Mounts  # sensor frame -> its mounting on the bag's /tf_static
    track: CommandTrack
    end_s: float  # the last IMU sample
    landing: Deceleration  # the deceleration in the commands
    cut: Cut | None = None
    notes: tuple[str, ...] = ()

    @property
    def origin_ns(self) -> int:
        return int(self.commands.stamp_ns[0])

    def record(self, pair: SensorPair) -> ImuRecord:
        return self.records[self.topic_of[pair.sensor]]


def skipped_chunk_notes(bag_path: Path, skipped: Sequence[SkippedChunk], lost: int | None,
                        origin_ns: int) -> tuple[str, ...]:
    """One note per damaged chunk left out, with the span of log time it held, and what it cost."""
    notes = tuple(f"{bag_path}: a damaged chunk was skipped, the chunks after it read: its messages, "
                  f"logged {(c.start_ns - origin_ns) / 1e9:.3f} to {(c.end_ns - origin_ns) / 1e9:.3f} s after "
                  f"the first command, are lost ({c.reason})" for c in skipped)
    if skipped and lost is not None:
        notes += (f"{bag_path}: {lost} messages lost with the {len(skipped)} damaged chunk(s)",)
    return notes


def read_landing(bag_path: str | Path, settings: ReplaySettings, config: ModelConfig,
                 progress: Progress | None = None) -> Landing:
    """The commands and every IMU topic ``settings`` compares, and the bag's live predictions of their points;
    commands past ``config``'s ``rotors.max_speed`` skipped and counted, as the live nodes refuse them."""
    progress = progress or SilentProgress()
    with BagReader(bag_path) as bag:
        progress.stage("reading bag", bag.message_count)
        topic_of = {pair.sensor: settings.resolved(pair.topic) for pair in settings.pairs}
        # a recording of the live suite also holds model_node's predictions: replay checks its own against them
        live_of = {pair.sensor: settings.resolved(topics.predicted_imu(pair.point)) for pair in settings.pairs}
        live_of = {sensor: topic for sensor, topic in live_of.items() if bag.has(topic, IMU)}
        records, commands = bag.read(
            sorted({*topic_of.values(), *live_of.values()}), settings.resolved(settings.command_topic),
            settings.joints, progress.update, config.rotors.max_speed,
        )
        mounts = bag.sensor_mounts()
        cut, skipped, lost = bag.cut, bag.skipped_chunks, bag.messages_lost
        alone = (f"its {bag.split_without_metadata} files in order" if bag.split_without_metadata
                 else "its storage file alone")
        ignored = (f"{bag_path}: its metadata.yaml is missing or unreadable: read {alone}",)
        notes: tuple[str, ...] = ignored if bag.metadata_ignored else ()
    origin_ns = int(commands.stamp_ns[0])
    notes += skipped_chunk_notes(Path(bag_path), skipped, lost, origin_ns)
    track = CommandTrack(relative_s(commands.stamp_ns, origin_ns), commands.speeds_rads, interpolation="hold")
    usable = [records[t] for t in topic_of.values() if not records[t].unusable]
    if not usable:  # every sensor dead: nothing to compare
        raise ReplayError("; ".join(dict.fromkeys(records[t].unusable for t in topic_of.values())))
    end_s = max(float(relative_s(record.stamp_ns[-1:], origin_ns)[0]) for record in usable)
    if not end_s > 0.0:
        raise ReplayError(f"{bag_path}: the IMU data ends before the first rotor command")
    _check_same_clock(Path(bag_path), commands.stamp_ns, [record.stamp_ns for record in usable])
    _check_span(Path(bag_path), settings.resolved(settings.command_topic), commands.stamp_ns, usable, end_s)
    return Landing(Path(bag_path), commands, records, topic_of, live_of, mounts, track, end_s,
                   deceleration(track.time_s, track.speeds_rads), cut, notes)


#: IMU data starting this long after the last rotor command (s) is on another clock than the commands
MAX_IMU_AFTER_COMMANDS_S = 60.0


def _check_same_clock(bag_path: Path, command_ns: IntArray, imu_ns: list[IntArray]) -> None:
    """Refuse commands and IMUs stamped on different clocks: the model would be stepped across the gap
    (stamps of 0 from an unstamped publisher against epoch IMU stamps: 54 years, until memory ran out)."""
    gap_s = (min(int(stamps[0]) for stamps in imu_ns if stamps.size) - int(command_ns[-1])) / NS_PER_S
    if gap_s > MAX_IMU_AFTER_COMMANDS_S:
        raise ReplayError(
            f"{bag_path}: the IMU data starts {gap_s:.0f} s after the last rotor command: the commands and the "
            f"IMUs are stamped on different clocks (an unstamped publisher leaves header.stamp at 0)")


#: Replay steps the model from the first rotor command to the last IMU sample, and keeps it all: an
#: hour at 1 kHz is a few GB.  Longer is a stamp off its clock (one command stamped 0 among epoch
#: stamps stepped the model for decades, until memory ran out), or more than one landing's bag.
MAX_SPAN_S = 3600.0


def _check_span(bag_path: Path, command_topic: str, command_ns: IntArray, imus: list[ImuRecord], end_s: float) -> None:
    """Refuse data spanning more than MAX_SPAN_S; where it would fit but for one gap in its stamps, name it."""
    if end_s <= MAX_SPAN_S:
        return
    spans = f"{bag_path}: its data spans {end_s:.0f} s from the first rotor command to the last IMU sample"
    streams = [(command_topic, command_ns), *((record.topic, record.stamp_ns) for record in imus)]
    gaps = [(int(np.max(np.diff(stamps))), topic, stamps) for topic, stamps in streams if stamps.size > 1]
    gap_ns, topic, stamps = max(gaps, key=lambda gap: gap[0])
    if end_s - gap_ns / NS_PER_S > MAX_SPAN_S:  # without its largest gap still too long: the recording is
        raise ReplayError(f"{spans}, more than replay steps the model through ({MAX_SPAN_S:.0f} s, from the first "
                          "command, whatever --window says): cut the landing out of the recording first")
    at = int(np.argmax(np.diff(stamps)))
    first, second = int(stamps[at]), int(stamps[at + 1])
    raise ReplayError(
        f"{spans}, more than replay steps the model through ({MAX_SPAN_S:.0f} s); {gap_ns / NS_PER_S:.0f} s of it is "
        f"one gap on {topic}, between its messages {at + 1} and {at + 2} (stamped {first} and {second} ns): a stamp "
        "off its clock (a header.stamp left at 0 is one)")


@dataclass(frozen=True)
class Windows:
    """Where the sensors' bias is taken (None: no bias removed) and the compared window, and how each was chosen."""

    still_s: tuple[float, float] | None
    still_kind: str
    window_s: tuple[float, float]
    window_kind: str


def windows(landing: Landing, settings: ReplaySettings) -> Windows:
    still, still_kind = _still(settings, landing.track, landing.end_s, landing.landing)
    window, window_kind = _window(settings, landing.end_s, still, landing.landing)
    return Windows(still, still_kind, window, window_kind)


@dataclass(frozen=True)
class Prediction:
    samples: ModelSamples
    model: VibrationModel  # after the last sample
    start: ModelCheckpoint  # the model where it started (the observer starts there too)


def predict(landing: Landing, config: ModelConfig, settings: ReplaySettings,
            progress: Progress | None = None) -> Prediction:
    """The model of ``config`` stepped over the landing's commands to its last IMU sample."""
    model = replay_model(config, settings, landing.track, landing.origin_ns)
    start = model.checkpoint()
    samples = run_model(model, settings, landing.track, landing.end_s, progress or SilentProgress())
    return Prediction(samples, model, start)


@dataclass(frozen=True)
class ComparedLanding:
    windows: Windows
    comparator: Comparator
    pairs: tuple[PairResult, ...]
    failures: tuple[PairFailure, ...]
    notes: tuple[str, ...]  # the bag's own notes and where its /tf_static overrode the settings


def compare_landing(landing: Landing, prediction: ModelSamples, config: ModelConfig, settings: ReplaySettings,
                    progress: Progress | None = None) -> ComparedLanding:
    """Every pair of ``settings`` compared over the landing's windows; ReplayError if none could be."""
    progress = progress or SilentProgress()
    chosen = windows(landing, settings)
    comparator = Comparator(window_s=chosen.window_s, max_lag_s=settings.max_lag_s, lowpass_hz=settings.lowpass_hz)
    progress.stage("comparing", len(settings.pairs))
    pairs, failures, notes = [], [], list(landing.notes)
    for done, pair in enumerate(settings.pairs, 1):
        record = landing.record(pair)
        try:
            pair, mount, source, note = bag_mounting(pair, record, landing.mounts)
            notes += [note] if note else []
            result = compare_pair(pair, record, prediction, landing.origin_ns, comparator, chosen.still_s,
                                  config.gravity, mount, source, settings.noise_stddev_mps2)
            if pair.sensor in landing.live_of:
                live_topic = landing.live_of[pair.sensor]
                live = live_check(live_topic, landing.records[live_topic], pair, prediction, landing.origin_ns)
                result = dataclasses.replace(result, live=live)
            pairs.append(result)
        except ReplayError as exc:  # one bad sensor must not hide the others' results
            failures.append(PairFailure(pair, str(exc)))
        progress.update(done)
    if not pairs:
        raise ReplayError("no sensor could be compared: " + "; ".join(f.reason for f in failures))
    return ComparedLanding(chosen, comparator, tuple(pairs), tuple(failures), tuple(notes))


def replay(
    bag_path: str | Path, config: ModelConfig, settings: ReplaySettings, progress: Progress | None = None,
) -> ReplayResult:
    """Read the bag, run the model on its commands, and compare every pair of ``settings``."""
    progress = progress or SilentProgress()
    landing = read_landing(bag_path, settings, config, progress)
    origin_ns = landing.origin_ns
    predicted = predict(landing, config, settings, progress)
    prediction = predicted.samples
    compared = compare_landing(landing, prediction, config, settings, progress)
    chosen, comparator, pairs = compared.windows, compared.comparator, compared.pairs
    observed = None
    if settings.observer:
        progress.stage("observer", 1)
        model = predicted.model
        model.restore(predicted.start)  # the observer starts where the prediction did
        observed = observe(model, settings.dlpf_cfg, [p.pair for p in pairs],
                           [landing.record(p.pair) for p in pairs], origin_ns, prediction, chosen.window_s)
        progress.update(1)
    progress.finish()
    return ReplayResult(landing.bag, origin_ns, chosen.window_s, prediction, landing.commands, pairs,
                        comparator, settings, compared.failures, chosen.window_kind, chosen.still_s, chosen.still_kind,
                        compared.notes, observed, landing.cut)

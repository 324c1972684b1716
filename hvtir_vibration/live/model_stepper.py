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

"""The model node's catch-up stepper: every grid sample up to "now", exactly once.

Each timer tick calls :meth:`ModelStepper.tick` with the node clock's time; the stepper
advances the model over every whole ``dt`` grid step up to that time and returns those
samples with their grid stamps.  A late tick returns more samples, an early one fewer, so
timer jitter neither loses nor duplicates any sample.  The grid is counted in integer
nanoseconds from an origin on a whole multiple of ``dt`` (so ``dt`` must be a whole
number of nanoseconds), never by adding floats.

Inputs (rotor commands, gripper contact) are queued and applied in order between grid
steps.  A command takes effect from the first grid sample after its header stamp, so
the prediction does not depend on when the executor got round to the message (lift
steps placed with a few ms of jitter shook the lab model's modes three times harder
than the same commands on time) and equals replay's of the same commands; an unstamped
command, or one stamped after its arrival (another machine's clock), counts from its
arrival.  One that arrives after the grid passed its stamp (up to ``max_rewind_s``
late) *rewinds* the model: it steps again from a checkpoint before the stamp with the
command in its place, so what follows is what an on-time command would give; the few
samples already published in between stay as they were (counted in ``rewound_inputs``).
Later still, it takes effect from the oldest checkpoint, the newer inputs after it, and is
counted in ``late_inputs``.  Before the first command the rotors
are held at hover speed.  A command older than the timeout is *stale*: the model keeps
holding it (rotor speeds do not drop to zero because a message is late) and the health
status says so.

Clock jumps: time going back (``ros2 bag play --loop``, a restarted ``/clock``) by more than
``MAX_HOLD_BACK_S`` restarts the model in steady hover at hover speed at the new time (less, a
clock stepped back, is waited for); time leaping forward by more
than ``max_catch_up_s`` (sim time starting, a bag started with an offset) restarts it in
steady state at the held command, instead of computing a leap's worth of samples.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from enum import Enum

import numpy as np

from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.conversions import NS_PER_S
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.live.health import FreshnessMonitor, Level, Status
from hvtir_vibration.model import CommandTrack, HeldSpeeds, ModelSamples, SpeedSchedule, VibrationModel
from hvtir_vibration.model.simulator import ModelCheckpoint


class Restart(Enum):
    START = "start"
    CLOCK_BACK = "clock jumped back"
    CLOCK_LEAP = "clock leapt forward"


@dataclass(frozen=True)
class StepBatch:
    """The grid samples of one tick; ``stamps_ns`` (K,) int64 are their ROS times."""

    stamps_ns: IntArray
    samples: ModelSamples
    restart: Restart | None = None
    #: (samples, engaged contact switches) of each run of the batch in one contact state, in order
    contact_runs: tuple[tuple[int, frozenset[str]], ...] = ()

    def __len__(self) -> int:
        return len(self.stamps_ns)


@dataclass(frozen=True)
class _Command:
    at_ns: int  # ROS time it takes effect from: its stamp, or its arrival
    speeds_rads: FloatArray


@dataclass(frozen=True)
class _Contact:
    at_ns: int  # its arrival
    gripper: str
    engaged: bool


@dataclass(frozen=True)
class _Checkpoint:
    """The model at the end of a tick, and how many inputs had been applied by then.

    An input at a checkpoint's own grid time may come before it (due in that tick) or after it
    (taken a tick later, or replayed): counted, a rewind replays exactly those after it. Told
    apart by their times, one on the grid time was never replayed: a gripper opening was lost
    for good on a clock in whole milliseconds (a review's finding).
    """

    grid_ns: int
    model: ModelCheckpoint
    held: HeldSpeeds
    applied: int  # inputs applied before it


#: Checkpoints a rewind keeps over a max_rewind_s of its replay, for the next one to start near.
CHECKPOINTS_PER_REWIND = 8
#: A clock going back this far or less (s) is stepped back (NTP), not sent back (a looped bag): the
#: grid waits for it instead of restarting; the comparator takes measured stamps alike.
MAX_HOLD_BACK_S = 1.0


def grid_step_ns(dt_s: float) -> int:
    """``dt_s`` as whole nanoseconds; refuses a dt that is not one."""
    step = round(dt_s * NS_PER_S)
    if step <= 0 or abs(step - dt_s * NS_PER_S) > 1e-6:
        raise ConfigError(f"dt must be a positive whole number of nanoseconds, got {dt_s!r} s")
    return step


def command_time_ns(stamp_ns: int, now_ns: int) -> int:
    """When a command stamped ``stamp_ns`` that arrived at ``now_ns`` takes effect (ROS time, ns):
    its stamp, or its arrival where it has none (0, as ``ros2 topic pub`` leaves it) or one in
    the future."""
    return int(stamp_ns) if 0 < stamp_ns <= now_ns else int(now_ns)


class ModelStepper:
    """Drives a :class:`VibrationModel` from a (possibly jittery, possibly jumping) clock."""

    def __init__(
        self, model: VibrationModel, *, command_timeout_s: float, max_catch_up_s: float = 1.0,
        max_rewind_s: float = 0.2,
    ):
        self.model = model
        self.max_rewind_ns = int(max_rewind_s * NS_PER_S)
        #: the model at the end of recent ticks, oldest first
        self._checkpoints: deque[_Checkpoint] = deque()
        #: (count, input) of the inputs applied since the oldest checkpoint, in the order applied
        self._applied: list[tuple[int, _Command | _Contact]] = []
        self._applied_count = 0
        #: late inputs stepped again from their stamps, and those too late for it (from the oldest checkpoint)
        self.rewound_inputs = 0
        self.late_inputs = 0
        self.dt_ns = grid_step_ns(model.dt)
        self.max_catch_up_ns = int(max_catch_up_s * NS_PER_S)
        #: a clock that goes back no further than this is waited for; further, the model restarts
        self.max_hold_back_ns = int(MAX_HOLD_BACK_S * NS_PER_S)
        self.commands = FreshnessMonitor(command_timeout_s)
        # the held command as the schedule the model steps with: made once per command, not per step
        self._held = HeldSpeeds(model.hover_speeds)
        self._pending: list[_Command | _Contact] = []
        self._origin_ns: int | None = None
        self._steps = 0
        self.restarts: dict[Restart, int] = dict.fromkeys(Restart, 0)
        self.published = 0

    # -- inputs ------------------------------------------------------------------------
    def on_command(self, now_ns: int, speeds_rads: FloatArray, stamp_ns: int = 0) -> None:
        """A validated rotor command (rad/s, ROTORS order) stamped ``stamp_ns`` (0: none) that arrived at ``now_ns``."""
        self.commands.mark(now_ns)
        self._pending.append(_Command(command_time_ns(stamp_ns, now_ns), np.asarray(speeds_rads, dtype=float)))

    def on_contact(self, now_ns: int, gripper: str, engaged: bool) -> None:
        self._pending.append(_Contact(int(now_ns), gripper, bool(engaged)))

    @property
    def held_speeds_rads(self) -> FloatArray:
        return self._held.speeds_rads.copy()

    @property
    def grid_ns(self) -> int | None:
        """ROS time (ns) of the model's latest grid sample; None before the first tick."""
        return None if self._origin_ns is None else self._origin_ns + self._steps * self.dt_ns

    # -- stepping ------------------------------------------------------------------------
    def tick(self, now_ns: int) -> StepBatch | None:
        """Every grid sample in (previous tick's grid time, ``now_ns``]; None if time has not started.

        A ROS clock reads 0 until ``/clock`` arrives under ``use_sim_time``: no sample then.
        """
        now_ns = int(now_ns)
        if now_ns <= 0:
            return None
        grid = self.grid_ns
        if grid is None:
            return self._restart(now_ns, Restart.START, self._apply_all_pending(now_ns))
        if grid - self.max_hold_back_ns <= now_ns < grid:
            # a clock stepped back a little (NTP, chrony): the grid waits for it to pass again.
            # Restarted, a 0.1 ms step dropped the landing's command, published a stamp twice and
            # cost the comparator its history of the landing (a review's finding)
            now_ns = grid
        if now_ns < grid:
            # the old clock's commands go; the contacts stay, in the order they came: each is a
            # latched state sent once, and a bag played in a loop sends its first right after /clock
            contacts = [e for e in self._pending if isinstance(e, _Contact)]
            self._pending.clear()
            self.commands.restart()
            for contact in contacts:
                self._apply(contact)
            return self._restart(now_ns, Restart.CLOCK_BACK, self.model.hover_speeds)
        if now_ns - grid > self.max_catch_up_ns:
            return self._restart(now_ns, Restart.CLOCK_LEAP, self._apply_all_pending(now_ns))
        due = [e for e in self._pending if e.at_ns <= now_ns]
        self._pending = [e for e in self._pending if e.at_ns > now_ns]
        late = [e for e in due if e.at_ns < grid]
        if late:
            self._rewind(late, grid)
        runs = self._step_through([e for e in due if e.at_ns >= grid], now_ns)
        samples = ModelSamples.concatenate([part for _, part in runs])
        self._keep_checkpoint()
        first = self._steps - len(samples) + 1
        assert self._origin_ns is not None  # grid_ns is not None
        stamps = self._origin_ns + (first + np.arange(len(samples), dtype=np.int64)) * self.dt_ns
        self.published += len(samples)
        contact_runs = tuple((len(part), engaged) for engaged, part in runs if len(part))
        return StepBatch(stamps, samples, contact_runs=contact_runs)

    def _step_through(self, events: list[_Command | _Contact],
                      t_ns: int) -> list[tuple[frozenset[str], ModelSamples]]:
        """Step to ``t_ns``, applying ``events`` (none later than it) in stamp order on the way: the
        samples of each run in one contact state, with that state.

        The commands between two contact switches are stepped in one call of the model, each
        taking over after the grid sample at or before its stamp: a call per command cost the
        observer's model five calls of ~0.1 ms in each of its 40 ms ticks.
        """
        parts: list[tuple[frozenset[str], ModelSamples]] = []
        commands: list[_Command] = []
        for event in sorted(events, key=lambda e: e.at_ns):
            if isinstance(event, _Command):
                commands.append(event)
                continue
            parts.append((self.model.engaged, self._advance_to(event.at_ns, commands)))
            commands = []
            self._apply(event)  # a contact changes the model's system: between two calls
        parts.append((self.model.engaged, self._advance_to(t_ns, commands)))
        return parts

    def _advance_to(self, t_ns: int, commands: list[_Command]) -> ModelSamples:
        """The grid samples up to ``t_ns``, with ``commands`` (in stamp order, none later) applied on the way."""
        steps = self._steps_to(t_ns)
        if commands:
            # a command counts from the grid sample after its stamp's: its time in the track sits
            # half a step past the grid sample at or before its stamp, clear of float rounding
            dt, start_s = self.model.dt, self.model.time_s
            after_s = [start_s + (self._steps_to(c.at_ns) + 0.5) * dt for c in commands]
            schedule: SpeedSchedule = CommandTrack(
                np.array([start_s, *after_s]), np.vstack([self._held.speeds_rads, *(c.speeds_rads for c in commands)]))
        else:
            schedule = self._held
        samples = self.model.advance(steps, schedule)
        self._steps += steps
        for command in commands:
            self._apply(command)
        return samples

    def _steps_to(self, t_ns: int) -> int:
        """Whole grid steps from the present sample to the one at or before ``t_ns`` (0 if none ahead)."""
        assert self._origin_ns is not None  # set by the first _restart, before any step
        return max(0, (t_ns - self._origin_ns) // self.dt_ns - self._steps)

    def _keep_checkpoint(self) -> None:
        grid = self.grid_ns
        assert grid is not None
        self._checkpoints.append(_Checkpoint(grid, self.model.checkpoint(), self._held, self._applied_count))
        while len(self._checkpoints) > 1 and self._checkpoints[1].grid_ns <= grid - self.max_rewind_ns:
            self._checkpoints.popleft()
        oldest = self._checkpoints[0].applied
        self._applied = [(n, e) for n, e in self._applied if n >= oldest]

    def _rewind(self, late: list[_Command | _Contact], grid_ns: int) -> None:
        """Step again from the latest checkpoint before the earliest late input, inputs in stamp order,
        keeping checkpoints on the way.

        An input older than every checkpoint takes effect from the oldest, the inputs newer than it
        after it: applied at once instead, it took every late input of its tick with it (a burst after
        a 300 ms network hiccup: none of its 19 placeable commands placed) and overrode newer commands
        with its stale speeds (a review's finding).  The checkpoints taken in stretches of the replay
        keep the next rewind as short: with the tick's alone, the oldest was never let go while late
        commands kept coming, and each one stepped again all the time since the first.
        """
        oldest_ns = self._checkpoints[0].grid_ns
        first = max(min(e.at_ns for e in late), oldest_ns)
        restored = [c for c in self._checkpoints if c.grid_ns <= first][-1]
        self.model.restore(restored.model)
        self._steps, self._held = restored.model.steps, restored.held
        while self._checkpoints and self._checkpoints[-1].grid_ns > restored.grid_ns:
            self._checkpoints.pop()  # they hold the old, wrong history
        # stable in stamp order: an input older than the restored checkpoint counts from it, before the newer
        replayed = sorted([e for n, e in self._applied if n >= restored.applied] + late, key=lambda e: e.at_ns)
        self._applied = [(n, e) for n, e in self._applied if n < restored.applied]
        stretch_ns = max(self.dt_ns, self.max_rewind_ns // CHECKPOINTS_PER_REWIND)
        until = restored.grid_ns + stretch_ns
        while until < grid_ns:
            due = [e for e in replayed if e.at_ns <= until]
            replayed = replayed[len(due):]
            self._step_through(due, until)
            self._keep_checkpoint()
            until += stretch_ns
        self._step_through(replayed, grid_ns)
        beyond = sum(e.at_ns < oldest_ns for e in late)
        self.rewound_inputs += len(late) - beyond
        self.late_inputs += beyond

    def _apply(self, event: _Command | _Contact) -> None:
        self._applied.append((self._applied_count, event))
        self._applied_count += 1
        if isinstance(event, _Command):
            self._held = HeldSpeeds(event.speeds_rads)
        else:
            self.model.set_contact(event.gripper, event.engaged)

    def _apply_all_pending(self, now_ns: int) -> FloatArray:
        """Apply every input that has arrived (there is no grid to place them on yet)."""
        due = sorted((e for e in self._pending if e.at_ns <= now_ns), key=lambda e: e.at_ns)
        self._pending = [e for e in self._pending if e.at_ns > now_ns]
        for event in due:
            self._apply(event)
        return self._held.speeds_rads

    def _restart(self, now_ns: int, reason: Restart, speeds_rads: FloatArray) -> StepBatch:
        """Steady state at ``speeds_rads`` on a grid whose origin is the grid point at or before now."""
        self._origin_ns = now_ns - now_ns % self.dt_ns
        self._steps = 0
        self._checkpoints.clear()
        self._applied = []
        self._held = HeldSpeeds(speeds_rads)
        # phases on ROS time: a second model on the same clock (the simulated robot) agrees
        self.model.reset(0.0, self._held.speeds_rads, phase_clock_s=self._origin_ns / NS_PER_S)
        self._keep_checkpoint()
        self.restarts[reason] += 1
        return StepBatch(np.empty(0, dtype=np.int64), self.model.advance(0, self._held), reason)

    # -- health --------------------------------------------------------------------------
    def command_status(self, now_ns: int, name: str) -> Status:
        """OK while commands are fresh; WARN when stale or none has arrived yet (held speeds shown)."""
        age = self.commands.age_s(now_ns)
        values = {
            "held speeds (rad/s)": " ".join(f"{w:.2f}" for w in self._held.speeds_rads),
            "command age (s)": "none" if age is None else age,
            "timeout (s)": self.commands.timeout_s,
            "commands received": self.commands.received,
        }
        if age is None:
            return Status(Level.WARN, name, "no rotor command yet: holding hover speed", values=values)
        if age > self.commands.timeout_s:
            return Status(Level.WARN, name, f"rotor command stale ({age:.2f} s old): holding it", values=values)
        return Status(Level.OK, name, "rotor commands fresh", values=values)

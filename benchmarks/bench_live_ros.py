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

"""The live suite on real rclpy: CPU, lost samples, delays and the comparator, beside rclpy's own floor.

Runs ``bringup --simulated`` (one process, ``--own-process NODE``: a node apart, or
``--separate``: each node as its own process) for ``--duration`` s including the landing the rotor profile plays, and
watches it from this process: a probe takes a predicted, a wrench and a measured stream
in bulk every 10 ms and reads each message's publish time (DDS's source timestamp) and
header stamp, the last /diagnostics of every node, and the comparator's landing summary.
With ``--record`` it also runs ``ros2 bag record`` on every predicted and measured topic,
counts the missing stamps in the recording and replays it with ``python -m
hvtir_vibration replay`` to compare replay's numbers with the live landing summary.
The baseline, measured in the same run: rclpy's cost of publishing an Imu object against
the same message as bytes, and of one executor round.  Synthetic: the sensors are
emulated chips measuring an offset model.

    python benchmarks/bench_live_ros.py [--duration 60] [--separate | --own-process NODE | --imu-process]
        [--record] [--no-probe]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

try:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import Imu
    from geometry_msgs.msg import WrenchStamped
    from std_msgs.msg import Float64MultiArray
except ImportError as exc:  # the ROS-free install: nothing to measure here
    print(f"bench_live_ros: needs rclpy (a sourced ROS 2 Jazzy): {exc}")
    sys.exit(0)

from hvtir_vibration import topics
from hvtir_vibration.live.bringup_plan import BringupOptions, NodePlan, plan, process_arguments
from hvtir_vibration.nodes.executor import SuiteExecutor
from hvtir_vibration.nodes.runtime import (
    DIAGNOSTICS_QOS, SENSOR_QOS, SUMMARY_QOS, PolledGroup, drop_qos_event_handlers, polled_subscription,
    take_with_info,
)

TICKS = os.sysconf("SC_CLK_TCK")
CONFIG = Path(__file__).resolve().parents[1] / "config"
PREDICTED = [topics.predicted_imu(p) for p in ("gripper_e", "gripper_f", "line_e", "line_f", "body")] + [
    topics.contact_wrench(g) for g in ("e", "f")]
MEASURED = [topics.measured_imu(s) for s in topics.MEASURED_SENSORS]
PROBED = [topics.predicted_imu("gripper_e"), topics.contact_wrench("e"), topics.measured_imu("gripper")]
#: s between the probe's takes: its DDS readers (SENSOR_QOS) hold 0.2 s of a 1 kHz stream
PROBE_PERIOD_S = 0.01


def cpu_s(pids: list[int]) -> float:
    total = 0.0
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / TICKS
        except (OSError, IndexError):
            pass
    return total


def machine_ticks() -> tuple[int, int, int]:
    """(busy, steal, total) clock ticks of every CPU since boot, from /proc/stat's first line."""
    fields = Path("/proc/stat").read_text().split()[1:9]
    user, nice, system, idle, iowait, irq, softirq, steal = (int(v) for v in fields)
    busy = user + nice + system + irq + softirq
    return busy, steal, busy + idle + iowait + steal


def children(pid: int) -> list[int]:
    """The processes ``pid`` started, and theirs (bringup's nodes with --own-process, imu_node's simulated robot)."""
    try:
        direct = [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []
    return [p for child in direct for p in (child, *children(child))]


def is_simulated_robot(pid: int) -> bool:
    try:
        return b"simulated_robot" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False


def suite_cpu_s(pid: int) -> float:
    """CPU of ``pid`` and of what it started, the simulated robot left out (it is silicon on a robot)."""
    return cpu_s([pid, *(c for c in children(pid) if not is_simulated_robot(c))])


def robot_cpu_s(pids: list[int]) -> dict[int, float]:
    return {c: cpu_s([c]) for pid in pids for c in children(pid) if is_simulated_robot(c)}


def rclpy_floor(node: Node, count: int = 20000) -> dict[str, float]:
    """µs per publish of an Imu object and of the same message as bytes (the baseline)."""
    from rclpy.serialization import serialize_message

    pub = node.create_publisher(Imu, "bench_floor/imu", SENSOR_QOS)
    msg = Imu()
    msg.header.frame_id = "gripper_imu_link"
    start = time.perf_counter()
    for i in range(count):
        msg.header.stamp.nanosec = i
        pub.publish(msg)
    object_us = (time.perf_counter() - start) / count * 1e6
    raw = serialize_message(msg)
    start = time.perf_counter()
    for _ in range(count):
        pub.publish(raw)
    bytes_us = (time.perf_counter() - start) / count * 1e6
    node.destroy_publisher(pub)
    return {"publish Imu object (us)": object_us, "publish bytes (us)": bytes_us}


def executor_round_us(node: Node, seconds: float = 2.0) -> float:
    """µs per spin_once of a single-threaded executor running one 1 kHz timer's callbacks."""
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    timer = node.create_timer(0.0, lambda: None)
    rounds, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        executor.spin_once(timeout_sec=0.0)
        rounds += 1
    node.destroy_timer(timer)
    executor.remove_node(node)
    executor.shutdown()
    return (time.perf_counter() - start) / rounds * 1e6


def idle_wakeup_us(nodes: list[Node], executor: SingleThreadedExecutor, seconds: float = 3.0) -> float:
    """CPU (µs, this process) per call of a 100 Hz timer doing nothing, ``executor`` spinning ``nodes``.

    That is the wake-ups a call takes: two with rclpy's round, which wakes again after every callback.
    """
    for node in nodes:
        executor.add_node(node)
    calls = [0]
    timer = nodes[0].create_timer(0.01, lambda: calls.__setitem__(0, calls[0] + 1))
    cpu, start = time.process_time(), time.monotonic()
    while time.monotonic() - start < seconds:
        executor.spin_once()
    per_call = (time.process_time() - cpu) / max(calls[0], 1) * 1e6
    nodes[0].destroy_timer(timer)
    for node in nodes:
        executor.remove_node(node)
    executor.shutdown()
    return per_call


def start(command: list[str], log: Path) -> subprocess.Popen:
    return subprocess.Popen(command, stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True)


def stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGINT)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)


def stamp_ns(raw: bytes) -> int:
    """Header stamp of a little-endian CDR message whose first field is a std_msgs/Header."""
    sec = int.from_bytes(raw[4:8], "little", signed=True)
    return sec * 1_000_000_000 + int.from_bytes(raw[8:12], "little")


def missing_stamps(unique_ns: np.ndarray) -> int:
    """Samples missing from a stream of sorted distinct stamps: the gaps over 1.5 of its median period.

    Counted from the gaps, not from the span over a nominal 1 ms: a chip's clock runs up to
    ±1 % off, and its stamps with it (the model's grid is exact either way).
    """
    gaps = np.diff(unique_ns)
    period = float(np.median(gaps))
    long = gaps[gaps > 1.5 * period]
    return int(np.sum(np.round(long / period) - 1))


def stream_figures(published: list[tuple[int, int]]) -> dict[str, float]:
    """Counts and delays of a stream's (publish time, header stamp) pairs (ns, system clock)."""
    arr = np.array(published, dtype=np.int64).reshape(-1, 2)
    if len(arr) < 2:
        return {"messages": float(len(arr))}
    stamps = np.sort(arr[:, 1])
    unique = np.unique(stamps)
    delay_ms = (arr[:, 0] - arr[:, 1]) / 1e6
    return {
        "messages": float(len(arr)), "missing": float(missing_stamps(unique)),
        "duplicate": float(len(stamps) - len(unique)),
        "delay p50 (ms)": float(np.percentile(delay_ms, 50)), "delay p99 (ms)": float(np.percentile(delay_ms, 99)),
        "delay max (ms)": float(delay_ms.max()),
    }


def recorded_stamps(bag: Path) -> dict[str, np.ndarray]:
    from rosbags.highlevel import AnyReader

    stamps: dict[str, list[int]] = {}
    with AnyReader([bag]) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic != topics.TF_STATIC:  # a TFMessage has no header of its own
                stamps.setdefault(connection.topic, []).append(stamp_ns(bytes(raw)))
    return {t: np.unique(np.array(s, dtype=np.int64)) for t, s in stamps.items()}


def separate_plan(args: argparse.Namespace) -> list[NodePlan]:
    """The nodes bringup --simulated starts, as the launch file runs them: each a process of its own."""
    options = BringupOptions(simulated=True, params_dir=args.params_dir, observer=not args.no_observer,
                             in_process=False)
    return list(plan(options).nodes)


def overlay_args(args: argparse.Namespace) -> list[str]:
    """The ROS arguments that give every node the --params-file overlays, after its own file."""
    return [item for path in args.params_file for item in ("--params-file", str(path))]


def run(args: argparse.Namespace, work: Path) -> dict:
    py = sys.executable
    recorder = None
    if args.record:  # first, so that it has every stamp from the suite's first on
        recorder = start(["ros2", "bag", "record", "-s", "mcap", "-o", str(work / "rec"),
                          "--qos-profile-overrides-path", str(CONFIG / "record_qos.yaml"),
                          topics.TF_STATIC, *(f"/{t}" for t in PREDICTED + MEASURED + [topics.ROTOR_COMMAND])],
                         work / "record.log")
        time.sleep(3.0)
    separate = separate_plan(args) if args.separate else []
    if separate:
        processes = [
            start([py, "-c", f"from hvtir_vibration.nodes.{n.name} import main; main()",
                   *process_arguments(n, overlay_args(args))],
                  work / f"{n.name}.log")
            for n in separate
        ]
    else:
        extra = ["--params-dir", str(args.params_dir)] if args.params_dir else []
        extra += ["--over-dds"] if args.over_dds else []
        extra += ["--no-observer"] if args.no_observer else []
        extra += ["--imu-process"] if args.imu_process else []
        extra += [f"--own-process={name}" for name in args.own_process]
        processes = [start([py, "-m", "hvtir_vibration", "bringup", "--simulated", *extra,
                            *(["--ros-args", *overlay_args(args)] if args.params_file else [])],
                           work / "bringup.log")]
    node = Node("bench_live_probe")
    # (publish time, header stamp) of every message on the probed streams, taken in bulk: one
    # callback per message cost this process a whole core of the VM's two, and the suite was
    # measured starved of it
    published: dict[str, list[tuple[int, int]]] = {t: [] for t in ([] if args.no_probe else PROBED)}
    polled = PolledGroup()
    probes = {t: polled_subscription(node, WrenchStamped if t.endswith("wrench") else Imu, t, polled)
              for t in published}

    def take_probed() -> None:
        for topic, subscription in probes.items():
            published[topic].extend((int(info["source_timestamp"]), stamp_ns(raw))
                                    for raw, info in take_with_info(subscription))

    node.create_timer(PROBE_PERIOD_S, take_probed)
    diagnostics: dict[str, dict[str, str]] = {}
    # (s since the suite started, samples lost) per sensor, from each report that counts more:
    # a start, a landing or the host's steal lose samples at different times
    losses: dict[str, list[tuple[float, int]]] = {s: [] for s in topics.MEASURED_SENSORS}
    suite_started = time.monotonic()

    def on_diagnostics(d: DiagnosticArray) -> None:
        for status in d.status:
            values = {kv.key: kv.value for kv in status.values}
            sensor = status.name.removeprefix("imu_node: ")
            if sensor in losses and "lost samples" in values:
                before = int(diagnostics.get(status.name, {}).get("lost samples", 0))
                if int(values["lost samples"]) > before:
                    losses[sensor].append((time.monotonic() - suite_started, int(values["lost samples"]) - before))
            diagnostics[status.name] = {"message": status.message, **values}

    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diagnostics, DIAGNOSTICS_QOS)
    landings: dict[str, dict[str, float]] = {}
    for sensor in topics.MEASURED_SENSORS:
        node.create_subscription(Float64MultiArray, topics.landing_metrics(sensor), lambda m, s=sensor: landings.update(
            {s: dict(zip(m.layout.dim[0].label.split(","), m.data))}), SUMMARY_QOS)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    warm_up_end = time.monotonic() + 1.5  # discovery; the landing starts 2 s after the suite
    while time.monotonic() < warm_up_end:
        executor.spin_once(timeout_sec=0.05)
    take_probed()
    for a in published.values():
        a.clear()
    pids = [p.pid for p in processes]
    # the simulated robot (imu_node's child) may start after the window does: its CPU then counts from 0
    robot0 = robot_cpu_s(pids)
    cpu0, wall0, probe0 = [suite_cpu_s(pid) for pid in pids], time.monotonic(), time.process_time()
    own0 = [cpu_s([pid]) for pid in pids]
    machine0 = machine_ticks()
    cores = os.cpu_count() or 1
    # the most steal in one pass of this loop (~50 ms), per CPU: how long the VM stood still at
    # once; one stop longer than a FIFO's span overflows it, whatever the suite does
    longest_stall_s, steal_before = 0.0, machine0[1]
    while time.monotonic() < wall0 + args.duration:
        executor.spin_once(timeout_sec=0.05)
        steal_now = machine_ticks()[1]
        longest_stall_s = max(longest_stall_s, (steal_now - steal_before) / TICKS / cores)
        steal_before = steal_now
    wall = time.monotonic() - wall0
    busy, steal, total = (b - a for a, b in zip(machine0, machine_ticks()))
    probe_cpu = (time.process_time() - probe0) / wall
    per_process = [(suite_cpu_s(pid) - c) / wall for pid, c in zip(pids, cpu0)]
    own = [(cpu_s([pid]) - c) / wall for pid, c in zip(pids, own0)]
    cpu = sum(per_process)
    robot_cpu = sum(c - robot0.get(pid, 0.0) for pid, c in robot_cpu_s(pids).items()) / wall
    if recorder is not None:
        stop(recorder)
    for p in processes:
        stop(p)
    executor.shutdown()
    node.destroy_node()
    names = [n.name for n in separate] if separate else ("bringup",)
    cpu_per_process = dict(zip(names, own))
    # the nodes bringup runs as processes of their own (--own-process), beside bringup's
    cpu_per_process.update({f"{n}'s children": t - o for n, t, o in zip(names, per_process, own) if t - o > 1e-3})
    report = {"cpu_cores": cpu, "cpu_per_process": cpu_per_process, "robot_cpu_cores": robot_cpu,
              "probe_cpu_cores": probe_cpu, "streams": {t: stream_figures(a) for t, a in published.items()},
              "diagnostics": diagnostics, "losses": losses, "landings": landings,
              # a virtual machine's CPUs run only while its host lets them: stolen time slows everything alike
              "machine": {"cores": cores, "busy_cores": cores * busy / max(total, 1),
                          "stolen_cores": cores * steal / max(total, 1), "longest_stall_s": longest_stall_s}}
    if recorder is not None:
        report["recording"] = record_check(work / "rec", landings, work)
    return report


def record_check(bag: Path, landings: dict[str, dict[str, float]], work: Path) -> dict:
    """Missing stamps per recorded stream, and replay of the recording against the live landing summary.

    Replay is given no options, as a user runs it: it finds the topics (fully qualified in the
    recording), the mountings (its /tf_static) and the still interval (the steady hover in the
    commands, as the live landing summary takes it) itself.
    """
    stamps = recorded_stamps(bag)
    missing = {t: missing_stamps(s) for t, s in stamps.items() if "imu" in t or "wrench" in t}
    out = work / "replay"
    replay = subprocess.run([sys.executable, "-m", "hvtir_vibration", "replay", str(bag), "--out", str(out),
                             "--overwrite", "--no-plots", "--no-bag"], capture_output=True, text=True)
    checked: dict = {"missing stamps": missing, "live": landings}
    if replay.returncode:  # a pair it could not compare (exit 2), or no report at all: say why
        checked["replay failed"] = replay.stderr.strip()
    if (out / "metrics.json").exists():
        checked["replay"] = json.loads((out / "metrics.json").read_text())
    return checked


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="s measured (the landing is in the first 6 s)")
    parser.add_argument("--separate", action="store_true", help="each node as its own process")
    parser.add_argument("--no-observer", action="store_true", help="bringup's --no-observer")
    parser.add_argument("--over-dds", action="store_true",
                        help="bringup's --over-dds: the comparator takes its streams over DDS, not in process")
    parser.add_argument("--own-process", action="append", default=[], metavar="NODE",
                        help="bringup's --own-process: NODE in a process of its own (its CPU counted as bringup's)")
    parser.add_argument("--imu-process", action="store_true", help="short for --own-process imu_node")
    parser.add_argument("--record", action="store_true", help="also ros2 bag record, then replay the recording")
    parser.add_argument("--no-probe", action="store_true",
                        help="no subscriber on the streams here (diagnostics and landing summaries only): "
                        "a recorder beside the suite as on a robot")
    parser.add_argument("--params-dir", type=Path, help="bringup's --params-dir (default: the shipped params)")
    parser.add_argument("--params-file", type=Path, action="append", default=[],
                        help="also this params file, after the nodes' own (e.g. config/params/low_rate.yaml)")
    parser.add_argument("--json", type=Path, help="write the figures here too")
    parser.add_argument("--keep", type=Path, help="keep the logs (and the recording) in this new folder")
    args = parser.parse_args()
    if args.record and shutil.which("ros2") is None:
        parser.error("--record needs the ros2 command (ros2 bag)")
    rclpy.init()
    floor_node = Node("bench_live_floor")
    floor = rclpy_floor(floor_node)
    floor["executor round, busy (us)"] = executor_round_us(floor_node)
    floor["executor wake-up CPU, 100 Hz idle timer (us)"] = idle_wakeup_us([floor_node], SingleThreadedExecutor())
    # bringup's five nodes bring 35 services to every wake-up of rclpy's executor; the suite's
    # executor waits on them once every SERVICE_WAIT_PERIOD_S, in its own round (nodes.executor),
    # which the nodes get as runtime.spin runs them: without rclpy's QoS-event handlers
    idle = [Node(f"bench_live_idle_{i}") for i in range(5)]
    floor["... five idle nodes, rclpy's executor (us)"] = idle_wakeup_us(idle, SingleThreadedExecutor())
    for node in idle:
        drop_qos_event_handlers(node)
    floor["... five idle nodes, the suite's executor (us)"] = idle_wakeup_us(idle, SuiteExecutor())
    for node in [floor_node, *idle]:
        node.destroy_node()
    if args.keep is not None:
        args.keep.mkdir(parents=True, exist_ok=True)
        report = run(args, args.keep)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            report = run(args, Path(tmp))
    rclpy.try_shutdown()
    report["rclpy floor"] = floor
    print_report(report, args)
    if args.json:
        args.json.write_text(json.dumps(report, indent=1, default=str))


def _value(diag: dict[str, dict[str, str]], name: str, key: str) -> str:
    return diag.get(name, {}).get(key, "?")


def _number(diag: dict[str, dict[str, str]], name: str, key: str) -> float:
    """A diagnostics value as a number; NaN if it is missing or is not one."""
    try:
        return float(diag.get(name, {}).get(key, "nan"))
    except ValueError:
        return float("nan")


def _fifo_headroom(status: dict) -> str:
    """How full the polls found the sensor's FIFO, and what the fullest left before an overflow."""
    try:
        p99, worst = float(status["FIFO fill at read p99 (%)"]), float(status["FIFO fill at read max (%)"])
        ever, span_ms = float(status["FIFO fill at read max since start (%)"]), float(status["FIFO span (ms)"])
    except (KeyError, ValueError):
        return "FIFO fill not reported"
    return (f"FIFO fill at read p99 {p99:.0f} %, max {worst:.0f} % (last period), max since start {ever:.0f} %: "
            f"{(1 - worst / 100) * span_ms:.0f} of its {span_ms:.0f} ms left at the fullest read of the period")


def print_report(report: dict, args: argparse.Namespace) -> None:
    flags = "".join(f" {f}" for f, on in (("--over-dds", args.over_dds), ("--no-observer", args.no_observer),
                                          ("--imu-process", args.imu_process)) if on)
    flags += "".join(f" --own-process {name}" for name in args.own_process)
    files = "".join(f" --params-file {path}" for path in args.params_file)
    mode = f"separate processes{files}" if args.separate else f"one process (bringup{flags}{files})"
    print(f"bringup --simulated, {mode}, {args.duration:g} s incl. the landing, synthetic (emulated chips)")
    floor = report["rclpy floor"]
    print("rclpy floor (baseline, this run): " + ", ".join(f"{k} {v:.1f}" for k, v in floor.items()))
    print(f"CPU of the suite: {report['cpu_cores']:.3f} cores ("
          + ", ".join(f"{n} {c:.3f}" for n, c in report["cpu_per_process"].items()) + ")")
    print(f"  besides: the simulated robot, emulated chips and their model in imu_node's child process (silicon on a"
          f" robot): {report['robot_cpu_cores']:.3f} cores")
    machine = report["machine"]
    print(f"the machine meanwhile: {machine['busy_cores']:.2f} of its {machine['cores']} cores busy, "
          f"{machine['stolen_cores']:.2f} taken by the hypervisor (steal: the VM's CPUs stood still that long), "
          f"at most {machine['longest_stall_s'] * 1e3:.0f} ms at once (in one ~50 ms pass of the bench's loop)")
    if report["streams"]:
        print(f"the streams as a probe in another process takes them (delay: publish - stamp, the publish time "
              f"DDS's source timestamp; the probe's CPU {report['probe_cpu_cores']:.3f} cores):")
        print(f"{'stream':34} {'msgs':>7} {'missing':>7} {'dup':>4} {'p50 ms':>7} {'p99 ms':>7} {'max ms':>7}")
    for topic, f in report["streams"].items():
        print(f"{topic:34} {f.get('messages', 0):7.0f} {f.get('missing', 0):7.0f} {f.get('duplicate', 0):4.0f} "
              f"{f.get('delay p50 (ms)', np.nan):7.2f} {f.get('delay p99 (ms)', np.nan):7.2f} "
              f"{f.get('delay max (ms)', np.nan):7.2f}")
    d = report["diagnostics"]
    for sensor in topics.MEASURED_SENSORS:
        when = ", ".join(f"{n} at {t:.0f} s" for t, n in report["losses"][sensor])
        print(f"imu_node {sensor}: lost samples {_value(d, f'imu_node: {sensor}', 'lost samples')}"
              f"{f' ({when} after the suite started)' if when else ''}; "
              f"{_fifo_headroom(d.get(f'imu_node: {sensor}', {}))}; "
              f"comparator: paired share {_value(d, f'comparator_node: {sensor}', 'paired share')}, "
              f"timed out {_value(d, f'comparator_node: {sensor}', 'timed out')}")
    buses = sorted(name for name in d if name.startswith("imu_node: i2c-"))
    print("imu_node's bus readers (last diagnostics period): " + ("; ".join(
        f"{name.split(': ')[1]} {_number(d, name, 'rounds (Hz)'):.0f} rounds a second (period "
        f"{_number(d, name, 'period (s)') * 1e3:.0f} ms), round time p50 {_number(d, name, 'round time p50 (ms)'):.1f}"
        f" max {_number(d, name, 'round time max (ms)'):.1f} ms, "
        f"{_value(d, name, 'polls started late (the round before outlasted the period)')} started late"
        for name in buses) or "none reported"))
    print(f"model_node: {_value(d, 'model_node: stepping', 'message')}, "
          f"max tick cost {_value(d, 'model_node: stepping', 'max tick cost (s)')} s, "
          f"commands rewound {_value(d, 'model_node: stepping', 'late commands rewound')}")
    ages = [("model_node", d.get("model_node: stepping", {}))] + [
        (f"imu_node {s}", d.get(f"imu_node: {s}", {})) for s in topics.MEASURED_SENSORS]
    print("sample age at publish, as the nodes see it (last diagnostics period, ms): " + "; ".join(
        f"{name} p50 {float(v.get('sample age at publish p50 (ms)', 'nan')):.2f} "
        f"p99 {float(v.get('sample age at publish p99 (ms)', 'nan')):.2f} "
        f"max {float(v.get('sample age at publish max (ms)', 'nan')):.2f}" for name, v in ages))
    if "observer_node: contact force" in d:
        ticks = float(_value(d, "observer_node: contact force", "CPU of its ticks (cores)"))
        print(f"observer_node: its ticks {ticks:.3f} cores; " + "; ".join(
                  f"{s} NIS {float(_value(d, f'observer_node: {s}', 'NIS mean')):.2f} "
                  f"(band {float(_value(d, f'observer_node: {s}', 'NIS band low')):.2f}-"
                  f"{float(_value(d, f'observer_node: {s}', 'NIS band high')):.2f}), "
                  f"missing {_value(d, f'observer_node: {s}', 'missing samples')}, "
                  f"late {_value(d, f'observer_node: {s}', 'late samples dropped')}" for s in topics.MEASURED_SENSORS))
    for sensor, m in report["landings"].items():
        keys = ("landing.max_ratio", "landing.iqr_ratio", "landing.rmse", "landing.pearson_r", "landing.lag_s")
        print(f"landing summary {sensor}: " + ", ".join(f"{k.split('.')[1]} {m[k]:.4g}" for k in keys))
    if "recording" in report:
        rec = report["recording"]
        missing = sorted(rec["missing stamps"].items())
        print("ros2 bag record, missing stamps: " + ", ".join(f"{t} {n}" for t, n in missing))
        if "replay failed" in rec:
            print(f"replay of the recording failed: {rec['replay failed']}")
        if "replay" not in rec:
            return
        replayed = {sensor: p["metrics"] for sensor, p in rec["replay"]["pairs"].items()}
        print("replay of the recording vs the live landing summary (relative difference):")
        for sensor, live in rec["live"].items():
            r = replayed.get(sensor)
            if r is None:
                continue
            print(f"  {sensor:8} " + ", ".join(
                f"{k} {r[k]:.4g}/{live[f'landing.{k}']:.4g} ({r[k] / live[f'landing.{k}'] - 1:+.2%})"
                for k in ("max_pred", "max_meas", "iqr_pred", "iqr_meas", "rmse", "pearson_r")))
            print(f"  {'':8} max_ratio {r['max_ratio']:+.2%}/{live['landing.max_ratio']:+.2%}, "
                  f"iqr_ratio {r['iqr_ratio']:+.2%}/{live['landing.iqr_ratio']:+.2%}")


if __name__ == "__main__":
    main()

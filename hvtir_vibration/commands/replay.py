"""``replay BAG``: the model on a landing bag's rotor commands, compared with its IMUs.

Writes report.txt, metrics.json, metrics.csv, a result bag (mcap) and, with the ``plot``
extra, PNG figures into ``--out``.  A folder of bags or a glob is a fleet run instead
(``replay_fleet``: a report across the bags, in this process or on Dask).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hvtir_vibration.commands import replay_fleet
from hvtir_vibration.paths import shipped_config

DEFAULT_CONFIG = "hvtir_lab.yaml"
RESULT_BAG = "result_bag"


def _assignment(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name or not value:
        raise argparse.ArgumentTypeError(f"expected SENSOR=VALUE, got {text!r}")
    return name, value


def _dlpf(text: str) -> int | None:
    if text.lower() == "none":
        return None
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 0..6 or none, got {text!r}") from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path,
                        help="rosbag2 bag: a directory, or a .mcap or .db3 file; or a folder of bags or a quoted glob "
                             "(a fleet run)")
    parser.add_argument("--config", type=Path, default=shipped_config(DEFAULT_CONFIG),
                        help="model config YAML (default: the shipped %(default)s)")
    parser.add_argument("--settings", type=Path, default=shipped_config("replay.yaml"),
                        help="replay settings YAML: topics, pairs, mountings, windows (default: %(default)s)")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="output directory (default: ./replay_<bag name>)")
    parser.add_argument("--overwrite", action="store_true", help="replace the result bag of an earlier run in --out")
    parser.add_argument("--command-topic", metavar="TOPIC", help="rotor command topic (sensor_msgs/JointState)")
    parser.add_argument("--no-observer", action="store_true",
                        help="leave out the contact force observer's estimate (report, result bag, figure)")
    parser.add_argument("--namespace", metavar="NS",
                        help="the robot's ROS namespace (--ros-args -r __ns:=NS): relative topics resolve in it")
    parser.add_argument("--imu", type=_assignment, action="append", default=[], metavar="SENSOR=TOPIC",
                        help="Imu topic of a measured sensor (repeatable)")
    parser.add_argument("--pair", type=_assignment, action="append", default=[], metavar="SENSOR=POINT",
                        help="model point a sensor is compared with, e.g. gripper=gripper_f (repeatable)")
    parser.add_argument("--mount", type=_assignment, action="append", default=[], metavar="SENSOR=UP",
                        help="sensor axis pointing up, e.g. line_e=-x (repeatable)")
    parser.add_argument("--dt", type=float, metavar="S", help="model step, s")
    parser.add_argument("--dlpf", type=_dlpf, default=argparse.SUPPRESS, metavar="CFG",
                        help="DLPF_CFG applied to the model's virtual IMUs, 0..6 or none")
    parser.add_argument("--still", type=float, nargs=2, metavar=("T0", "T1"),
                        help="interval (s after the first command) in which the sensors' mean vibration is 0")
    parser.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"), help="compared window, s")
    parser.add_argument("--max-lag", type=float, metavar="S", help="search the best lag within +-S seconds")
    parser.add_argument("--lowpass", type=float, metavar="HZ", help="extra low-pass on both signals, Hz")
    parser.add_argument("--no-plots", action="store_true", help="do not draw figures")
    parser.add_argument("--no-bag", action="store_true", help="do not write the result bag")
    replay_fleet.add_engine_arguments(parser)


def _settings(args: argparse.Namespace):  # noqa: ANN202 - ReplaySettings
    import dataclasses

    from hvtir_vibration.mounting import Mounting
    from hvtir_vibration.replay.settings import load_settings

    settings = load_settings(args.settings)
    changes = {
        "command_topic": args.command_topic,
        "namespace": args.namespace,
        "dt_s": args.dt,
        "still_interval_s": tuple(args.still) if args.still else None,
        "window_s": tuple(args.window) if args.window else None,
        "max_lag_s": args.max_lag,
        "lowpass_hz": args.lowpass,
    }
    settings = dataclasses.replace(settings, **{k: v for k, v in changes.items() if v is not None})
    if hasattr(args, "dlpf"):
        settings = dataclasses.replace(settings, dlpf_cfg=args.dlpf)
    if args.no_observer:
        settings = dataclasses.replace(settings, observer=False)
    for sensor, topic in args.imu:
        settings = settings.with_pair(sensor, topic=topic)
    for sensor, point in args.pair:
        settings = settings.with_pair(sensor, point=point)
    for sensor, up in args.mount:
        settings = settings.with_pair(sensor, mounting=Mounting.up_axis(up))
    return settings


def run(args: argparse.Namespace) -> int:
    import shutil

    from hvtir_vibration.fleet.discovery import find_bags
    from hvtir_vibration.model import load_config
    from hvtir_vibration.replay.errors import ReplayError
    from hvtir_vibration.replay.progress import progress_for
    from hvtir_vibration.replay.report import text_report, write_reports
    from hvtir_vibration.replay.run import replay

    config = load_config(args.config)
    settings = _settings(args)
    found = find_bags(args.bag)
    if found.fleet or args.workers or args.scheduler:
        return replay_fleet.run(args, found.bags, config, settings)
    out_dir = args.out or Path(f"replay_{args.bag.resolve().name}")
    result_bag = out_dir / RESULT_BAG
    if not args.no_bag and result_bag.exists() and not args.overwrite:
        raise ReplayError(f"{result_bag} exists from an earlier run; pass --overwrite or another --out")
    result = replay(args.bag, config, settings, progress_for())
    text = text_report(result, args.config)
    print(text)
    written = write_reports(result, out_dir, text)
    if not args.no_bag:
        from hvtir_vibration.replay.resultbag import write_result_bag

        if result_bag.exists():
            shutil.rmtree(result_bag)
        write_result_bag(result_bag, result)
        written.append(result_bag)
    if not args.no_plots:
        from hvtir_vibration.replay.plots import plots_available, write_plots

        if plots_available():
            written += write_plots(result, out_dir)
        else:
            print('plots skipped: matplotlib is not installed (pip install "hvtir_vibration[plot]")')
    print("wrote " + ", ".join(str(p) for p in written))
    for failure in result.failures:
        print(f"error: {failure.reason}", file=sys.stderr)
    return 2 if result.failures else 0

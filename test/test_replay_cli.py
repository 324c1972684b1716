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

"""``python -m hvtir_vibration replay``: outputs, and one clear message (exit 2) per bad input."""
from __future__ import annotations

import csv
import json
import resource
import shutil
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from hvtir_vibration import conversions, qos, topics
from hvtir_vibration.cli import main
from hvtir_vibration.messages import (
    IMU,
    JOINT_STATE,
    TEMPERATURE,
    TF_MESSAGE,
    rosbags_types,
    typestore,
)
from hvtir_vibration.live.pairing import metric_labels
from hvtir_vibration.mounting import Mounting
from hvtir_vibration.replay.bagio import BagReader, BagWriter
from hvtir_vibration.replay.samplebag import SampleBagRecipe, write_sample_bag

if TYPE_CHECKING:
    from rosbags.rosbag2.enums import CompressionMode

TYPES = rosbags_types()
STORE = typestore()
#: The mountings of config/replay.yaml.
MOUNTED_UP = {"gripper": "+z", "line_e": "-x", "line_f": "+y"}
SENSORS = tuple(MOUNTED_UP)
RECIPE = SampleBagRecipe(extra_hover_s=1.0, landing_hold_s=0.1, landing_ramp_s=0.2, landing_stopped_s=0.1)


@pytest.fixture(scope="module")
def sample_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("sample") / "bag"
    write_sample_bag(path, RECIPE, Path(__file__).resolve().parent.parent / "config" / "hvtir_lab.yaml")
    return path


def hand_bag(path: Path, *, imu_stamps_s: Sequence[float] | None = None, nan_at: Collection[int] = (),
             spike_at: Collection[int] = (),
             imu_type: str = IMU, command_stamps_s: Sequence[float] | None = None,
             command_speeds_rads: Sequence[float] | None = None, dead: Collection[str] = (),
             other_transforms: dict[str, tuple[float, float, float, float]] | None = None,
             frames: dict[str, str] | None = None, every: dict[str, int] | None = None) -> Path:
    """Commands at 100 Hz (each rotor at ``command_speeds_rads``, default hover) and three nearly still
    IMUs at 1 kHz over 1.5 s, with the defects asked for (``dead``: sensors whose every reading is NaN;
    ``other_transforms``: child frame -> quaternion on base_link, after the sensors' on /tf_static;
    ``frames``: sensor -> its frame_id, for those not in the live default; ``spike_at``: messages
    reading 1e300 m/s^2; ``every``: sensor -> n, only every n-th of its readings a number, NaN between)."""
    frame = {s: (frames or {}).get(s, topics.imu_frame(s)) for s in SENSORS}
    imu_stamps_s = np.arange(1, 1500) * 1e-3 if imu_stamps_s is None else np.asarray(imu_stamps_s)
    command_stamps_s = np.arange(151) * 1e-2 if command_stamps_s is None else np.asarray(command_stamps_s)
    speeds = np.full(len(command_stamps_s), 174.4) if command_speeds_rads is None else command_speeds_rads
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as bag:
        # the mountings, as imu_node latches them
        tf = bag.add_connection(topics.TF_STATIC, TF_MESSAGE, typestore=STORE)
        mounts = [conversions.SensorMount(topics.mount_link(topics.DEFAULT_PAIRS[s]), frame[s],
                                          Mounting.up_axis(up)) for s, up in MOUNTED_UP.items()]
        transforms = conversions.static_transforms(TYPES, 10**12, mounts)
        for child, (x, y, z, w) in (other_transforms or {}).items():
            transforms.transforms.append(TYPES.TransformStamped(
                header=conversions.header(TYPES, 10**12, "base_link"), child_frame_id=child,
                transform=TYPES.Transform(translation=TYPES.Vector3(x=0.0, y=0.0, z=0.0),
                                          rotation=TYPES.Quaternion(x=x, y=y, z=z, w=w))))
        bag.write(tf, 10**12 - 1, STORE.serialize_cdr(transforms, TF_MESSAGE))
        cmd = bag.add_connection(topics.ROTOR_COMMAND, JOINT_STATE, typestore=STORE)
        # Log times increase as a recorder's receive times do; the header stamps are as asked.
        for k, (t, speed) in enumerate(zip(command_stamps_s, speeds)):
            ns = 10**12 + conversions.seconds_to_ns(t)
            msg = conversions.joint_state(TYPES, ns, topics.ROTOR_JOINTS, [speed] * 4)
            bag.write(cmd, 10**12 + k * 10**7, STORE.serialize_cdr(msg, JOINT_STATE))
        for sensor in SENSORS:
            conn = bag.add_connection(topics.measured_imu(sensor), imu_type, typestore=STORE)
            for k, t in enumerate(imu_stamps_s):
                ns = 10**12 + conversions.seconds_to_ns(t)
                world = ([np.nan, 0.0, 9.81] if k in nan_at or sensor in dead or k % (every or {}).get(sensor, 1)
                         else [1e300, 0.0, 9.81] if k in spike_at  # a flipped exponent bit
                         else [0.0, 0.0, 9.81 + 0.01 * np.sin(170 * t)])
                accel = Mounting.up_axis(MOUNTED_UP[sensor]).to_sensor(np.array(world))
                if imu_type == IMU:
                    msg = conversions.imu(TYPES, ns, frame[sensor], accel)
                else:
                    msg = conversions.temperature(TYPES, ns, frame[sensor], 25.0)
                bag.write(conn, 10**12 + k * 10**6, STORE.serialize_cdr(msg, imu_type))
    return path


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(["replay", *args, "--no-plots"])
    out, err = capsys.readouterr()
    return code, out, err


def test_replay_writes_report_json_csv_and_result_bag(sample_bag: Path, tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_cli([str(sample_bag), "--out", str(tmp_path / "out")], capsys)
    assert (code, err) == (0, "")
    assert "max ratio" in out and "IQR ratio" in out and "gripper ~ gripper_e" in out
    report = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert set(report["pairs"]) == set(SENSORS)
    assert report["pairs"]["gripper"]["metrics"]["lag_s"] == pytest.approx(0.003, abs=5e-4)
    assert (tmp_path / "out" / "metrics.csv").read_text().count("\n") == 1 + len(SENSORS)
    with BagReader(tmp_path / "out" / "result_bag") as bag:
        assert bag.topics[topics.predicted_imu("gripper_e")] == IMU
        assert bag.topics[topics.landing_metrics("line_f")] == "std_msgs/msg/Float64MultiArray"
        assert topics.contact_wrench("e") in bag.topics and topics.DIAGNOSTICS in bag.topics
    # frames and axes as model_node publishes them: line_e's sensor is mounted with -x up
    first = {}
    with Reader(tmp_path / "out" / "result_bag") as reader:
        for connection, _, raw in reader.messages():
            first.setdefault(connection.topic, STORE.deserialize_cdr(raw, connection.msgtype))
    line_e = first[topics.predicted_imu("line_e")]
    assert line_e.header.frame_id == topics.imu_frame("line_e")
    assert line_e.linear_acceleration.x == pytest.approx(-9.81, abs=0.5) and line_e.linear_acceleration.z == 0.0
    assert first[topics.predicted_imu("gripper_e")].header.frame_id == topics.imu_frame("gripper")
    assert first[topics.contact_wrench("f")].header.frame_id == topics.contact_frame("f")
    # the mountings it rotated by, as imu_node latches them: the bag alone tells where each frame is
    mounts = conversions.sensor_mounts(first[topics.TF_STATIC])
    np.testing.assert_allclose(mounts[topics.imu_frame("line_e")].mounting.up_in_sensor, [-1.0, 0.0, 0.0], atol=1e-12)
    assert mounts[topics.imu_frame("line_e")].parent == topics.mount_link("line_e")
    # the landing's summary as the comparator publishes one: its labels, the window as landing.*
    summary = first[topics.landing_metrics("gripper")]
    values = dict(zip(summary.layout.dim[0].label.split(","), summary.data))
    assert list(values) == list(metric_labels()) and np.isnan(values["sliding.rmse"])
    assert values["landing.lag_s"] == pytest.approx(report["pairs"]["gripper"]["metrics"]["lag_s"])
    code, _, err = run_cli([str(sample_bag), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and "--overwrite" in err
    assert run_cli([str(sample_bag), "--out", str(tmp_path / "out"), "--overwrite"], capsys)[0] == 0


def test_the_result_bag_keeps_the_recordings_own_frames(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A robot whose sensor frames are not the live defaults: the predictions were stamped with the
    defaults, beside a /tf_static that mounted frames its recording does not have."""
    frames = {"line_e": "imu_left_optical", "gripper": "imu_gripper"}
    bag = hand_bag(tmp_path / "robot", frames=frames)
    code, _, err = run_cli([str(bag), "--out", str(tmp_path / "out"), "--no-observer"], capsys)
    assert (code, err) == (0, "")
    first = {}
    with Reader(tmp_path / "out" / "result_bag") as reader:
        for connection, _, raw in reader.messages():
            first.setdefault(connection.topic, STORE.deserialize_cdr(raw, connection.msgtype))
    assert first[topics.predicted_imu("line_e")].header.frame_id == "imu_left_optical"
    assert first[topics.predicted_imu("gripper_e")].header.frame_id == "imu_gripper"
    assert first[topics.predicted_imu("line_f")].header.frame_id == topics.imu_frame("line_f")
    mounts = conversions.sensor_mounts(first[topics.TF_STATIC])
    assert set(mounts) == {"imu_left_optical", "imu_gripper", topics.imu_frame("line_f")}
    left = mounts["imu_left_optical"]
    assert isinstance(left, conversions.SensorMount) and left.parent == topics.mount_link("line_e")
    np.testing.assert_allclose(left.mounting.up_in_sensor, [-1.0, 0.0, 0.0], atol=1e-12)


def test_an_earlier_runs_result_bag_and_figures_are_not_left_beside_new_reports(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """With --no-bag (or --no-plots) the last run's result bag (figures) stayed beside the new
    reports, its metrics another window's; a file where the result bag goes gave a traceback."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "result_bag").write_text("not a bag")
    (out / "qq_gripper.png").write_bytes(b"an earlier figure")
    quick = [str(sample_bag), "--out", str(out), "--no-observer", "--no-bag", "--no-plots"]
    code, _, err = run_cli(quick, capsys)
    assert code == 2 and err.count("\n") == 1 and "qq_gripper.png, result_bag" in err and "--overwrite" in err
    assert (out / "result_bag").exists() and not (out / "report.txt").exists()  # nothing touched
    assert run_cli([*quick, "--overwrite"], capsys)[0] == 0
    assert not (out / "result_bag").exists() and not (out / "qq_gripper.png").exists()
    assert (out / "report.txt").is_file()
    # a run that draws figures, but not all the earlier run's (no observer: no contact_force.png)
    (out / "contact_force.png").write_bytes(b"an earlier figure")
    with_figures = [str(sample_bag), "--out", str(out), "--no-observer", "--no-bag"]
    code, _, err = run_cli(with_figures, capsys)
    assert code == 2 and "contact_force.png" in err


def test_a_transform_that_is_no_rotation_matters_only_on_a_sensors_frame(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A robot's /tf_static holds its cameras' frames too: a zero quaternion there, or one written
    with two decimals (which tf2 takes), refused the whole bag."""
    quick = ["--no-bag", "--no-observer", "--window", "0.2", "1.4"]
    others = {"camera_link": (0.0, 0.0, 0.0, 0.0), "arm_link": (0.0, 0.0, 0.70, 0.71)}
    bag = hand_bag(tmp_path / "robot", other_transforms=others)
    code, _, err = run_cli([str(bag), "--out", str(tmp_path / "out"), *quick], capsys)
    assert code == 0, err
    on_line_e = {topics.imu_frame("line_e"): (0.0, 0.0, 0.0, 0.0)}  # after its own: the latest wins
    bag = hand_bag(tmp_path / "bad", other_transforms=on_line_e)
    code, _, err = run_cli([str(bag), "--out", str(tmp_path / "out2"), *quick], capsys)
    assert code == 2 and "sensor 'line_e': the bag's /tf_static transform base_link -> line_e_imu_link" in err
    assert "sensor 'gripper'" not in err  # the others compared


@pytest.mark.parametrize("at_open", [False, True], ids=["while writing", "at the bag's opening"])
def test_a_result_bag_that_cannot_be_written_keeps_the_earlier_one(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
        at_open: bool) -> None:
    """A disk that filled up while the result bag was written: the earlier run's bag had been
    removed first, a cut bag stood in its place, and the run ended in a traceback.  At the bag's
    opening the writer says it as a BagError, which left the partial bag behind."""
    from hvtir_vibration.replay import resultbag
    from hvtir_vibration.replay.errors import BagError

    out = tmp_path / "out"
    quick = [str(sample_bag), "--out", str(out), "--no-observer"]
    assert run_cli(quick, capsys)[0] == 0
    earlier = sorted(p.name for p in (out / "result_bag").iterdir())

    def disk_full(path: Path, result: object) -> None:
        path.mkdir()
        (path / "result_bag.mcap").write_bytes(b"cut")
        if at_open:
            raise BagError(f"cannot write bag {path}: [Errno 28] No space left on device")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(resultbag, "write_result_bag", disk_full)
    code, _, err = run_cli([*quick, "--overwrite"], capsys)
    assert code == 2 and err.count("\n") == 1 and "No space left on device" in err
    assert sorted(p.name for p in (out / "result_bag").iterdir()) == earlier  # the earlier bag, whole
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []  # no partial bag left


def test_reports_that_cannot_be_written_keep_the_earlier_run_whole(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """On a full disk the reports were written one by one in place, after the earlier bag was
    removed: the new report.txt beside a cut metrics.json and the old CSV (a review's finding).
    A failing run now changes nothing; the disk is filled here by a file-size limit."""
    out = tmp_path / "out"
    quick = [str(sample_bag), "--out", str(out), "--no-observer", "--no-plots"]
    assert run_cli(quick, capsys)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert max(len(text) for text in before.values()) > 2000
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (2000, limit[1]))
    try:
        code, _, err = run_cli([*quick, "--overwrite", "--no-bag", "--pair", "gripper=gripper_f"], capsys)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, limit)
    assert code == 2 and "cannot write the report" in err and "kept" in err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    assert sorted(p.name for p in out.iterdir()) == sorted([*before, "result_bag"])  # nothing left aside
    with Reader(out / "result_bag") as bag:
        assert topics.predicted_imu("gripper_e") in bag.topics  # the earlier run's


def test_a_window_whose_prediction_is_buried_in_the_noise_gets_no_ratios_as_live(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """With the rotors stopped the prediction is near zero: replay gave ratios there, where the live
    comparator says "below noise" and gives none (the shipped bag: 1.5 s stopped; the deceleration
    before stands above the noise)."""
    shipped = Path(__file__).resolve().parents[1] / "bags" / "landing_synthetic"
    runs = {}
    for name, window in (("stopped", ["--window", "4.0", "4.9"]), ("default", [])):
        code, out, _ = run_cli([str(shipped), "--out", str(tmp_path / name), "--no-bag", "--no-observer", *window],
                               capsys)
        assert code == 0
        runs[name] = (out, json.loads((tmp_path / name / "metrics.json").read_text())["pairs"])
    out, pairs = runs["stopped"]
    assert out.count("below noise: the prediction's IQR") == 3
    for pair in pairs.values():
        assert pair["below_noise"] is True and pair["metrics"]["max_ratio"] is None
        assert pair["metrics"]["rmse"] is not None  # peaks, quartiles and RMSE still say how much it moved
    assert not any(pair["below_noise"] for pair in runs["default"][1].values())


def test_remapped_topic_and_pair(sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli([str(sample_bag), "--out", str(tmp_path), "--no-bag",
                            "--imu", "extra=" + topics.measured_imu("gripper"), "--pair", "extra=gripper_f"], capsys)
    assert code == 0 and "extra ~ gripper_f" in out


def test_a_pair_with_no_such_point_is_refused_before_the_bag_is_read(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Found after the bag was read and the model run, the typo cost a whole replay and, with
    --overwrite, the earlier run's outputs (a review's finding)."""
    code, out, err = run_cli([str(sample_bag), "--out", str(tmp_path / "out"), "--no-bag",
                              "--imu", "extra=" + topics.measured_imu("gripper"), "--pair", "extra=elbow"], capsys)
    assert code == 2 and out == "" and not (tmp_path / "out").exists()
    assert err.startswith("error: sensor 'extra': model point 'elbow' is not one of") and err.count("\n") == 1


def test_nan_messages_are_skipped_and_reported(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """So is a reading of 1e300 m/s^2: kept, it gave a 300-digit peak, an RMSE of n/a and numpy's
    overflow warnings, and the observer's estimate inf at every sensor (a review's finding)."""
    bag = hand_bag(tmp_path / "bag", nan_at=(5, 600), spike_at=(601,))
    code, out, err = run_cli([str(bag), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert (code, err) == (0, "")
    report = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert all(p["skipped_messages"] == 3 for p in report["pairs"].values())
    assert "+3" in out


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda p: p / "missing", "does not exist"),
        (lambda p: hand_bag(p / "b", imu_type=TEMPERATURE),
         "has type sensor_msgs/msg/Temperature, expected sensor_msgs/msg/Imu"),
        # the third message, its stamp exact (as a float of seconds its last digits were wrong)
        (lambda p: hand_bag(p / "b", imu_stamps_s=[0.1, 0.2, 0.15, 0.3]),
         "message 3 (1000.150000000 s) goes backwards or repeats after 1000.200000000 s"),
        (lambda p: hand_bag(p / "b", command_stamps_s=[0.0, 0.5, 0.4]), "goes backwards"),
        (lambda p: hand_bag(p / "b", nan_at=range(1499)), "no message has a finite linear_acceleration"),
        # an unstamped command publisher leaves one stamp: it was taken for a window of (0, 0) s
        (lambda p: hand_bag(p / "b", command_stamps_s=np.full(151, -1000.0)), "does not stamp them"),
        # commands on another clock: the model was stepped 1000 s (on a robot, 54 years)
        (lambda p: hand_bag(p / "b", command_stamps_s=np.arange(151) * 1e-2 - 1000.0), "stamped on different clocks"),
        # one IMU stamp a day late: the model was stepped through it until memory ran out
        (lambda p: hand_bag(p / "b", imu_stamps_s=[*np.arange(1, 1499) * 1e-3, 1e5]),
         "99999 s of it is one gap on /hvtir/imu/gripper/data_raw, between its messages 1498 and 1499"),
        # no gap: a recording longer than replay takes
        (lambda p: hand_bag(p / "b", imu_stamps_s=np.arange(1, 3700) * 1.0, command_stamps_s=np.arange(0, 3700) * 1.0),
         "cut the landing out of the recording first"),
    ],
    ids=["missing-path", "wrong-type", "imu-backwards", "command-backwards", "all-nan", "unstamped-commands",
         "commands-on-another-clock", "a-stamp-off-its-clock", "longer-than-replay-takes"],
)
def test_bad_bag_gives_one_message(make: Callable[[Path], Path], message: str, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli([str(make(tmp_path)), "--out", str(tmp_path / "out")], capsys)
    assert code == 2
    assert err.startswith("error: ") and message in err and err.count("\n") == 1


def test_a_command_no_rotor_reaches_is_skipped_and_counted_as_the_live_nodes_refuse_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    speeds = np.full(151, 174.4)
    speeds[50] = 1e6
    code, out, _ = run_cli([str(hand_bag(tmp_path / "b", command_speeds_rads=speeds)), "--out", str(tmp_path / "o"),
                            "--window", "0.2", "1.4"], capsys)
    assert code == 0 and "150 rotor commands (1 skipped: " in out and "past the model's limit" in out
    report = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert all(abs(pair["metrics"]["max_pred"]) < 1.0 for pair in report["pairs"].values())  # not 84 097 702 m/s²


def test_sensors_with_no_reading_on_the_grid_get_no_nis_and_every_report_is_written(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """IMUs at 200 Hz, half a step off the grid, leave the observer's 1 kHz grid without readings: its
    NIS was NaN, which strict JSON refused, and only report.txt was written (exit 1, a traceback)."""
    code, out, _ = run_cli([str(hand_bag(tmp_path / "b", imu_stamps_s=np.arange(1, 300) * 5e-3 + 5e-4)),
                            "--out", str(tmp_path / "o")], capsys)
    assert code == 0 and out.count("no innovation in the window: no reading fell on the model's grid") == 3
    observer = json.loads((tmp_path / "o" / "metrics.json").read_text())["observer"]
    assert all(s["window_nis"] is None and s["nis_band"] == [None, None] for s in observer["sensors"].values())
    assert (tmp_path / "o" / "metrics.csv").is_file() and (tmp_path / "o" / "result_bag").is_dir()


def test_each_sensors_nis_is_judged_against_the_band_of_its_own_count(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """One band for all, that of the sensor with the fewest readings, was as wide for a sensor of a
    thousand readings as for one of twenty."""
    code, _, _ = run_cli([str(hand_bag(tmp_path / "b", every={"line_f": 50})), "--out", str(tmp_path / "o")], capsys)
    assert code == 0
    sensors = json.loads((tmp_path / "o" / "metrics.json").read_text())["observer"]["sensors"]
    width = {name: sensor["nis_band"][1] - sensor["nis_band"][0] for name, sensor in sensors.items()}
    assert width["line_f"] > 3 * width["gripper"] and width["gripper"] == pytest.approx(width["line_e"])


def test_a_dead_sensor_is_not_compared_and_the_others_are(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Every reading NaN on one sensor failed the whole bag (and a fleet run's bag) before, with no result."""
    code, out, err = run_cli([str(hand_bag(tmp_path / "b", dead=("gripper",))), "--out", str(tmp_path / "o")],
                             capsys)
    assert code == 2 and err.startswith("error: sensor 'gripper'") and err.count("\n") == 1
    assert "no message has a finite linear_acceleration" in err and "line_e ~ line_e" in out
    report = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert set(report["pairs"]) == {"line_e", "line_f"} and set(report["not_compared"]) == {"gripper"}
    with (tmp_path / "o" / "metrics.csv").open() as stream:  # a row with its reason, as the fleet's CSV has
        rows = {row["sensor"]: row for row in csv.DictReader(stream)}
    assert "no message has a finite" in rows["gripper"]["reason"] and rows["gripper"]["max_ratio"] == ""
    assert rows["line_e"]["reason"] == "" and rows["line_e"]["max_ratio"] != ""


def test_missing_topic_lists_what_the_bag_has(sample_bag: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli([str(sample_bag), "--out", str(tmp_path), "--imu", "gripper=/nowhere"], capsys)
    assert code == 2 and "'/nowhere'" in err and "is not in the bag" in err and topics.ROTOR_COMMAND in err


def test_empty_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with Writer(tmp_path / "empty", version=9, storage_plugin=StoragePlugin.MCAP) as bag:
        bag.add_connection(topics.ROTOR_COMMAND, JOINT_STATE, typestore=STORE)
    code, _, err = run_cli([str(tmp_path / "empty")], capsys)
    assert code == 2 and "holds no messages" in err


@pytest.mark.parametrize("keep", [0.02, 0.0])
def test_a_file_with_nothing_left_to_read_is_refused_in_one_line(sample_bag: Path, tmp_path: Path, keep: float,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    data = (sample_bag / "bag.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * keep)] if keep else b"not a bag at all" * 10)
    code, _, err = run_cli([str(cut), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and err.count("\n") == 1
    assert "corrupt" in err or "no messages" in err or "not in the bag" in err


def test_a_bag_cut_short_replays_up_to_the_cut_and_says_so(sample_bag: Path, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    """The power failed during the landing: no summary, no footer, the last chunk cut."""
    data = (sample_bag / "bag.mcap").read_bytes()
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "cut.mcap").write_bytes(data[: int(len(data) * 0.6)])  # metadata.yaml was never written either
    code, out, err = run_cli([str(cut), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert (code, err) == (0, "")
    assert "bag cut at " in out and "compared up to there" in out
    report = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert report["cut"]["messages_read"] > 0 and 0.0 < report["cut"]["at_s"] < 0.9 * RECIPE.duration_s
    assert set(report["pairs"]) == set(SENSORS)
    # a fleet run and a fit of it say so too: they gave the shorter window's figures without a word
    fleet = tmp_path / "fleet"
    fleet.mkdir()
    shutil.copytree(cut, fleet / "cut")
    code, out, _ = run_cli([str(fleet), "--out", str(tmp_path / "fleet_out")], capsys)
    assert code == 0 and f"note: {fleet / 'cut'}: bag cut at " in out
    code = main(["identify", str(cut), "--fit", "contact.stiffness", "--out", str(tmp_path / "fit"),
                 "--max-iterations", "2", "--no-plots"])
    assert code == 0 and f"note: {cut}: bag cut at " in capsys.readouterr().out


@pytest.mark.parametrize("where", ["zstd frame header", "compressed data"])
def test_a_damaged_chunk_in_the_middle_is_skipped_and_every_later_chunk_read(
        sample_bag: Path, tmp_path: Path, where: str, capsys: pytest.CaptureFixture[str]) -> None:
    """Bad bytes inside a chunk of a complete file, its record header intact: rosbags stops there."""
    damaged = tmp_path / "damaged"
    shutil.copytree(sample_bag, damaged)
    _, lost_until_ns = _zero_a_chunk(damaged / "bag.mcap", -2, where)  # a chunk with another after it
    code, out, err = run_cli([str(damaged), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert (code, err) == (0, "")
    assert out.count("a damaged chunk was skipped, the chunks after it read") == 1
    assert "messages lost with the 1 damaged chunk(s)" in out
    report = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert report["cut"] is None  # the file is whole: only that chunk is lost
    with BagReader(damaged) as bag:
        records, _ = bag.read([topics.measured_imu(s) for s in SENSORS], topics.ROTOR_COMMAND, topics.ROTOR_JOINTS)
        assert bag.messages_lost is not None and bag.messages_lost > 0
    assert max(int(r.stamp_ns[-1]) for r in records.values()) > lost_until_ns  # read past it, to the end


@pytest.mark.parametrize("cut_at", [None, 0.6])
def test_a_split_recording_without_its_metadata_replays_its_files_in_order(
        sample_bag: Path, tmp_path: Path, cut_at: float | None, capsys: pytest.CaptureFixture[str]) -> None:
    """Power failed while ``ros2 bag record --max-bag-duration`` wrote its third file: no metadata.yaml."""
    whole_code, _, _ = run_cli([str(sample_bag), "--out", str(tmp_path / "whole"), "--no-bag"], capsys)
    split = _split_recording(sample_bag, tmp_path)
    last = split / "rec_2.mcap"
    if cut_at is not None:
        last.write_bytes(last.read_bytes()[: int(last.stat().st_size * cut_at)])
    code, out, err = run_cli([str(split), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert whole_code == 0 and (code, err) == (0, "")
    assert "read its 3 files in order" in out
    report = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert set(report["pairs"]) == set(SENSORS)
    if cut_at is None:
        whole = json.loads((tmp_path / "whole" / "metrics.json").read_text())
        assert report["cut"] is None
        assert report["pairs"]["gripper"]["metrics"] == whole["pairs"]["gripper"]["metrics"]
    else:
        assert "rec_2.mcap of 3 files" in report["cut"]["reason"]
        assert 0.6 * RECIPE.duration_s < report["cut"]["at_s"] < RECIPE.duration_s  # the first two files whole


def test_a_split_recording_compressed_file_by_file_and_cut_is_refused_until_decompressed(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--compression-mode file`` leaves the closed parts rec_0.mcap.zstd, rec_1.mcap.zstd: cut by a power
    failure, the recording replayed its last part alone, the landing before it ignored, exit 0."""
    import zstandard

    split = _split_recording(sample_bag, tmp_path)
    for part in ("rec_0.mcap", "rec_1.mcap"):
        (split / f"{part}.zstd").write_bytes(zstandard.ZstdCompressor().compress((split / part).read_bytes()))
        (split / part).unlink()
    code, _, err = run_cli([str(split), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert code == 2 and "compressed file by file (rec_0.mcap.zstd, rec_1.mcap.zstd)" in err and "zstd -d" in err
    for part in ("rec_0.mcap", "rec_1.mcap"):  # as zstd -d leaves them: beside the compressed ones
        (split / part).write_bytes(zstandard.ZstdDecompressor().decompress((split / f"{part}.zstd").read_bytes()))
    code, out, err = run_cli([str(split), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert (code, err) == (0, "") and "read its 3 files in order" in out


def test_a_window_past_the_end_of_the_data_is_said_to_be_cut_there(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """It was reported as set, to 100 s here, with only its n showing how little was compared."""
    code, out, _ = run_cli([str(sample_bag), "--out", str(tmp_path), "--no-bag", "--no-observer",
                            "--window", "0.5", "100"], capsys)
    assert code == 0 and "(as set, cut at the end of the data: asked to 100 s)" in out
    window = json.loads((tmp_path / "metrics.json").read_text())["settings"]["window_s"]
    assert window[0] == 0.5 and window[1] == pytest.approx(RECIPE.duration_s, abs=0.05)


def test_a_recording_compressed_file_by_file_with_a_cut_part_is_said_to_be_cut(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Its metadata.yaml whole, it was told to decompress the parts beside a metadata.yaml it said was
    missing, which zstd -d cannot do with a cut file (a review's finding)."""
    shipped = Path(__file__).resolve().parents[1] / "bags" / "recorded_bringup_simulated"
    bag = tmp_path / "cut"
    shutil.copytree(shipped, bag)
    (part,) = bag.glob("*.mcap.zstd")
    part.write_bytes(part.read_bytes()[: part.stat().st_size // 2])
    code, _, err = run_cli([str(bag), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert code == 2 and err.count("\n") == 1 and "zstd -d" not in err
    assert f"compressed file by file ({part.name}), and a compressed part cut short or damaged" in err


def test_two_bare_landings_side_by_side_are_not_read_as_one_split_bag(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Any two .mcap files were taken for a split recording: exit 0, the second landing silently dropped."""
    (mcap,) = sample_bag.glob("*.mcap")
    folder = tmp_path / "bare"
    folder.mkdir()
    for name in ("landing_a.mcap", "landing_b.mcap"):
        shutil.copy(mcap, folder / name)
    code, _, err = run_cli([str(folder), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "holds 2 storage files (landing_a.mcap, landing_b.mcap)" in err and err.count("\n") == 1
    sqlite = tmp_path / "split_db3"  # said to be no parts of a split recording: they are, of an sqlite3 one
    sqlite.mkdir()
    for name in ("rec_0.db3", "rec_1.db3", "landing_a.db3", "landing_b.db3"):
        (sqlite / name).write_bytes(b"SQLite format 3\0")
    code, _, err = run_cli([str(sqlite), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "not the parts of one split recording" in err  # two landings beside the parts
    (sqlite / "landing_a.db3").unlink()
    (sqlite / "landing_b.db3").unlink()
    code, _, err = run_cli([str(sqlite), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "sqlite3 files (rec_0.db3, rec_1.db3)" in err and "ros2 bag reindex" in err


def _split_recording(sample_bag: Path, tmp_path: Path, *, compress: bool = False, finished: bool = False) -> Path:
    """The sample bag as ``ros2 bag record --max-bag-duration`` splits it, rec/rec_0..2.mcap; with
    ``finished`` the metadata.yaml rosbag2 writes when recording stops, else none."""
    first = RECIPE.start_ns
    bounds = [first + int(f * RECIPE.duration_s * 1e9) for f in (0.0, 0.35, 0.7)] + [2**62]
    split = tmp_path / "rec"
    split.mkdir()
    parts = []
    for index, (low, high) in enumerate(zip(bounds, bounds[1:])):
        part = _copied_bag(sample_bag, tmp_path / f"part{index}", compress=compress,
                           keep=lambda topic, stamp, low=low, high=high: stamp is None or low <= stamp < high)
        (part / f"part{index}.mcap").rename(split / f"rec_{index}.mcap")
        parts.append(yaml.safe_load((part / "metadata.yaml").read_text())["rosbag2_bagfile_information"])
    if finished:
        (split / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": _joined(parts)}))
    return split


def _joined(parts: list[dict]) -> dict:
    """The metadata of one bag of the files of ``parts`` (each a one-file bag's), as rosbag2 writes a split bag's."""
    names = [f"rec_{i}.mcap" for i in range(len(parts))]
    start = min(p["starting_time"]["nanoseconds_since_epoch"] for p in parts)
    end = max(p["starting_time"]["nanoseconds_since_epoch"] + p["duration"]["nanoseconds"] for p in parts)
    joined = dict(parts[0], relative_file_paths=names, message_count=sum(p["message_count"] for p in parts),
                  starting_time={"nanoseconds_since_epoch": start}, duration={"nanoseconds": end - start},
                  files=[dict(f, path=name) for name, p in zip(names, parts) for f in p["files"]])
    counts: dict[str, int] = {}
    for part in parts:
        for topic in part["topics_with_message_count"]:
            name = topic["topic_metadata"]["name"]
            counts[name] = counts.get(name, 0) + topic["message_count"]
    joined["topics_with_message_count"] = [dict(t, message_count=counts[t["topic_metadata"]["name"]])
                                           for t in parts[0]["topics_with_message_count"]]
    return joined


def test_a_damaged_chunk_in_one_file_of_a_finished_split_recording_is_skipped_and_later_files_read(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``ros2 bag record --max-bag-duration`` finished (metadata.yaml whole), then its middle file damaged."""
    split = _split_recording(sample_bag, tmp_path, compress=True, finished=True)
    _, lost_until_ns = _zero_a_chunk(split / "rec_1.mcap", -1, "zstd frame header")
    code, out, err = run_cli([str(split), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert (code, err) == (0, "")
    assert out.count("a damaged chunk was skipped, the chunks after it read") == 1
    report = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert report["cut"] is None and set(report["pairs"]) == set(SENSORS)
    with BagReader(split) as bag:
        records, _ = bag.read([topics.measured_imu(s) for s in SENSORS], topics.ROTOR_COMMAND, topics.ROTOR_JOINTS)
        assert bag.messages_lost is not None and bag.messages_lost > 0
    assert max(int(r.stamp_ns[-1]) for r in records.values()) > lost_until_ns  # rec_2 read, to the end


def _zero_a_chunk(file: Path, which: int, where: str) -> tuple[int, int]:
    """64 zero bytes over chunk ``which``'s zstd frame header or inside its compressed data (its record
    header intact); the log time span (ns) it held."""
    from mcap.reader import make_reader

    data = bytearray(file.read_bytes())
    with file.open("rb") as stream:
        chunk = make_reader(stream).get_summary().chunk_indexes[which]
    start = chunk.chunk_start_offset
    # zstd frames carry no checksum as rosbags writes them, but the mcap chunk's CRC covers its data
    at = data.index(b"\x28\xb5\x2f\xfd", start) if where == "zstd frame header" else start + chunk.chunk_length // 2
    data[at:at + 64] = bytes(64)
    file.write_bytes(bytes(data))
    return chunk.message_start_time, chunk.message_end_time


def _damaged(bag: Path, target: Path, rng: np.random.Generator, kind: str) -> Path:
    """A copy of ``bag`` with one kind of damage: cut, flipped bits, a zeroed block, a broken metadata line."""
    shutil.copytree(bag, target)
    mcap, meta = target / "bag.mcap", target / "metadata.yaml"
    data = bytearray(mcap.read_bytes())
    if kind == "cut":
        data = data[: int(len(data) * rng.uniform())]
    elif kind == "flips":
        for at in rng.integers(0, len(data), rng.integers(1, 20)):
            data[at] ^= 1 << int(rng.integers(0, 8))
    elif kind == "zeroed":
        at = int(rng.integers(0, len(data)))
        data[at:at + 4096] = bytes(len(data[at:at + 4096]))
    else:
        lines = meta.read_text().splitlines()
        line = int(rng.integers(0, len(lines)))
        lines[line] = lines[line][: int(rng.integers(0, len(lines[line]) + 1))] + "\x00}: ["
        meta.write_text("\n".join(lines))
    mcap.write_bytes(bytes(data))
    return target


@pytest.mark.parametrize("kind", ["cut", "flips", "zeroed", "metadata"])
def test_damaged_bags_never_crash_replay(kind: str, sample_bag: Path, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    rng = np.random.default_rng(["cut", "flips", "zeroed", "metadata"].index(kind))
    for i in range(6):
        bag = _damaged(sample_bag, tmp_path / f"bag{i}", rng, kind)
        code, _, err = run_cli([str(bag), "--out", str(tmp_path / f"out{i}"), "--no-bag", "--no-observer"], capsys)
        assert code in (0, 2), err
        assert code == 0 or err.count("\n") == 1, err  # a refusal is one line, no traceback


def test_figures_with_the_plot_extra(sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    assert main(["replay", str(sample_bag), "--out", str(tmp_path), "--no-bag"]) == 0
    capsys.readouterr()
    names = {p.name for p in tmp_path.glob("*.png")}
    assert names == {"boxplots.png", "contact_force.png",
                     *(f"{kind}_{s}.png" for kind in ("timeseries", "qq") for s in SENSORS)}


def _copied_bag(source: Path, target: Path, rename: Callable[[str], str] = lambda t: t,
                keep: Callable[[str, int | None], bool] = lambda topic, stamp: True, compress: bool = False) -> Path:
    """A copy of ``source`` with topics renamed and only the messages ``keep`` keeps (a recorder set up otherwise)."""
    with Reader(source) as reader:
        writer = BagWriter(target, compress=compress)
        for connection in reader.connections:
            if keep(connection.topic, None):
                writer.add_topic(rename(connection.topic), connection.msgtype, qos.SENSOR)  # any QoS will do here
        for connection, stamp, raw in reader.messages():
            if keep(connection.topic, stamp):
                writer.write_raw(rename(connection.topic), stamp, raw)
        writer.close()
    return target


def _figures(out: Path) -> dict:
    return {s: p["metrics"] for s, p in json.loads((out / "metrics.json").read_text())["pairs"].items()}


def test_fully_qualified_names_as_ros2_bag_records_them_replay_with_no_options(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    recorded = _copied_bag(sample_bag, tmp_path / "recorded", lambda t: "/" + t.lstrip("/"))
    assert run_cli([str(sample_bag), "--out", str(tmp_path / "a"), "--no-bag"], capsys)[0] == 0
    code, _, err = run_cli([str(recorded), "--out", str(tmp_path / "b"), "--no-bag"], capsys)
    assert (code, err) == (0, "")
    assert _figures(tmp_path / "b") == _figures(tmp_path / "a")


def test_a_namespaced_robot_is_named_as_a_candidate_and_replays_with_namespace(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = _copied_bag(sample_bag, tmp_path / "robot1", lambda t: "/robot1/" + t.lstrip("/"))
    code, _, err = run_cli([str(bag), "--out", str(tmp_path / "a"), "--no-bag"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "another namespace: /robot1/hvtir/" in err and "--namespace" in err
    code, _, err = run_cli([str(bag), "--out", str(tmp_path / "b"), "--no-bag", "--namespace", "/robot1"], capsys)
    assert (code, err) == (0, "")
    # an absolute topic is taken as given, whatever the namespace
    code, _, err = run_cli([str(bag), "--out", str(tmp_path / "c"), "--no-bag", "--namespace", "robot1",
                            "--imu", "gripper=/robot1/hvtir/imu/gripper/data_raw"], capsys)
    assert (code, err) == (0, "")


def test_a_topic_name_ros_would_refuse_is_refused_in_one_line(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli([str(sample_bag), "--out", str(tmp_path), "--imu", "gripper=hvtir//imu"], capsys)
    assert code == 2 and "not a valid ROS 2 name" in err and len(err.strip().splitlines()) == 1


def test_a_bag_recorded_from_inside_the_landing_removes_no_bias_and_says_so(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with Reader(sample_bag) as reader:
        first = min(stamp for _, stamp, _ in reader.messages())
    # the recording starts 1.15 s into the sample, mid-deceleration (and after /tf_static was latched)
    late = _copied_bag(sample_bag, tmp_path / "late",
                       keep=lambda topic, stamp: (stamp is None or topic == topics.TF_STATIC
                                                  or stamp >= first + 1_150_000_000))
    code, out, err = run_cli([str(late), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert (code, err) == (0, "")
    assert "no steady hover before the landing, so no bias is removed" in out
    report = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert report["settings"]["still_interval_s"] is None
    assert all(p["bias_mps2"] == 0.0 for p in report["pairs"].values())


def test_the_bags_tf_static_mountings_win_over_the_settings_and_say_so(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli([str(sample_bag), "--out", str(tmp_path), "--no-bag", "--mount", "line_e=+z"], capsys)
    assert code == 0
    assert ("note: line_e: the bag's /tf_static mounts line_e_imu_link on line_e_link -x up, "
            "the settings say +z up") in out
    pairs = json.loads((tmp_path / "metrics.json").read_text())["pairs"]
    assert pairs["line_e"]["mounting"]["source"] == "/tf_static (line_e_link)"
    np.testing.assert_allclose(pairs["line_e"]["mounting"]["up_in_sensor"], [-1.0, 0.0, 0.0], atol=1e-12)
    assert abs(pairs["line_e"]["bias_mps2"]) < 1.0


def test_a_bias_beyond_the_datasheet_tolerance_is_a_warning(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # without its /tf_static, line_e (-x up) is taken as mounted +z up, the live default: a "bias" of -g
    bare = _copied_bag(sample_bag, tmp_path / "bare", keep=lambda topic, stamp: topic != topics.TF_STATIC)
    code, out, _ = run_cli([str(bare), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert code == 0 and "warning: line_e: bias -1" in out and "datasheet tolerance" in out
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["warnings"][0].startswith("line_e: bias")


def test_the_observer_estimate_is_reported_and_written_unless_left_out(
        sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli([str(sample_bag), "--out", str(tmp_path / "with")], capsys)
    assert code == 0 and "contact force observer over the window" in out and "mean NIS" in out
    observer = json.loads((tmp_path / "with" / "metrics.json").read_text())["observer"]
    assert set(observer["grippers"]) == {"e", "f"} and set(observer["sensors"]) == set(SENSORS)
    for sensor in observer["sensors"].values():
        low, high = sensor["nis_band"]
        assert 0.0 < low < 1.0 < high
    assert set(observer["unbalance_error"]) == {"in_phase", "quadrature"} and "unbalance error learned" in out
    with BagReader(tmp_path / "with" / "result_bag") as bag:
        assert bag.topics[topics.observer_wrench("e")] == "geometry_msgs/msg/WrenchStamped"
        assert bag.topics[topics.observer_imu("gripper_e")] == IMU
    code, out, _ = run_cli([str(sample_bag), "--out", str(tmp_path / "without"), "--no-observer"], capsys)
    assert code == 0 and "contact force observer" not in out
    assert json.loads((tmp_path / "without" / "metrics.json").read_text())["observer"] is None
    with BagReader(tmp_path / "without" / "result_bag") as bag:
        assert topics.observer_wrench("e") not in bag.topics


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_bag_whose_metadata_yaml_is_missing_is_read_from_its_storage_file(
        storage: str, sample_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    copy = tmp_path / "copy"
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Reader(sample_bag) as reader, Writer(copy, version=9, storage_plugin=plugin) as writer:
        connections = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=STORE) for c in reader.connections}
        for connection, stamp, raw in reader.messages():
            writer.write(connections[connection.id], stamp, raw)
    (copy / "metadata.yaml").unlink()  # the recorder died before writing it
    code, out, err = run_cli([str(copy), "--out", str(tmp_path / "out"), "--no-bag"], capsys)
    assert (code, err) == (0, "")
    assert "metadata.yaml is missing or unreadable: read its storage file alone" in out
    assert set(json.loads((tmp_path / "out" / "metrics.json").read_text())["pairs"]) == set(SENSORS)


def _rewritten(source: Path, target: Path, plugin: StoragePlugin, mode: CompressionMode | None = None,
               restart_after_ns: int | None = None) -> Path:
    """``source`` written again as rosbag2 may have written it: another storage, zstd per file or
    per message, or with every IMU publisher restarted (a second connection on its topic)."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2.enums import CompressionFormat

    never = QosTime(2**31 - 1, 0)
    restarted_qos = [Qos(QosHistory.KEEP_LAST, 200, QosReliability.BEST_EFFORT, QosDurability.VOLATILE,
                         never, never, QosLiveliness.AUTOMATIC, never, False)]
    writer = Writer(target, version=9, storage_plugin=plugin)
    if mode is not None:
        writer.set_compression(mode, CompressionFormat.ZSTD)
    writer.open()
    with Reader(source) as reader:
        connections = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=STORE) for c in reader.connections}
        restarted: dict[int, object] = {}
        for connection, stamp, raw in reader.messages():
            out = connections[connection.id]
            if restart_after_ns is not None and connection.msgtype == IMU and stamp > restart_after_ns:
                if connection.id not in restarted:
                    restarted[connection.id] = writer.add_connection(
                        connection.topic, connection.msgtype, typestore=STORE, offered_qos_profiles=restarted_qos)
                out = restarted[connection.id]
            writer.write(out, stamp, raw)
    writer.close()
    return target


@pytest.mark.parametrize(("storage", "compression"), [
    ("mcap", "file"), ("mcap", "message"), ("sqlite3", None), ("sqlite3", "file"), ("sqlite3", "message"),
])
def test_storages_and_compressions_as_rosbag2_writes_them_give_the_same_figures(
        storage: str, compression: str | None, sample_bag: Path, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    from rosbags.rosbag2.enums import CompressionMode

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    mode = {None: None, "file": CompressionMode.FILE, "message": CompressionMode.MESSAGE}[compression]
    bag = _rewritten(sample_bag, tmp_path / "bag", plugin, mode)
    assert run_cli([str(sample_bag), "--out", str(tmp_path / "a"), "--no-bag", "--no-observer"], capsys)[0] == 0
    code, _, err = run_cli([str(bag), "--out", str(tmp_path / "b"), "--no-bag", "--no-observer"], capsys)
    assert (code, err) == (0, "")
    assert _figures(tmp_path / "b") == _figures(tmp_path / "a")


def test_a_publisher_that_restarted_is_one_stream(sample_bag: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    with Reader(sample_bag) as reader:
        middle = (reader.start_time + reader.end_time) // 2
    bag = _rewritten(sample_bag, tmp_path / "bag", StoragePlugin.MCAP, restart_after_ns=middle)
    with Reader(bag) as reader:
        assert sum(c.topic == topics.measured_imu("gripper") for c in reader.connections) == 2
    assert run_cli([str(sample_bag), "--out", str(tmp_path / "a"), "--no-bag", "--no-observer"], capsys)[0] == 0
    code, _, err = run_cli([str(bag), "--out", str(tmp_path / "b"), "--no-bag", "--no-observer"], capsys)
    assert (code, err) == (0, "")
    assert _figures(tmp_path / "b") == _figures(tmp_path / "a")


RECORDED = Path(__file__).resolve().parent.parent / "bags" / "recorded_bringup_simulated"


def test_a_real_ros2_bag_recording_of_the_suite_replays_with_no_options(tmp_path: Path,
                                                                        capsys: pytest.CaptureFixture[str]) -> None:
    """`ros2 bag record` (rosbag2 0.26.5, Jazzy, zstd per file) of `bringup --simulated`: synthetic data,
    a real recording, with fully qualified names, type hashes, QoS profiles and /tf_static."""
    with Reader(RECORDED) as reader:
        assert all(c.topic.startswith("/") for c in reader.connections)
    code, out, err = run_cli([str(RECORDED), "--out", str(tmp_path), "--no-bag"], capsys)
    assert (code, err) == (0, "")
    assert "(the deceleration, from the commands)" in out and "the steady hover before the landing" in out
    report = json.loads((tmp_path / "metrics.json").read_text())
    assert set(report["pairs"]) == set(SENSORS) and not report["warnings"]
    gripper = report["pairs"]["gripper"]
    assert gripper["mounting"]["source"] == "/tf_static (gripper_e_link)"
    assert gripper["live_prediction"]["max_abs_mps2"] < 1e-4  # the live model and replay's agree
    assert gripper["metrics"]["pearson_r"] > 0.9


def test_notes_of_many_bags_each_name_their_bag_and_stamps_print_exactly() -> None:
    from hvtir_vibration.replay.bagio import _seconds
    from hvtir_vibration.replay.report import bag_notes

    notes = bag_notes(Path("day1/b"), None, 0, ("line_e: the bag's /tf_static mounts ...", "day1/b: its metadata"))
    assert notes == ("day1/b: line_e: the bag's /tf_static mounts ...", "day1/b: its metadata")
    assert (_seconds(1_700_000_002_003_000_000), _seconds(-500_000_000)) == ("1700000002.003000000", "-0.500000000")

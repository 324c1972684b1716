"""Finding the landing (the rotors' deceleration) in the commands, command by command and in a track."""
import numpy as np
import pytest

from hvtir_vibration.compare import LandingDetector, deceleration_window
from hvtir_vibration.model import LandingProfile

HOVER = 174.4


def feed(detector, stamps, speeds):
    return [w for t, s in zip(stamps, speeds) if (w := detector.on_command(t, s)) is not None]


def test_the_streaming_detector_finds_each_landing_once():
    stamps = np.arange(0, 1201) * 0.01
    profile = LandingProfile(HOVER, hold_s=1.5, ramp_s=2.0, stopped_s=2.5)
    speeds = np.vstack([profile.speeds_at(stamps[:601]), profile.speeds_at(stamps[:600])])  # two landings
    detector = LandingDetector()
    windows = feed(detector, stamps, speeds)
    assert len(windows) == 2
    assert windows[0] == pytest.approx((1.5, 3.5)) and windows[1] == pytest.approx((7.51, 9.51))
    # each landing closed: the rotors staying stopped open no third one
    assert feed(detector, stamps[-1] + 0.01 * np.arange(1, 50), np.zeros((49, 4))) == []


def test_a_dip_back_to_hover_is_no_landing():
    stamps = np.arange(0, 400) * 0.01
    mean = np.full(stamps.size, HOVER)
    mean[100:150] = 0.9 * HOVER  # slowed, then back at hover
    mean[250:] = np.linspace(HOVER, 0.0, 150)
    windows = feed(LandingDetector(), stamps, mean[:, None].repeat(4, axis=1))
    assert windows == [pytest.approx((2.50, 3.99))]  # from the last command at hover


def test_a_track_that_starts_spinning_up_uses_the_fastest_command_as_hover():
    stamps = np.arange(0, 500) * 0.01
    mean = np.concatenate([np.linspace(100.0, HOVER, 100), np.full(200, HOVER), np.linspace(HOVER, 0.0, 200)])
    assert deceleration_window(stamps, mean[:, None].repeat(4, axis=1)) == pytest.approx((3.00, 4.99))

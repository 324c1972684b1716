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

"""The model against hand solutions: statics, energy, eigenfrequencies, exact stepping, symmetry.

Every expected value here is worked out independently of the model's assembly (spring
chains solved by hand or with a banded solver, closed-form oscillators), so a wrong lever,
a wrong segment scaling or a wrong hold would fail them.
"""
import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.linalg import eigh, solve_banded

from hvtir_vibration.errors import HvtirError
from hvtir_vibration.model import HeldSpeeds, LandingProfile, VibrationModel, config_from_dict
from hvtir_vibration.model.analysis import natural_modes
from hvtir_vibration.model.config import LineConfig
from hvtir_vibration.model.discrete import BlockPropagator, discretise
from hvtir_vibration.model.elements import GROUND, Dof, Element, Point, assemble
from hvtir_vibration.model.equilibrium import static_displacement
from hvtir_vibration.model.inputs import lift, static_input_rows
from hvtir_vibration.model.line import LumpedLine, node_name
from hvtir_vibration.model.robot import BODY, TILT_X, TILT_Y, Robot, gripper_dof
from hvtir_vibration.model.statespace import INPUT_NAMES, continuous_system
from hvtir_vibration.model.structure import (
    AccelerationProbe,
    ForceProbe,
    Structure,
    build_structure,
    contact_switch,
)

CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"
G = 9.81
ROBOT_WEIGHT_N = 12.8 * G  # 125.568 N
K_LINE = 416330.0  # N/m per 1 m segment
MU = 1.402  # kg/m
K_CONTACT = 35.3e6  # N/m
BOTH = frozenset({contact_switch("e"), contact_switch("f")})


def config_data(name):
    return yaml.safe_load((CONFIG_DIR / f"hvtir_{name}.yaml").read_text(encoding="utf-8"))


def undamped(data):
    """A copy of config ``data`` with every damping set to zero."""
    data = copy.deepcopy(data)
    for part in ("rotor_component", "rotor_arm", "gripper", "gripper_arm"):
        data["robot"][part]["damping"] = 0.0
    data["contact"]["damping"] = 0.0
    data["line"]["segment_damping"] = 0.0
    return data


def without_unbalance(data):
    data = copy.deepcopy(data)
    data["rotors"]["unbalance_amplitude"] = 0.0
    return data


@pytest.fixture(scope="module")
def lab():
    return config_from_dict(config_data("lab"))


@pytest.fixture(scope="module")
def field():
    return config_from_dict(config_data("field"))


def static_state(config, speed_rads):
    """Static displacements and contact forces (N, line pushing gripper up) at one rotor speed."""
    structure = build_structure(config)
    system = continuous_system(structure, BOTH)
    u = static_input_rows(config.rotors, config.gravity, np.full((1, 4), speed_rads))[0]
    x = static_displacement(system, u)
    index = {dof.name: i for i, dof in enumerate(structure.dofs)}
    forces = {}
    for gripper in "ef":
        element = structure.element(contact_switch(gripper))
        forces[gripper] = -element.stiffness * element.difference_row(index) @ x
    return x, index, forces


def line_nodes(x, index, segments):
    return np.array([x[index[node_name(i)]] for i in range(1, segments)])


def chain_deflection(segments, stiffness, loads_n):
    """m, interior node deflections of a fixed-fixed spring chain under node loads (N, up +)."""
    n = segments - 1
    bands = np.zeros((3, n))
    bands[0, 1:] = -stiffness
    bands[1, :] = 2.0 * stiffness
    bands[2, :-1] = -stiffness
    return solve_banded((1, 1), bands, loads_n)


# -- statics ---------------------------------------------------------------------------------


def test_lab_rotors_stopped_contacts_share_the_weight_and_line_sags_by_hand(lab):
    x, index, forces = static_state(lab, 0.0)
    assert forces["e"] == pytest.approx(ROBOT_WEIGHT_N / 2, rel=1e-9)
    assert forces["f"] == pytest.approx(ROBOT_WEIGHT_N / 2, rel=1e-9)
    # Symmetric chain of 3 segments, equal loads on nodes 1 and 2: the middle segment is
    # unstretched, so each node sits on one end segment: delta = (W/2 + mu L_s g) / k.
    delta = -(ROBOT_WEIGHT_N / 2 + MU * 1.0 * G) / K_LINE
    np.testing.assert_allclose(line_nodes(x, index, 3), [delta, delta], rtol=1e-9)
    # The contact spring is compressed by its force: gripper below the line point.
    for gripper, node in (("e", 1), ("f", 2)):
        gap = x[index[gripper_dof(gripper)]] - x[index[node_name(node)]]
        assert gap == pytest.approx(-ROBOT_WEIGHT_N / 2 / K_CONTACT, rel=1e-9)


def test_lab_hover_lift_slightly_exceeds_weight_so_grippers_hold_the_line_down(lab):
    hover = lab.rotors.hover_speed
    assert lift(lab.rotors, np.array(hover)) == pytest.approx(31.85, rel=1e-12)
    x, index, forces = static_state(lab, hover)
    contact = (ROBOT_WEIGHT_N - 4 * 31.85) / 2  # -0.916 N: the line pulls the robot down
    assert forces["e"] == pytest.approx(contact, rel=1e-9)
    assert forces["f"] == pytest.approx(contact, rel=1e-9)
    delta = -(contact + MU * 1.0 * G) / K_LINE
    np.testing.assert_allclose(line_nodes(x, index, 3), [delta, delta], rtol=1e-9)


def test_field_contacts_between_nodes_match_banded_chain_solution(field):
    x, index, forces = static_state(field, 0.0)
    assert forces["e"] == pytest.approx(ROBOT_WEIGHT_N / 2, rel=1e-9)
    assert forces["f"] == pytest.approx(ROBOT_WEIGHT_N / 2, rel=1e-9)
    # Nodes 1..99; each contact (49.5 m, 50.5 m) splits its load between its two nodes.
    loads = np.full(99, -MU * 1.0 * G)
    for left in (49, 50):
        loads[left - 1] -= ROBOT_WEIGHT_N / 4
        loads[left] -= ROBOT_WEIGHT_N / 4
    expected = chain_deflection(100, K_LINE, loads)
    np.testing.assert_allclose(line_nodes(x, index, 100), expected, rtol=1e-9)
    # A string-like chain sags most at mid span, symmetric about it.
    assert np.argmin(expected) == 49
    np.testing.assert_allclose(expected, expected[::-1], rtol=1e-12)


def test_long_damped_landing_settles_on_the_static_solution(lab):
    model = VibrationModel(lab)
    profile = LandingProfile(lab.rotors.hover_speed)
    samples = model.advance(round((profile.duration_s + 10.0) / model.dt), profile)
    assert samples.rotor_speed_rads[-1] == pytest.approx(np.zeros(4))
    assert samples.output("contact_e")[-1] == pytest.approx(ROBOT_WEIGHT_N / 2, rel=1e-6)
    assert samples.output("contact_f")[-1] == pytest.approx(ROBOT_WEIGHT_N / 2, rel=1e-6)
    for name in ("gripper_e", "gripper_f", "line_e", "line_f", "body"):
        assert abs(samples.output(name)[-1]) < 1e-5  # m/s^2: at rest
    index = {dof.name: i for i, dof in enumerate(model.structure.dofs)}
    delta = -(ROBOT_WEIGHT_N / 2 + MU * 1.0 * G) / K_LINE
    np.testing.assert_allclose(line_nodes(model.state, index, 3), [delta, delta], rtol=1e-6)
    np.testing.assert_allclose(samples.specific_force("gripper_e")[-1], G, rtol=1e-6)


# -- energy ----------------------------------------------------------------------------------


def energy_run(data, steps):
    """Total energy (J) about equilibrium at every sample of a held-speed run from a kick."""
    config = config_from_dict(without_unbalance(data))
    model = VibrationModel(config)
    system = model.system
    mass, stiffness = system.assembly.mass, system.assembly.stiffness
    u = static_input_rows(config.rotors, config.gravity, model.hover_speeds[None, :])[0]
    x_static = static_displacement(system, u)
    n = len(x_static)
    rng = np.random.default_rng(7)
    kick = np.concatenate([1e-5 * rng.standard_normal(n), 1e-2 * rng.standard_normal(n)])
    model.state = np.concatenate([x_static, np.zeros(n)]) + kick
    held = HeldSpeeds(model.hover_speeds)

    def energy(state):
        dx, v = state[:n] - x_static, state[n:]
        return 0.5 * v @ mass @ v + 0.5 * dx @ stiffness @ dx

    energies = [energy(model.state)]
    for _ in range(steps):
        model.advance(1, held)
        energies.append(energy(model.state))
    return np.array(energies)


def test_undamped_energy_is_conserved():
    energies = energy_run(undamped(config_data("lab")), 1500)
    assert energies[0] > 0
    np.testing.assert_allclose(energies, energies[0], rtol=1e-9)


def test_damped_energy_never_grows_and_decays():
    energies = energy_run(config_data("lab"), 1500)
    assert np.all(np.diff(energies) <= 1e-12 * energies[0])
    assert energies[-1] < 0.5 * energies[0]


# -- eigenfrequencies ------------------------------------------------------------------------


def line_config(span, segments, damping=0.0):
    return LineConfig(span, segments, MU, K_LINE, damping, 1.0, (0.25 * span, 0.75 * span))


def eigenfrequencies(dofs, elements, active=frozenset()):
    asm = assemble(dofs, elements, active)
    return np.sqrt(eigh(asm.stiffness, asm.mass, eigvals_only=True))


def test_one_node_line_bounces_at_sqrt_2k_over_m():
    # Half-metre segments: each is twice as stiff as the 1 m reference (taut string).
    line = LumpedLine(line_config(1.0, 2))
    k, m = 2.0 * K_LINE, MU * 0.5
    np.testing.assert_allclose(eigenfrequencies(line.dofs, line.elements), [math.sqrt(2 * k / m)], rtol=1e-12)


def test_uniform_chain_has_the_closed_form_spectrum():
    n = 12
    line = LumpedLine(line_config(6.0, n))
    k, m = K_LINE / 0.5, MU * 0.5
    j = np.arange(1, n)
    expected = 2.0 * math.sqrt(k / m) * np.sin(j * math.pi / (2 * n))
    np.testing.assert_allclose(eigenfrequencies(line.dofs, line.elements), expected, rtol=1e-10)


def test_mass_hung_from_line_node_two_dof_closed_form():
    line = LumpedLine(line_config(2.0, 2))
    k, m = K_LINE, MU * 1.0
    hung_mass, hung_k = 3.0, 2.0e5
    dofs = line.dofs + (Dof("hung", hung_mass),)
    hanger = Element("hanger", Point.of("hung"), line.point_at(1.0), hung_k, 0.0, switch="hook")
    elements = line.elements + (hanger,)
    # det([[2k + kh - w^2 m, -kh], [-kh, kh - w^2 M]]) = 0, a quadratic in w^2.
    a = m * hung_mass
    b = -((2 * k + hung_k) * hung_mass + hung_k * m)
    c = 2 * k * hung_k
    roots = np.sort((-b + np.array([-1.0, 1.0]) * math.sqrt(b * b - 4 * a * c)) / (2 * a))
    np.testing.assert_allclose(eigenfrequencies(dofs, elements, frozenset({"hook"})), np.sqrt(roots), rtol=1e-10)
    # The switch really removes the hanger: the free mass is a rigid mode at 0 rad/s.
    free = eigenfrequencies(dofs, elements)
    assert free[0] == pytest.approx(0.0, abs=1e-3)
    assert free[1] == pytest.approx(math.sqrt(2 * k / m), rel=1e-12)


def test_robot_rigid_motions_are_held_by_gravity_alone(lab):
    robot = Robot(lab.robot)
    dofs = robot.dofs
    elements = robot.elements + robot.gravity_restoring(G)
    stiffness = assemble(dofs, elements, frozenset()).stiffness
    r = lab.robot.body.attachment_radius
    levers = {"a": (-r, 0), "c": (r, 0), "b": (0, -r), "d": (0, r), "e": (-r / 2, -r / 2), "f": (r / 2, r / 2)}
    heave = np.array([0.0 if dof.name in (TILT_X, TILT_Y) else 1.0 for dof in dofs])
    assert np.abs(stiffness @ heave).max() < 1e-6
    # Rigid pitch across E-F and roll about E-F (1 rad each, every part following its
    # point) strain no spring of the robot: only the pendulum term k = m_total g d_hang.
    pitch = np.array([_pitch_displacement(dof.name, levers) for dof in dofs]) / math.sqrt(2)
    roll = np.array([{TILT_X: 1.0, TILT_Y: -1.0}.get(dof.name, 0.0) for dof in dofs]) / math.sqrt(2)
    roll += np.array([_roll_displacement(dof.name, levers) for dof in dofs])
    pendulum = 12.8 * G * 0.4
    assert pitch @ stiffness @ pitch == pytest.approx(pendulum, rel=1e-9)
    assert roll @ stiffness @ roll == pytest.approx(pendulum, rel=1e-9)
    assert pitch @ stiffness @ roll == pytest.approx(0.0, abs=1e-9)


def _pitch_displacement(name, levers):
    if name in (TILT_X, TILT_Y):
        return 1.0
    if name == BODY:
        return 0.0
    a, b = levers[name[-1]]
    return a + b


def _roll_displacement(name, levers):
    if name in (TILT_X, TILT_Y, BODY):
        return 0.0
    a, b = levers[name[-1]]
    return (a - b) / math.sqrt(2)


def test_gravity_acts_on_the_whole_mass(lab):
    structure = build_structure(lab)
    system = continuous_system(structure, BOTH)
    assert -system.input_matrix[:, 4].sum() == pytest.approx(12.8 + MU * 2.0, rel=1e-12)


# -- exact discretisation --------------------------------------------------------------------


OSC_MASS, OSC_K, OSC_C = 2.0, 3.2e4, 8.0  # kg, N/m, N*s/m: 20 Hz, zeta = 0.016


def oscillator_system():
    """A 1-DOF mass on a spring-damper to ground, driven by 'rotor a', built from the generic pieces."""
    spring = Element("spring", Point.of("x"), GROUND, OSC_K, OSC_C)
    structure = Structure(
        dofs=(Dof("x", OSC_MASS),),
        elements=(spring,),
        rotor_points=(Point.of("x"), GROUND, GROUND, GROUND),
        accelerations=(AccelerationProbe("x", Point.of("x")),),
        forces=(ForceProbe("spring", "spring"),),
    )
    return continuous_system(structure, frozenset())


def oscillator_response(t, x0, v0, force0, slope):
    """Exact x(t), v(t) of m x'' + c x' + k x = force0 + slope t (N) from (x0, v0)."""
    wn = math.sqrt(OSC_K / OSC_MASS)
    zeta = OSC_C / (2 * math.sqrt(OSC_K * OSC_MASS))
    wd = wn * math.sqrt(1 - zeta**2)
    xp0 = force0 / OSC_K - OSC_C * slope / OSC_K**2  # particular solution at t = 0
    vp = slope / OSC_K
    h0, hv0 = x0 - xp0, v0 - vp
    sigma = zeta * wn
    decay = np.exp(-sigma * t)
    cos, sin = np.cos(wd * t), np.sin(wd * t)
    b = (hv0 + sigma * h0) / wd
    h = decay * (h0 * cos + b * sin)
    hv = decay * ((b * wd - sigma * h0) * cos - (h0 * wd + sigma * b) * sin)
    return xp0 + vp * t + h, vp + hv


def test_discretised_free_response_is_exact():
    dt = 1e-3
    system = discretise(oscillator_system(), dt)
    x = np.array([1e-3, 0.0])
    t = dt * np.arange(1, 301)
    exact_x, exact_v = oscillator_response(t, 1e-3, 0.0, 0.0, 0.0)
    zero = np.zeros(len(INPUT_NAMES))
    got = []
    for _ in t:
        x = system.step(x, zero, zero)
        got.append(x)
    got = np.array(got)
    np.testing.assert_allclose(got[:, 0], exact_x, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], exact_v, atol=1e-10)


def test_first_order_hold_is_exact_for_a_ramp_input():
    dt = 2e-3  # coarse on purpose: a zero-order hold would be visibly wrong here
    system = discretise(oscillator_system(), dt)
    force0, slope = 5.0, 400.0  # N, N/s
    steps = 250
    t = dt * np.arange(steps + 1)
    u = np.zeros((steps + 1, len(INPUT_NAMES)))
    u[:, 0] = force0 + slope * t
    x = np.array([2e-4, -0.03])
    states = [x]
    for k in range(steps):
        x = system.step(x, u[k], u[k + 1])
        states.append(x)
    states = np.array(states)
    exact_x, exact_v = oscillator_response(t, 2e-4, -0.03, force0, slope)
    np.testing.assert_allclose(states[:, 0], exact_x, rtol=0, atol=1e-12 * np.abs(exact_x).max())
    np.testing.assert_allclose(states[:, 1], exact_v, rtol=0, atol=1e-10 * np.abs(exact_v).max())
    # Outputs: acceleration from the equation of motion, spring-damper force on the mass.
    y = np.array([system.output(s, uk) for s, uk in zip(states, u)])
    accel = (u[:, 0] - OSC_C * exact_v - OSC_K * exact_x) / OSC_MASS
    np.testing.assert_allclose(y[:, 0], accel, atol=1e-8 * np.abs(accel).max())
    np.testing.assert_allclose(y[:, 1], -(OSC_K * exact_x + OSC_C * exact_v), atol=1e-8 * np.abs(accel).max())


@pytest.mark.parametrize("block", [1, 7, 64])
def test_block_propagator_equals_stepping(block):
    system = discretise(oscillator_system(), 1e-3)
    rng = np.random.default_rng(3)
    inputs = rng.standard_normal((200 + 1, len(INPUT_NAMES)))
    x0 = np.array([1e-4, 2e-3])
    outputs, x_end = BlockPropagator(system, block).run(x0, inputs)
    x = x0
    expected = []
    for k in range(200):
        x = system.step(x, inputs[k], inputs[k + 1])
        expected.append(system.output(x, inputs[k + 1]))
    np.testing.assert_allclose(outputs, np.array(expected), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(x_end, x, rtol=1e-9, atol=1e-15)


# -- symmetry and contact switching ----------------------------------------------------------


PAIRS = (("gripper_e", "gripper_f"), ("line_e", "line_f"), ("contact_e", "contact_f"))


def landing_samples(config, steps=1500, **model_args):
    model = VibrationModel(config, **model_args)
    profile = LandingProfile(config.rotors.hover_speed, hold_s=0.2, ramp_s=1.0, stopped_s=0.3)
    return model.advance(steps, profile)


def output_round_off(model):
    """Round-off of y = C x at the initial state, per output.

    Outputs are formed from absolute displacements (the field line sags ~4 cm) times gains
    of ~3e7 s^-2, so y carries about eps |C| |x| ~ 1e-9 m/s^2 of cancellation noise.
    """
    return np.finfo(float).eps * (np.abs(model.system.c) @ np.abs(model.state))


@pytest.mark.parametrize("name", ["lab", "field"])
def test_symmetric_inputs_give_identical_e_and_f(name, request):
    config = request.getfixturevalue(name)
    floor = output_round_off(VibrationModel(config))
    samples = landing_samples(config)
    for left, right in PAIRS:
        e, f = samples.output(left), samples.output(right)
        assert np.abs(e).max() > 0
        atol = 1e-9 * np.abs(e).max() + 4 * floor[samples.output_names.index(left)]
        np.testing.assert_allclose(e, f, rtol=0, atol=atol)


def test_unequal_rotor_phases_break_the_symmetry():
    data = config_data("lab")
    data["rotors"]["unbalance_phases"] = [0.0, 0.0, math.pi / 2, 0.0]
    samples = landing_samples(config_from_dict(data), steps=300)
    e, f = samples.output("gripper_e"), samples.output("gripper_f")
    assert np.abs(e - f).max() > 0.05 * np.abs(e).max()


def test_opening_a_gripper_carries_the_state_over(lab):
    model = VibrationModel(lab)
    held = HeldSpeeds(model.hover_speeds)
    before = [model.state]
    for _ in range(10):
        model.advance(1, held)
        before.append(model.state)
    n = len(model.structure.dofs)
    steps_before = np.abs(np.diff(np.array(before)[:, :n], axis=0)).max()
    state = model.state
    model.set_contact("e", False)
    assert model.engaged == frozenset({contact_switch("f")})
    np.testing.assert_array_equal(model.state, state)
    samples = model.advance(1, held)
    # Displacement continues (no jump to a new equilibrium); the opened contact carries nothing.
    assert np.abs(model.state[:n] - state[:n]).max() < 3 * steps_before
    assert samples.output("contact_e")[0] == 0.0
    assert samples.output("contact_f")[0] != 0.0
    state = model.state
    model.set_contact("e", True)
    np.testing.assert_array_equal(model.state, state)
    assert model.engaged == BOTH


@pytest.mark.parametrize("profile_at_s", [0.0, 1.5])
def test_a_gripper_closes_where_it_finds_the_line_with_no_force(lab, profile_at_s):
    """Open 80 ms, then closed again: at the switch the contact's spring holds no force (its damper
    what the relative velocity gives), and what follows is a small part of what a spring at rest at
    x = 0 gave (4.4 kN at hover, 278 kN on the ramp, 3.5 kN/mm times the gap)."""
    profile = LandingProfile(lab.rotors.hover_speed, hold_s=1.0)
    model = VibrationModel(lab)
    model.advance_to(profile_at_s, profile)
    model.set_contact("f", False)
    model.advance(80, profile)
    model.set_contact("f", True)
    element = model.structure.element(contact_switch("f"))
    n = len(model.structure.dofs)
    row = element.difference_row({dof.name: i for i, dof in enumerate(model.structure.dofs)})
    gap_m, closing_mps = row @ model.state[:n], row @ model.state[n:]
    at_switch = model.discrete_system(model.engaged).output(model.state, model.input_row)
    assert at_switch[model.output_names.index("contact_f")] == pytest.approx(-element.damping * closing_mps)
    checkpoint = model.checkpoint()
    force = model.advance(300, profile).output("contact_f")
    assert np.abs(force).max() < 0.05 * element.stiffness * abs(gap_m)
    model.restore(checkpoint)  # the rest force is the model's to keep
    np.testing.assert_array_equal(model.advance(300, profile).output("contact_f"), force)


def test_unknown_gripper_is_refused(lab):
    with pytest.raises(HvtirError, match="unknown gripper 'g'"):
        VibrationModel(lab).set_contact("g", False)


def test_robot_not_held_starts_from_the_hover_on_the_line(lab):
    # Both grippers open: K is singular, so there is no equilibrium of its own to start in
    # (and static_displacement says so); the model starts from the hover state on the line.
    free = VibrationModel(lab, engaged=frozenset())
    np.testing.assert_array_equal(free.state, VibrationModel(lab).state)
    assert free.engaged == frozenset()
    u = static_input_rows(lab.rotors, lab.gravity, free.hover_speeds[None, :])[0]
    with pytest.raises(HvtirError, match="no static equilibrium"):
        static_displacement(free.system, u)


def test_a_step_the_unbalance_turns_too_far_in_is_refused(lab):
    """The unbalance force is sampled and joined by straight lines: at 5 ms its vibration at
    gripper_e was 14 % short, at 30 ms aliased."""
    with pytest.raises(HvtirError, match=r"0\.87 rad a step at hover .*dt <= 2\.0 ms"):
        VibrationModel(lab, dt=0.005)
    VibrationModel(lab, dt=0.002)  # 1.4 % short: allowed


def test_modal_damping_ratios_are_those_of_stiffness_proportional_damping():
    # every element damped as beta * its stiffness makes C = beta K but for the undamped gravity
    # terms on the tilts: each mode's ratio is then beta w / 2, past 1 where a mode is
    # overdamped (pairing frequencies with the nearest poles capped it at 1), and the lowest
    # mode, the pendulum roll that gravity alone restrains, has none
    beta = 5e-4
    data = copy.deepcopy(config_data("lab"))
    for part in ("rotor_component", "rotor_arm", "gripper", "gripper_arm"):
        data["robot"][part]["damping"] = beta * data["robot"][part]["stiffness"]
    data["contact"]["damping"] = beta * data["contact"]["stiffness"]
    data["line"]["segment_damping"] = beta * data["line"]["segment_stiffness"]
    structure = build_structure(config_from_dict(data))
    modes = natural_modes(continuous_system(structure, BOTH))
    omega = np.array([2 * math.pi * m.frequency_hz for m in modes])
    zeta = np.array([m.damping_ratio for m in modes])
    assert zeta[0] < 1e-6
    np.testing.assert_allclose(zeta[1:], beta * omega[1:] / 2, rtol=1e-3)
    assert zeta.max() > 1.0


def test_engaged_contacts_are_named_as_the_structure_names_them(lab):
    with pytest.raises(HvtirError, match=r"unknown contacts \['e'\]; expected some of \['contact_e', 'contact_f'\]"):
        VibrationModel(lab, engaged=frozenset({"e"}))
    assert VibrationModel(lab, engaged=frozenset({"contact_e"})).engaged == frozenset({"contact_e"})


def test_a_robot_held_too_weakly_is_refused_naming_the_weak_term():
    # hang_depth passes validation at any positive value; at 1e-9 m the roll pendulum is 1e-16
    # of the contact stiffness, and float64 cannot solve K x = B u
    data = copy.deepcopy(config_data("lab"))
    data["robot"]["hang_depth"] = 1e-9
    with pytest.raises(HvtirError, match=r"not held by the line \(K's condition number .*robot\.hang_depth"):
        VibrationModel(config_from_dict(data))

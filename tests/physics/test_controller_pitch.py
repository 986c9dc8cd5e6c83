"""ServoDyn's pitch handling and the loose-coupling input extrapolation/interpolation (no DLL needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.physics.controller.avrswap import ServoInputs
from harness.physics.controller.coupling import extrapolate_inputs, interpolate_outputs
from harness.physics.controller.pitch import (
    BladePitchFilter,
    add_or_sub_2pi,
    angles_extrap_interp,
    dll_pitch_demand,
    elastodyn_pitch_input,
    pitch_command,
)
from harness.physics.controller.servodyn import ServoOutputs


def test_angles_are_extrapolated_across_the_2pi_cut() -> None:
    # older angle just below +pi, newer just above -pi: the motion is +0.02 rad per step, not -2 pi + 0.02
    newer, older = -math.pi + 0.01, math.pi - 0.01
    assert add_or_sub_2pi(newer, older) == pytest.approx(-math.pi - 0.01, abs=1e-15)
    assert angles_extrap_interp(newer, older, 0.0, -1.0, 1.0) == pytest.approx(-math.pi + 0.03, abs=1e-14)
    assert angles_extrap_interp(0.3, 0.1, 1.0, 0.0, 0.5) == pytest.approx(0.2, abs=1e-15)
    assert angles_extrap_interp(0.3, 0.3, 1.0, 0.0, 7.0) == 0.3


def test_elastodyn_interpolates_the_pitch_within_the_step() -> None:
    com_n, com_next = np.array([0.10, 0.20, 0.30]), np.array([0.12, 0.18, 0.30])
    assert elastodyn_pitch_input(com_n, com_next, 0.0) == pytest.approx(com_n, abs=1e-15)
    assert elastodyn_pitch_input(com_n, com_next, 1.0) == pytest.approx(com_next, abs=1e-15)
    assert elastodyn_pitch_input(com_n, com_next, 0.5) == pytest.approx([0.11, 0.19, 0.30], abs=1e-15)


def test_pitneut_trap_and_dll_command() -> None:
    cmd = (np.array([0.2, 0.2, 0.2]), np.array([0.01, 0.01, 0.01]))
    neut = (0.05, 0.05, 0.05)
    assert pitch_command(3.0, 0, 0.0, neut, cmd)[0] == pytest.approx(neut)          # PCMode 0: PitNeut
    assert pitch_command(0.5, 5, 1.0, neut, cmd)[1] == pytest.approx([0.0] * 3)     # before TPCOn
    assert pitch_command(1.0, 5, 1.0, neut, cmd)[0] == pytest.approx(cmd[0])
    with pytest.raises(ValueError, match="PCMode"):
        pitch_command(0.0, 3, 0.0, neut, cmd)


def test_dll_demand_hold_and_ramp() -> None:
    prev, new = np.array([0.1, 0.1, 0.1]), np.array([0.2, 0.2, 0.2])
    held, rate = dll_pitch_demand(1.01, 1.0, 0.04, prev, new, ramp=False)
    assert held == pytest.approx(new) and rate == pytest.approx((new - prev) / 0.04)
    ramped, _ = dll_pitch_demand(1.01, 1.0, 0.04, prev, new, ramp=True)
    assert ramped == pytest.approx(prev + 0.25 * (new - prev), rel=1e-12)


def test_pitch_filter() -> None:
    """BPCutoff = 9999.9 Hz (ROSCO's ServoDyn file) passes the command; 1 Hz is a first-order lag."""
    cmd, rate = np.array([0.2, 0.3, 0.4]), np.zeros(3)
    wide = BladePitchFilter(0.005, 9999.9)
    assert wide(0.0, cmd, rate)[0] == pytest.approx(cmd, rel=1e-15)
    lag = BladePitchFilter(0.01, 1.0)
    a = math.exp(-2 * math.pi * 0.01)
    first = lag(0.0, cmd, rate)[0]                 # state 0 -> (1-a) c, output a x + (1-a) c
    assert first == pytest.approx((1 - a) * (1 + a) * cmd, rel=1e-12)
    assert lag(0.0, cmd, rate)[0] == pytest.approx(first, rel=1e-15)    # once per time step only
    x = (1 - a) * cmd
    for k in range(1, 200):
        x = a * x + (1 - a) * cmd
        out = lag(0.01 * k, cmd, rate)[0]
    assert out == pytest.approx(a * x + (1 - a) * cmd, rel=1e-12)
    assert out == pytest.approx(cmd, rel=1e-5)     # settled after 2 s = 12.6 time constants


def test_servodyn_extrapolates_its_inputs_and_elastodyn_interpolates_the_commands() -> None:
    y0 = ServoInputs(bl_pitch=(0.1, 0.1, 0.1), hss_spd=120.0, yaw=math.pi - 0.01, yaw_angle=math.pi - 0.01,
                     root_myc=(1.0, 2.0, 3.0), lss_tip_pxa=6.2)
    y1 = ServoInputs(bl_pitch=(0.2, 0.1, 0.1), hss_spd=121.0, yaw=-math.pi + 0.01, yaw_angle=-math.pi + 0.01,
                     root_myc=(2.0, 2.0, 3.0), lss_tip_pxa=0.05)
    u2 = extrapolate_inputs(y1, y0)
    assert u2.hss_spd == 122.0 and u2.root_myc == (3.0, 2.0, 3.0)
    assert u2.bl_pitch == pytest.approx((0.3, 0.1, 0.1), abs=1e-15)
    assert u2.yaw == pytest.approx(-math.pi + 0.03, abs=1e-14)       # angle-aware across +-pi
    assert u2.lss_tip_pxa == pytest.approx(2 * 0.05 - 6.2)            # plain, as ServoDyn does for the azimuth
    out = [ServoOutputs(t, np.full(3, p), np.zeros(3), trq, None, ym, None, None, None, np.zeros(3))
           for t, p, trq, ym in ((1.0, 0.1, 4.0e4, 0.0), (1.005, 0.12, 4.2e4, 10.0))]
    mid = interpolate_outputs(out[0], out[1], 0.5)
    assert mid.time == pytest.approx(1.0025) and mid.gen_trq == pytest.approx(4.1e4)
    assert mid.bl_pitch_com == pytest.approx([0.11] * 3) and mid.yaw_mom == pytest.approx(5.0)
    assert mid.elec_pwr is None

"""Core tests of the signal chain (paper Section IV), by hand: D/A, amplifier, sensor, A/D.

Converter convention of the core: 2^bits codes spanning [low, high] inclusive, so
LSB = (high - low) / (2^bits - 1), both ends are codes, and 0 V lies half an LSB between two codes
(it rounds up to +LSB/2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from piezo_control.plant.presets import PAPER, PX300
from piezo_control.plant.signal_chain import Converter, SignalChain, quantise
from piezo_control.plant.stage import Stage

DAC_LSB = 20.0 / 65535.0  # 16 bit over -10..+10 V
ADC_LSB = 10.0 / 4095.0  # 12 bit over -5..+5 V
SENSOR_GAIN = 41.67e3  # V/m


def test_px300_chain_is_the_paper_hardware():
    chain = PX300.chain
    assert (chain.dac.bits, chain.dac.low, chain.dac.high) == (16, -10.0, 10.0)
    assert (chain.adc.bits, chain.adc.low, chain.adc.high) == (12, -5.0, 5.0)
    assert chain.dac.lsb == pytest.approx(DAC_LSB, rel=1e-15)
    assert chain.adc.lsb == pytest.approx(ADC_LSB, rel=1e-15)
    amp = chain.amplifier
    assert (amp.gain, amp.offset, amp.low, amp.high) == (10.0, 75.0, 0.0, 150.0)
    assert chain.sensor.gain == SENSOR_GAIN
    assert chain.sensor.zero == pytest.approx(120e-6, rel=1e-15)
    assert (PX300.command_min, PX300.command_max) == (-7.5, 7.5)


@pytest.mark.parametrize(
    "volts, code",
    [
        (-10.0, 0),
        (10.0, 65535),
        (0.0, 32768),  # 32767.5 + 0.5 rounds up
        (1.0, 36044),  # 11 * 65535 / 20 = 36044.25
        (-2.5, 24576),  # 7.5 * 65535 / 20 = 24575.625 -> nearest 24576
    ],
)
def test_dac_codes_by_hand(volts, code):
    # nearest code to (v + 10) / LSB, ties up
    expected_code = math.floor((volts + 10.0) / DAC_LSB + 0.5)
    out = PX300.chain.dac.convert(volts)
    assert out == pytest.approx(-10.0 + expected_code * DAC_LSB, abs=1e-12)
    assert expected_code == code


def test_dac_specific_values():
    dac = PX300.chain.dac
    # 1 V: (11 * 65535 / 20) = 36044.25 -> code 36044 -> -10 + 36044 * 20/65535
    assert dac.convert(1.0) == pytest.approx(-10.0 + 36044 * 20.0 / 65535.0, abs=1e-12)
    assert dac.convert(0.0) == pytest.approx(10.0 / 65535.0, abs=1e-15)  # +LSB/2
    assert dac.convert(10.0) == pytest.approx(10.0, abs=1e-12)
    assert dac.convert(-10.0) == -10.0


@pytest.mark.parametrize(
    "volts, expected", [(12.0, 10.0), (1e9, 10.0), (-10.5, -10.0), (-1e9, -10.0)]
)
def test_dac_clamps(volts, expected):
    assert PX300.chain.dac.convert(volts) == pytest.approx(expected, abs=1e-12)


def test_converters_quantise_to_within_half_an_lsb_on_the_grid():
    for conv, lsb in ((PX300.chain.dac, DAC_LSB), (PX300.chain.adc, ADC_LSB)):
        for v in np.linspace(conv.low, conv.high, 2001) + 0.123 * lsb:
            v = float(min(v, conv.high))
            out = conv.convert(v)
            assert abs(out - v) <= 0.5 * lsb * (1 + 1e-9)
            code = (out - conv.low) / lsb
            assert abs(code - round(code)) < 1e-6
            assert conv.low <= out <= conv.high + 1e-12


def test_adc_step_and_clamp():
    adc = PX300.chain.adc
    assert adc.convert(0.0) == pytest.approx(5.0 / 4095.0, abs=1e-15)  # code 2048 = +LSB/2
    assert adc.convert(0.3 * ADC_LSB) == adc.convert(0.0)  # same code 2048
    # 1 V: (6 * 4095 / 10) = 2457 exactly -> 1 V + 0 (1 V is a code: -5 + 2457 * 10/4095 = 1.0)
    assert adc.convert(1.0) == pytest.approx(-5.0 + 2457 * 10.0 / 4095.0, abs=1e-12)
    # one LSB apart -> one code apart
    assert adc.convert(1.0 + ADC_LSB) - adc.convert(1.0) == pytest.approx(ADC_LSB, rel=1e-9)
    assert adc.convert(7.0) == pytest.approx(5.0, abs=1e-12)
    assert adc.convert(-7.0) == -5.0


def test_compiled_converter_matches_its_python_source():
    dac = Converter(bits=16, low=-10.0, high=10.0)
    for v in (-11.0, -3.3, 0.0, 2.2, 9.99999, 15.0, 10.0 / 65535.0):
        assert dac.convert(v) == quantise.py_func(v, dac.low, dac.high, dac.lsb)


@pytest.mark.parametrize(
    "volts, expected",
    [
        (0.0, 75.0),
        (2.0, 95.0),
        (-3.0, 45.0),
        (7.5, 150.0),
        (-7.5, 0.0),
        (8.0, 150.0),
        (100.0, 150.0),
        (-8.0, 0.0),
        (-100.0, 0.0),
    ],
)
def test_amplifier_gain_offset_clamp(volts, expected):
    assert PX300.chain.amplifier.amplify(volts) == pytest.approx(expected, abs=1e-12)


def test_actuator_voltage_is_dac_then_amplifier():
    chain = PX300.chain
    # 2 V -> DAC code floor(12 * 65535/20 + 0.5) = floor(39321.5) = 39321 -> 10 * v + 75
    v_dac = -10.0 + 39321 * DAC_LSB
    assert chain.actuator_voltage(2.0) == pytest.approx(10.0 * v_dac + 75.0, abs=1e-10)
    assert chain.actuator_voltage(0.0) == pytest.approx(75.0 + 10.0 * 10.0 / 65535.0, abs=1e-10)
    assert chain.actuator_voltage(9.0) == 150.0
    assert chain.actuator_voltage(-9.0) == 0.0
    # chain off: command is the actuator voltage, sensor reads x directly
    bare = SignalChain()
    assert bare.actuator_voltage(123.4) == 123.4
    assert bare.measurement(3.2e-5) == 3.2e-5
    assert bare.sensor_zero == 0.0 and not bare.noisy


def test_sensor_zero_is_mid_travel():
    chain = PX300.chain
    assert chain.sensor_volts(120e-6) == pytest.approx(0.0, abs=1e-15)
    # 41.67 mV/um: +50 um from mid-travel reads 2.0835 V
    assert chain.sensor_volts(170e-6) == pytest.approx(2.0835, rel=1e-12)
    assert chain.sensor_volts(0.0) == pytest.approx(-5.0004, rel=1e-12)  # -120 um
    # measurement: A/D of the sensor volts, back to metres from the zero
    x = 170e-6
    code = math.floor((41.67e3 * 50e-6 + 5.0) / ADC_LSB + 0.5)
    assert chain.measurement(x) == pytest.approx((-5.0 + code * ADC_LSB) / SENSOR_GAIN, rel=1e-12)
    # at mid-travel the reading is within half an A/D LSB (0.029 um) of 0
    assert abs(chain.measurement(120e-6)) <= 0.5 * ADC_LSB / SENSOR_GAIN * (1 + 1e-9)
    # beyond +/-5 V the A/D clamps: 240 um (+5.0004 V) reads 5 V / gain
    assert chain.measurement(240e-6) == pytest.approx(5.0 / SENSOR_GAIN, rel=1e-12)


def test_sensor_noise_is_added_in_volts():
    noisy = PX300.with_sensor_noise(1e-3).chain
    assert noisy.noisy
    assert noisy.sensor_volts(120e-6, 2.0) == pytest.approx(2e-3, abs=1e-15)
    with pytest.raises(ValueError):
        PAPER.with_sensor_noise(1e-3)


def test_px300_stage_rest_and_full_range():
    stage = Stage(PX300)
    p = PX300.model
    stage.reset(0.0)
    # command 0 -> DAC +LSB/2 -> 75 V + 10 LSB/2 -> x = K_E u_a / k
    u_a = 75.0 + 10.0 * 10.0 / 65535.0
    assert stage.state[0] == pytest.approx(p.force_per_volt * u_a / p.stiffness, rel=1e-14)
    assert stage.displacement == pytest.approx(stage.state[0] - 120e-6, rel=1e-14)
    # full range: 0..150 V at the actuator is 0..240 um at equilibrium
    stage.reset(7.5)
    top = p.force_per_volt * PX300.chain.actuator_voltage(7.5) / p.stiffness
    assert stage.state[0] == pytest.approx(top, rel=1e-14)
    assert top == pytest.approx(240e-6, rel=1e-4)
    stage.reset(-7.5)
    # -7.5 V -> code floor(2.5 * 65535/20 + 0.5) = 8192 -> -7.49988 V -> 10 v + 75 = 1.2e-3 V
    u_low = 10.0 * (-10.0 + 8192 * DAC_LSB) + 75.0
    assert stage.state[0] == pytest.approx(p.force_per_volt * u_low / p.stiffness, rel=1e-9)
    assert stage.measure() == pytest.approx(-5.0 / SENSOR_GAIN, rel=1e-12)  # A/D clamps at -5 V

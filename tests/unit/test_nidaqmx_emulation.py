"""The port channels of the cDAQ backend, against autospecs of nidaqmx.

Every nidaqmx object is a ``create_autospec(..., spec_set=True)`` of the real class
(``tests/nidaqmx_fakes.py``): a misspelled method, keyword or property fails here.
"""

from __future__ import annotations

import time
from typing import Any
from unittest.mock import call

import nidaqmx.constants as c
import numpy as np
import pytest
from bench_examples import PORTS, shipped  # tests/bench_examples.py
from bench_nodes.backends.protocol import CHANNELS, PORT_CHANNELS
from fosusp_core.bench_config import PORT_INPUTS
from nidaqmx_fakes import (  # tests/nidaqmx_fakes.py
    SIGNALS,
    FakeRig,
    autospec_device,
    bench_devices,
    configured,
)


# ---------------------------------------------------------------------------- port channels (cDAQ backend)
def test_the_cdaq_backend_acquires_the_port_channels_when_the_bench_has_them(monkeypatch: pytest.MonkeyPatch) -> None:
    assert PORT_CHANNELS == PORT_INPUTS
    monkeypatch.setitem(SIGNALS, "port_voltage", lambda t: 12.0 + np.sin(2 * np.pi * 4.0 * t))
    monkeypatch.setitem(SIGNALS, "port_current", lambda t: 0.5 * np.cos(2 * np.pi * 4.0 * t))
    rig = FakeRig(devices=[*bench_devices(), autospec_device("cDAQ1Mod4", "NI 9215", 4, ai=4)])
    backend = configured(rig, shipped(*PORTS))
    ai = rig.tasks["fosusp_ai"]
    port_calls = [k for k in ai.ai_channels.add_ai_voltage_chan.call_args_list if "cDAQ1Mod4" in k.args[0]]
    default, custom = c.TerminalConfiguration.DEFAULT, c.VoltageUnits.FROM_CUSTOM_SCALE
    assert port_calls == [
        call("cDAQ1Mod4/ai0", name_to_assign_to_channel="port_voltage", terminal_config=default, min_val=-40.0,
             max_val=40.0, units=custom, custom_scale_name="fosusp_port_voltage"),
        call("cDAQ1Mod4/ai1", name_to_assign_to_channel="port_current", terminal_config=default, min_val=-20.0,
             max_val=20.0, units=custom, custom_scale_name="fosusp_port_current"),
    ]  # fmt: skip
    blocks: list[Any] = []
    backend.start(blocks.append)
    try:
        rig.step(12)
        deadline = time.monotonic() + 5.0
        while len(blocks) < 3 and time.monotonic() < deadline:
            backend.pump()
            time.sleep(0.005)
    finally:
        backend.stop()
        backend.close()
    assert len(blocks) >= 3
    b = blocks[2]
    assert set(b.data) == {*CHANNELS, *PORT_CHANNELS}
    assert b.data["port_voltage"].shape == (50,)
    assert 10.5 < float(np.mean(b.data["port_voltage"])) < 13.5  # 12 V +- 1 V, through the resampler
    assert float(np.max(np.abs(b.data["port_current"]))) <= 0.55


def test_without_port_inputs_the_blocks_carry_only_the_bench_channels() -> None:
    rig = FakeRig()
    backend = configured(rig)
    blocks: list[Any] = []
    backend.start(blocks.append)
    try:
        rig.step(3)
        deadline = time.monotonic() + 5.0
        while not blocks and time.monotonic() < deadline:
            backend.pump()
            time.sleep(0.005)
    finally:
        backend.stop()
        backend.close()
    assert blocks and not set(PORT_CHANNELS) & set(blocks[0].data)

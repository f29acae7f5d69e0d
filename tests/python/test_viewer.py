"""Recordings for robotics viewers: the MCAP file read back with the mcap reader, and the live
view (Foxglove WebSocket protocol) read with a plain WebSocket client — messages of every
channel arrive, and nothing a client sends can act on the run."""

from __future__ import annotations

import asyncio
import json
import os
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from mcap.reader import make_reader

from psdtrace import config as config_module
from psdtrace import recording as recording_module
from psdtrace import viewer
from psdtrace.simulate import simulate

pytestmark = pytest.mark.slow  # closed loops (simulate, the emulated device) behind most tests

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "..", "examples")
SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]  # the SDK speaks the first; older servers the second
TICK_TOPICS = ("/psdtrace/forces", "/psdtrace/joints", "/psdtrace/follower", "/psdtrace/estimate/encoder",
               "/psdtrace/truth/joints", "/psdtrace/truth/tool_centre", "/psdtrace/truth/tip")


def short_config(max_duration=2.0, start_clearance=0.001, **run):
    """The deburring example (a DXF part), cut short."""
    import tomllib

    path = os.path.join(EXAMPLES, "deburring_part.toml")
    with open(path, "rb") as handle:
        data = tomllib.load(handle)
    data["run"].update(max_duration=max_duration, start_clearance=start_clearance, **run)
    return config_module.from_dict(data, source=path, base_dir=os.path.dirname(os.path.abspath(path)))


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("viewer") / "run.h5"
    recording_module.save(path, simulate(short_config(3.0)))
    return str(path)


def _summary(path):
    with open(path, "rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        messages = {}
        for schema, channel, message in reader.iter_messages():
            messages.setdefault(channel.topic, []).append((schema.name, message))
    return summary, messages


def test_mcap_channels_schemas_counts_and_times(run_file, tmp_path):
    out = tmp_path / "run.mcap"
    counts = viewer.export_mcap(run_file, out)
    run = recording_module.load(run_file)
    times = run["telemetry"]["time"]
    psd_times = run["psd"]["time"]
    summary, messages = _summary(out)
    schemas = {channel.topic: summary.schemas[channel.schema_id].name for channel in summary.channels.values()}
    assert schemas == {
        "/psdtrace/forces": "psdtrace.Forces", "/psdtrace/follower": "psdtrace.Follower",
        "/psdtrace/psd": "psdtrace.PsdSample", "/psdtrace/joints": "foxglove.JointStates",
        "/psdtrace/truth/joints": "foxglove.JointStates", "/psdtrace/estimate/encoder": "foxglove.PoseInFrame",
        "/psdtrace/estimate/psd": "foxglove.PoseInFrame", "/psdtrace/truth/tip": "foxglove.PoseInFrame",
        "/psdtrace/truth/tool_centre": "foxglove.PoseInFrame",
        "/psdtrace/estimate/online": "foxglove.PoseInFrame",
        "/psdtrace/estimate/online_state": "psdtrace.OnlineEstimate", "/psdtrace/scene": "foxglove.SceneUpdate"}
    per_topic = {summary.channels[i].topic: n for i, n in summary.statistics.channel_message_counts.items()}
    for topic in TICK_TOPICS:
        assert per_topic[topic] == len(times) == counts["ticks"]
    assert per_topic["/psdtrace/psd"] == len(psd_times)
    assert per_topic["/psdtrace/estimate/psd"] == int(np.asarray(run["psd"]["valid"]).sum())
    assert per_topic["/psdtrace/scene"] == 2  # the true contour first, the recovered paths last
    # the online estimate: one pose and one state per tick where it is finite, the recording's values
    centre = np.asarray(run["estimate"]["tool_centre"])
    estimated = np.flatnonzero(np.all(np.isfinite(centre), axis=1))
    assert len(estimated) > 0.9 * len(times)
    assert per_topic["/psdtrace/estimate/online"] == per_topic["/psdtrace/estimate/online_state"] == len(estimated)
    j = len(estimated) // 2
    state = json.loads(messages["/psdtrace/estimate/online_state"][j][1].data)
    i = estimated[j]
    assert messages["/psdtrace/estimate/online_state"][j][1].log_time == round(times[i] * 1e9)
    assert state["tool_centre"]["y"] == pytest.approx(centre[i, 0], rel=1e-12)
    assert state["covariance"]["zz"] == pytest.approx(run["estimate"]["covariance"][i, 3], rel=1e-12)
    assert state["sigma"]["y"] == pytest.approx(np.sqrt(run["estimate"]["covariance"][i, 0]), rel=1e-12)
    assert state["gap"]["pan"] == pytest.approx(run["estimate"]["gap"][i, 0], rel=1e-12, abs=1e-18)
    first = min(times[0], psd_times[0])
    last = max(times[-1], psd_times[-1])
    assert summary.statistics.message_start_time == round(first * 1e9)
    assert summary.statistics.message_end_time == round(last * 1e9)
    # JSON messages carry the recording's values at the recording's times
    k = len(times) // 2
    schema, message = messages["/psdtrace/forces"][k]
    forces = json.loads(message.data)
    assert message.log_time == round(times[k] * 1e9)
    assert forces["measured"]["y"] == pytest.approx(run["telemetry"]["force"][k, 0], rel=1e-12, abs=1e-15)
    assert forces["tared"]["z"] == pytest.approx(run["follower"]["force_tared"][k, 1], rel=1e-12, abs=1e-15)
    assert forces["timestamp"]["sec"] * 10**9 + forces["timestamp"]["nsec"] == round(times[k] * 1e9)
    follower = json.loads(messages["/psdtrace/follower"][k][1].data)
    assert follower["state"] == int(run["follower"]["state"][k])
    psd = json.loads(messages["/psdtrace/psd"][3][1].data)
    assert psd["u"] == pytest.approx(run["psd"]["u"][3], rel=1e-12, abs=1e-18)
    # the scene: the contour at the first tick, the paths at the last; the entity ids are in the bytes
    (_, contour_update), (_, paths_update) = messages["/psdtrace/scene"]
    assert contour_update.log_time == round(times[0] * 1e9) and b"contour/true" in contour_update.data
    assert paths_update.log_time == round(times[-1] * 1e9)
    for method in ("encoder", "psd", "fused", "online"):  # every method the recording allows
        assert f"path/{method}".encode() in paths_update.data, method
    assert counts["paths"] == 4
    assert len(contour_update.data) > 12 * len(run["contour"]["points"])  # every point is in it


def test_mcap_every_n_and_the_cli(run_file, tmp_path):
    result = subprocess.run([sys.executable, "-m", "psdtrace", "export", run_file, "--format", "mcap", "--output",
                             str(tmp_path / "a.mcap"), "--every", "10"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    summary, _ = _summary(tmp_path / "a.mcap")
    ticks = len(recording_module.load(run_file)["telemetry"]["time"])
    per_topic = {summary.channels[i].topic: n for i, n in summary.statistics.channel_message_counts.items()}
    assert per_topic["/psdtrace/joints"] == (ticks + 9) // 10
    bad = subprocess.run([sys.executable, "-m", "psdtrace", "export", str(tmp_path / "a.mcap"), "--format", "mcap",
                          "--output", str(tmp_path / "b.mcap")], capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / "b.mcap").exists()


# ---------------------------------------------------------------------------------------------
# live


class Client:
    """A Foxglove WebSocket client in a thread: subscribes to every advertised channel, records
    the server's text messages and counts binary messages per topic."""

    def __init__(self, url, probe=False):
        self.url, self.probe = url, probe
        self.texts, self.counts, self.topics = [], {}, {}
        self.ready, self.stop = threading.Event(), threading.Event()
        self.error = None
        self.thread = threading.Thread(target=lambda: asyncio.run(self._main()), daemon=True)
        self.thread.start()
        assert self.ready.wait(15.0), self.error

    async def _main(self):
        import websockets

        try:
            async with websockets.connect(self.url, subprotocols=SUBPROTOCOLS) as socket:
                self.subprotocol = socket.subprotocol
                while len(self.topics) < len(viewer.TOPICS):
                    message = json.loads(await asyncio.wait_for(socket.recv(), 10))
                    self.texts.append(message)
                    if message["op"] == "advertise":
                        self.topics.update({c["id"]: c["topic"] for c in message["channels"]})
                ids = list(self.topics)
                await socket.send(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": i, "channelId": c} for i, c in enumerate(ids)]}))
                if self.probe:
                    await self._try_to_act(socket)
                self.ready.set()
                while not self.stop.is_set():
                    try:
                        message = await asyncio.wait_for(socket.recv(), 0.2)
                    except TimeoutError:
                        continue
                    if isinstance(message, bytes):
                        _, subscription = struct.unpack_from("<BI", message)
                        topic = self.topics[ids[subscription]]
                        self.counts[topic] = self.counts.get(topic, 0) + 1
                    else:
                        self.texts.append(json.loads(message))
        except Exception as error:  # reported by the test
            self.error = error
            self.ready.set()

    async def _try_to_act(self, socket):
        """Everything a client could use to command the robot or change the run."""
        await socket.send(json.dumps({"op": "advertise", "channels": [
            {"id": 1, "topic": "/psdtrace/command", "encoding": "json", "schemaName": "cmd"}]}))
        await socket.send(struct.pack("<BI", 1, 1) + b'{"joint_velocity": [1, 1]}')  # client message data
        await socket.send(json.dumps({"op": "setParameters", "parameters": [{"name": "follower.force_setpoint",
                                                                             "value": 100.0}]}))
        await socket.send(json.dumps({"op": "getParameters", "parameterNames": [], "id": "p"}))
        await socket.send(struct.pack("<BIII", 2, 1, 7, 4) + b"json" + b"{}")  # service call request
        await socket.send(json.dumps({"op": "subscribeConnectionGraph"}))

    def close(self):
        self.stop.set()
        self.thread.join(5.0)


def _wait(predicate, seconds=10.0):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def test_simulate_live_serves_every_channel_and_the_run_is_unchanged():
    cfg = short_config(2.0)
    live = viewer.LiveView(port=0, rate=200.0, contour=cfg.contour_points)
    client = Client(live.url)
    try:
        assert client.error is None and client.subprotocol in SUBPROTOCOLS
        with_live = simulate(cfg, live=live)
        wanted = set(viewer.TOPICS.values()) - {"/psdtrace/scene"}
        assert _wait(lambda: wanted <= set(client.counts)), client.counts
        live.lines(float(with_live["telemetry"]["time"][-1]), {"path/encoder": with_live["truth"]["tool_centre"]})
        assert _wait(lambda: client.counts.get("/psdtrace/scene", 0) >= 2), client.counts
    finally:
        client.close()
        live.close()
    # decimated to the rate in the recording's time: about rate x simulated seconds per channel
    simulated = float(with_live["telemetry"]["time"][-1] - with_live["telemetry"]["time"][0])
    assert client.counts["/psdtrace/joints"] == pytest.approx(200 * simulated, rel=0.05, abs=3)
    without = simulate(cfg)
    for group in ("telemetry", "follower", "truth"):
        assert recording_module.groups_equal(with_live[group], without[group])


def test_the_live_view_is_read_only():
    live = viewer.LiveView(port=0, rate=100.0)
    client = Client(live.url, probe=True)
    try:
        assert client.error is None
        info = next(m for m in client.texts if m["op"] == "serverInfo")
        assert info["capabilities"] == []
        assert not any(m["op"] in ("advertiseServices", "parameterValues") for m in client.texts)
        assert _wait(lambda: sum(m.get("op") in ("status", "serviceCallFailure") for m in client.texts) >= 4)
        refusals = [m for m in client.texts if m.get("op") in ("status", "serviceCallFailure")]
        text = " ".join(m.get("message", "") for m in refusals)
        assert "clientPublish" in text and "parameters" in text and "services" in text
        assert all(m.get("level", 2) == 2 for m in refusals if m["op"] == "status")  # errors
        assert not any(m["op"] == "parameterValues" for m in client.texts)
    finally:
        client.close()
        live.close()


def test_run_live_publishes_from_the_controller_while_the_device_runs(tmp_path):
    from hardware_helpers import EmulatedDevice
    from test_hardware_run import write_config

    from psdtrace.hardware.experiment import run_experiment

    path = write_config(tmp_path, max_duration=0.8)
    cfg = config_module.load(path)
    live = viewer.LiveView(port=0, rate=100.0, contour=cfg.contour_points)
    client = Client(live.url)
    try:
        with EmulatedDevice.of_config(cfg, lockstep=True) as device:
            recording, result, status = run_experiment(cfg, device.path, str(tmp_path / "run.h5"), live=live)
        assert status == 3  # max_duration
        wanted = {"/psdtrace/forces", "/psdtrace/joints", "/psdtrace/follower", "/psdtrace/estimate/encoder",
                  "/psdtrace/psd", "/psdtrace/scene"}
        assert _wait(lambda: wanted <= set(client.counts)), client.counts
    finally:
        client.close()
        live.close()
    assert client.counts["/psdtrace/joints"] <= 100 * 0.8 + 2  # decimated: the loop is not slowed to the viewer


def test_live_cli_options_are_checked(tmp_path):
    result = subprocess.run([sys.executable, "-m", "psdtrace", "simulate", os.path.join(EXAMPLES, "deburring_part.toml"),
                             "--output", str(tmp_path / "r.h5"), "--live", "70000"], capture_output=True, text=True)
    assert result.returncode == 2 and "--live" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r.h5").exists()


def test_run_and_simulate_cli_with_live_complete_and_write_the_recording(tmp_path, capsys):
    from hardware_helpers import EmulatedDevice
    from test_hardware_run import write_config

    from psdtrace.cli import main

    path = write_config(tmp_path, max_duration=0.5)
    with EmulatedDevice.of_config(config_module.load(path), lockstep=True) as device:
        assert main(["run", path, "--port", device.path, "--output", str(tmp_path / "run.h5"), "--live", "0"]) == 3  # max_duration
    assert "live view on ws://127.0.0.1:" in capsys.readouterr().err
    assert len(recording_module.load(tmp_path / "run.h5")["telemetry"]["time"]) == 500
    assert main(["simulate", path, "--output", str(tmp_path / "sim.h5"), "--live", "0", "--live-rate", "20"]) == 3  # max_duration
    assert "live view on ws://127.0.0.1:" in capsys.readouterr().err

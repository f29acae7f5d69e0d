"""``psdtrace bench serial``: the host side of the serial link over a pty.

A device process (this module run as a script, on the pty master) streams protocol frames; the
host opens the pty slave with :class:`~psdtrace.hardware.link.SerialLink` exactly as it opens a
USB serial port, logs every frame to a ``.psdlog`` (the real path) and consumes the queue.

* ``mb_per_s``, ``frames_per_s``: ingest as fast as the device process can write (telemetry
  frames of ``frame_bytes``), wire bytes decoded per wall second.
* ``cpu_fraction``: CPU time of the whole host process (reader thread + psdlog sink + consumer)
  per wall second, while ingesting a paced stream of about 1.2 MB/s (~1 kB telemetry frames,
  above the 1 MB/s goal; the achieved rate is ``paced_mb_per_s``); ``reader_cpu_fraction`` is
  the reader thread alone (``time.thread_time``); ``cpu_fraction_at_max`` the process figure
  during the as-fast-as-possible run.
* ``jitter_ms``: a 1 kHz control loop. The device process sends a telemetry frame every 1 ms
  (absolute deadlines, ``select`` timeouts); the host loop waits for each, answers with a
  command and timestamps the send. ``p50/p99/max`` are of the host's period between
  consecutive command sends, so they include the device's own timing jitter, the pty, the
  reader thread and the queue hand-off; the first 100 periods (start-up) are left out.
  ``latency_ms`` is measured by the device: telemetry sent -> its command back. Both sides run
  under ``SCHED_FIFO`` when the process may (``scheduling`` says which;
  :mod:`psdtrace.hardware.realtime`); ``jitter_ms_default_scheduling`` is the same loop under
  the ordinary scheduler. The device here is a simple responder process (telemetry of 10 PSD
  rows), so the figure is the link's and the loop's, not the plant's.
* ``jitter_ms_emulator``: the same loop against ``psdtrace emulate --pty --realtime`` (the
  simulated plant of the default config in its own process, paced by the emulator's own clock),
  the host answering each telemetry frame with a zero command.
* ``watchdog_trips``: device watchdog stops (the host answered too late: the emulator's motors
  stopped) during the emulator loop; the goal is 0. Both host loops run with Python's garbage
  collector frozen and the process's memory locked where permitted, as ``psdtrace run`` does
  (:func:`psdtrace.hardware.experiment.steady_host_loop`; ``memory_locked`` says whether).
* ``decode_mb_per_s``: the :class:`FrameDecoder` alone on an in-memory stream (no pty, no thread).
* with ``--live``: ``jitter_ms_live`` / ``latency_ms_live``, the same SCHED_FIFO loop while a
  :class:`psdtrace.viewer.LiveView` (Foxglove WebSocket server on 127.0.0.1) polls the loop's
  ticks from its own thread and publishes every channel at 50 Hz to a WebSocket client in a
  process of its own, subscribed to every channel (``live_messages_received``): what a
  connected viewer costs the tick.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import subprocess
import sys
import tempfile
import time
import tty

import numpy as np

from psdtrace.hardware import protocol as p

MAX_RATE_SECONDS = (0.5, 2.0)  # (quick, full)
PACED_SECONDS = (0.5, 3.0)
JITTER_TICKS = (500, 10000)  # (quick, full): the full run is 10 s at 1 kHz
WARMUP_TICKS = 100  # the first 100 control periods (start-up) are not in the jitter figures
PACED_BYTES_PER_S = 1.2e6  # the paced stream for cpu_fraction: above the 1 MB/s goal
PSD_ROWS = 120  # 120 x 4 int16 = 960 B of PSD per frame: ~1 kB frames, ~1 MB/s at 1 kHz


def _telemetry(index: int, rows: int) -> p.Telemetry:
    rng = np.random.default_rng(index)
    return p.Telemetry(
        device_time_us=index * 1000, encoder_counts=np.array([index, -index, 2 * index], np.int32),
        force_adc=np.array([1000 + index % 7, -2000], np.int32),
        psd=rng.integers(-2**15, 2**15, (rows, 4), dtype=np.int16),
    )


# ---------------------------------------------------------------------------------------------
# device side (runs in its own process on the pty master)

def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _device_stream(fd: int, seconds: float, rate: float, rows: int) -> dict:
    """Write telemetry frames for ``seconds``: as fast as possible (rate 0) or at ``rate`` [Hz]."""
    templates = [p.encode_payload(_telemetry(i, rows)) for i in range(16)]
    from cobs import cobs

    def wire(sequence: int) -> bytes:
        return cobs.encode(p.frame_bytes(int(p.MessageType.TELEMETRY), sequence, templates[sequence % 16])) + p.DELIMITER

    batch = 64 if rate == 0 else max(1, int(rate / 100))  # paced: bursts every 10 ms
    sequence = 0
    start = time.perf_counter()
    next_burst = start
    while time.perf_counter() - start < seconds:
        _write_all(fd, b"".join(wire(sequence + i) for i in range(batch)))
        sequence += batch
        if rate:
            next_burst += batch / rate
            delay = next_burst - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
    _write_all(fd, p.encode(p.Stop(p.StopReason.FINISHED), sequence))
    return {"frames": sequence, "seconds": time.perf_counter() - start}


def _device_control(fd: int, ticks: int, period: float, rows: int) -> dict:
    """Send telemetry every ``period`` s, take commands back; measure the round trip."""
    decoder = p.FrameDecoder()
    sent_at: dict[int, float] = {}
    latencies = []
    payloads = [p.encode_payload(_telemetry(i, rows)) for i in range(16)]
    from cobs import cobs

    start = time.perf_counter()
    for tick in range(ticks):
        deadline = start + tick * period
        while True:  # read commands until the deadline
            remaining = deadline - time.perf_counter()
            ready, _, _ = select.select([fd], [], [], max(0.0, remaining))
            if ready:
                now = time.perf_counter()
                for frame in decoder.feed(os.read(fd, 65536)):
                    if isinstance(frame.message, p.Command) and frame.message.reference_sequence in sent_at:
                        latencies.append(now - sent_at.pop(frame.message.reference_sequence))
            if remaining <= 0:
                break
        sent_at[tick] = time.perf_counter()
        _write_all(fd, cobs.encode(p.frame_bytes(int(p.MessageType.TELEMETRY), tick, payloads[tick % 16])) + p.DELIMITER)
    _write_all(fd, p.encode(p.Stop(p.StopReason.FINISHED), ticks))
    end = time.perf_counter() + 0.2
    while time.perf_counter() < end:  # the last commands
        ready, _, _ = select.select([fd], [], [], 0.01)
        if ready:
            now = time.perf_counter()
            for frame in decoder.feed(os.read(fd, 65536)):
                if isinstance(frame.message, p.Command) and frame.message.reference_sequence in sent_at:
                    latencies.append(now - sent_at.pop(frame.message.reference_sequence))
    return {"latencies": latencies, "unanswered": len(sent_at), "decoder_errors": decoder.stats.errors}


def _device_main(argv) -> None:
    mode, fd = argv[0], int(argv[1])
    values = [float(x) for x in argv[2:]]
    if mode == "stream":
        result = _device_stream(fd, values[0], values[1], int(values[2]))
    else:
        from psdtrace.hardware.realtime import realtime_scheduling

        with realtime_scheduling(60) if values[3] else contextlib.nullcontext(False) as granted:
            result = _device_control(fd, int(values[0]), values[1], int(values[2]))
        result["realtime"] = granted
    print(json.dumps(result), flush=True)


# ---------------------------------------------------------------------------------------------
# host side

class _Device:
    """The device process on a fresh pty; ``path`` is the slave for the host to open."""

    def __init__(self, *args):
        self.master, self.slave = os.openpty()
        tty.setraw(self.master)
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)
        self.args = [str(a) for a in args]
        self.process = None

    def start(self):
        self.process = subprocess.Popen(
            [sys.executable, "-c", "import sys; from psdtrace.bench.serial import _device_main; _device_main(sys.argv[1:])",
             self.args[0], str(self.master), *self.args[1:]],
            pass_fds=(self.master,), stdout=subprocess.PIPE, text=True,
        )

    def finish(self) -> dict:
        out, _ = self.process.communicate(timeout=60)
        return json.loads(out.strip().splitlines()[-1])

    def close(self):
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass


def _ingest(seconds: float, rate: float, rows: int) -> dict:
    from psdtrace.hardware.link import SerialLink
    from psdtrace.hardware.psdlog import PsdLogWriter

    device = _Device("stream", seconds, rate, rows)
    with tempfile.TemporaryDirectory() as folder:
        try:
            log = PsdLogWriter(os.path.join(folder, "bench.psdlog"))
            with SerialLink(device.path, queue_size=8192, frame_sink=log.append) as link:
                device.start()
                first = link.receive(timeout=30.0)  # timing starts at the first frame (not at process start-up)
                if first is None:
                    raise RuntimeError("bench serial: the device process sent nothing")
                cpu0, wall0, reader0 = time.process_time(), time.perf_counter(), link.reader_cpu_time
                bytes0 = link.decoder.stats.bytes
                frames = 1
                while True:
                    frame = link.receive(timeout=10.0)
                    if frame is None:
                        raise RuntimeError("bench serial: the device process stopped sending")
                    if isinstance(frame.message, p.Stop):
                        break
                    frames += 1
                wall = time.perf_counter() - wall0
                cpu = time.process_time() - cpu0
                stats = link.stats()
                stats["bytes"] -= bytes0
                stats["reader_cpu_time"] -= reader0
            log.close()
            sent = device.finish()
        finally:
            device.close()
    return {
        "frames": frames, "frames_sent": sent["frames"], "wall": wall, "cpu": cpu, "bytes": stats["bytes"],
        "reader_cpu": stats["reader_cpu_time"], "errors": stats["errors"], "gaps": stats["sequence_gaps"],
    }


class _LiveSubscriber:
    """A live view fed from the bench loop's send times (polled from its own thread), and a
    viewer: a WebSocket client in a process of its own (as Foxglove would be) subscribed to
    every channel, counting the messages it receives."""

    def __init__(self, sends: list):
        from psdtrace.viewer import LiveView

        self.sends = sends
        self.live = LiveView(port=0, rate=50.0, contour=np.array([[0.1, 0.0], [-0.1, 0.0]]))
        self.live.follow(self._tail)
        self.client = subprocess.Popen([sys.executable, "-m", "psdtrace.bench.serial", "--live-client", self.live.url],
                                       stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert self.client.stdout is not None
        ready = self.client.stdout.readline().strip()
        if ready != "subscribed":
            raise RuntimeError(f"bench serial --live: the viewer process did not subscribe (got {ready!r})")

    def _tail(self, first: int, first_psd: int) -> dict:
        times = np.asarray(self.sends[first:], dtype=float)
        n = len(times)
        zeros = np.zeros((n, 2))
        return {"telemetry": {"time": times, "force": zeros, "encoder_joints": zeros, "encoder_tool_centre": zeros},
                "follower": {"force_tared": zeros, "state": np.zeros(n, np.uint8), "in_contact": np.zeros(n, bool),
                             "command_velocity": zeros, "joint_rate_command": zeros},
                "psd": {"time": times, "u": times * 0, "v": times * 0, "intensity": times * 0,
                        "valid": np.ones(n, bool), "status": np.zeros(n, np.uint8), "led": np.zeros(n, np.int32)}}

    def close(self) -> int:
        self.live.close()
        try:
            output, _ = self.client.communicate(input="stop\n", timeout=10.0)
        except subprocess.TimeoutExpired:
            self.client.kill()
            output, _ = self.client.communicate()
        lines = output.strip().splitlines()
        return int(lines[-1]) if lines and lines[-1].isdigit() else 0


def _live_client_main(url: str) -> None:
    """The viewer process: subscribe to every channel, count binary messages until stdin says stop."""
    import threading

    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    stop = threading.Event()
    def wait_for_stop() -> None:
        sys.stdin.readline()
        stop.set()

    threading.Thread(target=wait_for_stop, daemon=True).start()
    received = 0
    with connect(url, subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"]) as socket:  # type: ignore[list-item]
        channels: list = []
        while len(channels) < 5:
            message = socket.recv(timeout=10.0)
            if isinstance(message, str) and json.loads(message).get("op") == "advertise":
                channels += [c["id"] for c in json.loads(message)["channels"]]
        socket.send(json.dumps({"op": "subscribe",
                                "subscriptions": [{"id": i, "channelId": c} for i, c in enumerate(channels)]}))
        print("subscribed", flush=True)
        try:
            while not stop.is_set():
                try:
                    message = socket.recv(timeout=0.2)
                except TimeoutError:
                    continue
                if isinstance(message, bytes):
                    received += 1
        except ConnectionClosed:  # the server stopped at the end of the measurement
            stop.wait(10.0)
    print(received, flush=True)


def _control(ticks: int, period: float, rows: int, realtime: bool, live: bool = False) -> dict:
    from psdtrace.hardware.link import SerialLink
    from psdtrace.hardware.realtime import realtime_scheduling

    from psdtrace.hardware.experiment import steady_host_loop

    device = _Device("control", ticks, period, rows, int(realtime))
    sends: list[float] = []
    subscriber = _LiveSubscriber(sends) if live else None
    try:
        with realtime_scheduling(50) if realtime else contextlib.nullcontext(False) as granted, \
                steady_host_loop(), SerialLink(device.path) as link:
            device.start()
            command = p.Command(joint_velocity=np.zeros(3), led_enable_mask=1)
            while True:
                frame = link.receive(timeout=10.0)
                if frame is None:
                    raise RuntimeError("bench serial: the device process stopped sending")
                if isinstance(frame.message, p.Stop):
                    break
                command.reference_sequence = frame.sequence
                link.send(command)
                sends.append(time.perf_counter())
            stats = link.stats()
        result = device.finish()
    finally:
        device.close()
        received = subscriber.close() if subscriber is not None else 0
    periods = np.diff(np.asarray(sends[WARMUP_TICKS:])) * 1e3
    latencies = np.asarray(result["latencies"]) * 1e3

    def summary(values):
        return {"p50": float(np.percentile(values, 50)), "p99": float(np.percentile(values, 99)), "max": float(values.max())}

    return {"jitter_ms": summary(periods), "latency_ms": summary(latencies), "ticks": len(sends),
            "live_messages_received": received, "realtime": bool(granted and result["realtime"]),
            "unanswered": result["unanswered"], "errors": stats["errors"] + result["decoder_errors"]}


def _control_emulator(ticks: int, realtime: bool) -> dict:
    """The same 1 kHz loop against ``psdtrace emulate --pty`` (the simulated plant of the default
    config, in its own process), answering each telemetry frame with a zero command."""
    import signal

    from psdtrace.hardware.experiment import steady_host_loop
    from psdtrace.hardware.link import SerialLink
    from psdtrace.hardware.realtime import realtime_scheduling

    process = subprocess.Popen([sys.executable, "-m", "psdtrace", "emulate", "--pty", *(["--realtime"] if realtime else [])],
                               stdout=subprocess.PIPE, text=True)
    sends: list[float] = []
    watchdog_trips = 0
    assert process.stdout is not None  # stdout=PIPE
    try:
        path = process.stdout.readline().strip()
        if not path.startswith("/dev/"):
            raise RuntimeError(f"bench serial: psdtrace emulate did not print a pty path (got {path!r})")
        with realtime_scheduling(50) if realtime else contextlib.nullcontext(False) as granted, \
                steady_host_loop() as locked, SerialLink(path) as link:
            info = link.hello(timeout=30.0)
            command = p.Command(joint_velocity=np.zeros(info.joint_count))
            while len(sends) < ticks + WARMUP_TICKS:
                frame = link.receive(timeout=5.0)
                if frame is None:
                    raise RuntimeError("bench serial: the emulator stopped sending")
                if isinstance(frame.message, p.Stop) and frame.message.reason == p.StopReason.WATCHDOG:
                    watchdog_trips += 1
                if isinstance(frame.message, p.Telemetry):
                    command.reference_sequence = frame.sequence
                    link.send(command)
                    sends.append(time.perf_counter())
            link.send(p.Stop())
            stats = link.stats()
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        process.stdout.close()
    periods = np.diff(np.asarray(sends[WARMUP_TICKS:])) * 1e3
    return {"jitter_ms": {"p50": float(np.percentile(periods, 50)), "p99": float(np.percentile(periods, 99)),
                          "max": float(periods.max())},
            "realtime": bool(granted), "errors": stats["errors"], "gaps": stats["sequence_gaps"],
            "watchdog_trips": watchdog_trips, "memory_locked": bool(locked)}


def _decode_only(rows: int, frames: int) -> float:
    stream = b"".join(p.encode(_telemetry(i % 16, rows), i) for i in range(frames))
    decoder = p.FrameDecoder()
    start = time.perf_counter()
    for offset in range(0, len(stream), 4096):
        decoder.feed(stream[offset:offset + 4096])
    elapsed = time.perf_counter() - start
    assert decoder.stats.frames == frames
    return len(stream) / elapsed / 1e6


def run(quick: bool, live: bool = False) -> dict:
    level = 0 if quick else 1
    frame_bytes = len(p.encode(_telemetry(0, PSD_ROWS), 0))
    fast = _ingest(MAX_RATE_SECONDS[level], 0.0, PSD_ROWS)
    paced = _ingest(PACED_SECONDS[level], PACED_BYTES_PER_S / frame_bytes, PSD_ROWS)
    control = _control(JITTER_TICKS[level], 1e-3, 10, realtime=True)
    default = _control(JITTER_TICKS[level], 1e-3, 10, realtime=False)
    emulated = _control_emulator(JITTER_TICKS[level], realtime=True)
    extra = {}
    if live:
        with_live = _control(JITTER_TICKS[level], 1e-3, 10, realtime=True, live=True)
        extra = {"jitter_ms_live": with_live["jitter_ms"], "latency_ms_live": with_live["latency_ms"],
                 "live_messages_received": with_live["live_messages_received"],
                 "frames_lost_live": with_live["unanswered"]}
    return {**extra,
        "mb_per_s": fast["bytes"] / fast["wall"] / 1e6,
        "frames_per_s": (fast["frames"] - 1) / fast["wall"],
        "cpu_fraction": paced["cpu"] / paced["wall"],
        "reader_cpu_fraction": paced["reader_cpu"] / paced["wall"],
        "paced_mb_per_s": paced["bytes"] / paced["wall"] / 1e6,
        "cpu_fraction_at_max": fast["cpu"] / fast["wall"],
        "jitter_ms": control["jitter_ms"],
        "latency_ms": control["latency_ms"],
        "control_ticks": control["ticks"],
        "scheduling": "SCHED_FIFO" if control["realtime"] else "SCHED_OTHER",
        "jitter_ms_default_scheduling": default["jitter_ms"],
        "latency_ms_default_scheduling": default["latency_ms"],
        "jitter_ms_emulator": emulated["jitter_ms"],
        "watchdog_trips": emulated["watchdog_trips"],
        "memory_locked": emulated["memory_locked"],
        "decode_mb_per_s": _decode_only(PSD_ROWS, 500 if quick else 5000),
        "frame_bytes": frame_bytes,
        "frames_lost": (fast["frames_sent"] - fast["frames"]) + (paced["frames_sent"] - paced["frames"]) + control["unanswered"] + default["unanswered"],
        "link_errors": fast["errors"] + paced["errors"] + control["errors"] + default["errors"] + emulated["errors"],
    }


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--device":
        _device_main(sys.argv[2:])
    elif len(sys.argv) > 2 and sys.argv[1] == "--live-client":
        _live_client_main(sys.argv[2])
    else:
        print(json.dumps(run(quick="--quick" in sys.argv), indent=2))

"""``psdtrace run`` and ``psdtrace convert``: the paper's experiment on a device over the link,
recorded so that a crash loses nothing already received.

The control pipeline is the C++ ``Controller`` (the controller half of the in-process closed
loop: encoders -> joints -> tool centre, force counts -> force in robot axes, the PSD chain, the force
follower, joint rates through the Jacobian); this module only moves frames between it and the
link, and files between disk and memory.

A run:

1. opens the port (a missing port is one line, exit status 2, and no file is written);
2. starts ``RUN.psdlog`` (every valid frame received, as its wire bytes, appended as it arrives),
   ``RUN.sent.psdlog`` (every frame sent) and ``RUN.psdlog.json`` (the config text and where it
   came from, so ``convert`` needs nothing else);
3. hello: the device's protocol version and its Info are checked against the config (channel
   counts, formats, rates, encoder counts per revolution, ADC resolutions); a mismatch is one
   line naming every differing field, exit status 2, and nothing has moved;
4. one :class:`TickController` call per telemetry frame, its joint rates sent back, through
   :func:`~psdtrace.hardware.session.run_session`, until the follower ends (end of travel or one
   of its safety stops), ``[run] max_duration`` of device time, Ctrl-C (or SIGTERM), a force
   beyond the host limit, a device stop or error, or a lost link — every way out sends Stop;
5. the HDF5 recording is rebuilt from ``RUN.psdlog`` by :func:`replay` — the same code as
   ``psdtrace convert`` — and written atomically, whatever the reason the run ended.

The host knows only a robot description (``ROBOT.toml``, :mod:`psdtrace.robot_description`); a
simulation config given instead stands for the description it implies
(:func:`~psdtrace.robot_description.robot_from_simulation`).

Exit status: 0 the run reached its end (end of travel); 3 every other end — a safety stop (no
contact found, contact lost, force, a soft limit, link lost, device fault) or max_duration — with
the reason on one line; the recording is still written; 130 Ctrl-C or SIGTERM — the recording is
still written; 2 a bad argument, description, port or device, before anything moved.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import sys
import time
from dataclasses import fields
from typing import TYPE_CHECKING, Dict, List, Optional, Tuple

import numpy as np

from psdtrace import _core
from psdtrace.errors import InputError
from psdtrace.hardware import protocol as p
from psdtrace.hardware.link import LinkError
from psdtrace.hardware.protocol import StopReason

if TYPE_CHECKING:
    from psdtrace.recording import Recording

EXIT_OK = 0
EXIT_FAULT = 3
EXIT_INTERRUPTED = 130

_FAULT_REASONS = (StopReason.FORCE_LIMIT, StopReason.LINK_LOST, StopReason.DEVICE_FAULT, StopReason.WATCHDOG)


class DeviceMismatchError(LinkError, ValueError):
    """The device's Info does not match the run configuration."""


class LogOrderError(InputError):
    """A raw log whose sequence or device time runs backwards (a duplicated chunk, a second
    session appended): refused unless the first part alone is asked for."""


# ---------------------------------------------------------------------------------------------
# files


def log_paths(output: str, log: Optional[str] = None) -> Dict[str, str]:
    """The received log, the sent log and the metadata file of a run recorded to ``output``:
    ``RUN.psdlog`` next to ``RUN.h5`` unless ``log`` is given, ``RUN.sent.psdlog``,
    ``RUN.psdlog.json``."""
    received = os.fspath(log) if log is not None else os.path.splitext(os.fspath(output))[0] + ".psdlog"
    stem = received[: -len(".psdlog")] if received.endswith(".psdlog") else received
    return {"received": received, "sent": stem + ".sent.psdlog", "meta": received + ".json"}


def _write_meta(path: str, meta: dict) -> None:
    from psdtrace import safe_write

    safe_write.write_json(path, meta, indent=1, allow_nan=True, what="log sidecar")


def check_run_outputs(output: str, log: Optional[str], inputs=()) -> Dict[str, str]:
    """The log paths of a run to ``output``, after refusing an output or log that is a directory,
    a device, one of the run's ``inputs`` or another of its outputs (one line each)."""
    from psdtrace import safe_write

    paths = log_paths(output, log)
    inputs = [path for path in inputs if path is not None]
    safe_write.check_output(output, inputs, "recording")
    named = {"recording": output, "raw log": paths["received"], "sent log": paths["sent"], "log sidecar": paths["meta"]}
    for what, path in named.items():
        if what != "recording":
            safe_write.check_output(path, inputs + [output], what)
    seen: Dict[str, str] = {}
    for what, path in named.items():
        key = os.path.realpath(path)
        if key in seen:
            raise safe_write.OutputRefused(f"{path}: the {what} and the {seen[key]} are the same file; give --log PATH")
        seen[key] = what
    return paths


def read_meta(log_path: str, required: bool = False) -> dict:
    """The log's sidecar ``RUN.psdlog.json`` ({} when absent); a damaged one is a ValueError
    naming it when ``required`` (the config must come from it), else it is ignored."""
    meta_path = os.fspath(log_path) + ".json"
    if not os.path.exists(meta_path):
        if required:
            raise FileNotFoundError(f"{meta_path}: no such file (the run's config); give --config CONFIG.toml")
        return {}
    try:
        with open(meta_path, encoding="utf-8") as handle:
            meta = json.load(handle)
        if not isinstance(meta, dict):
            raise ValueError(f"expected a JSON object, got {type(meta).__name__}")
    except (OSError, ValueError) as error:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        if not required:
            return {}
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise ValueError(f"{meta_path}: damaged log sidecar ({reason}); give --config CONFIG.toml") from None
    return meta


def config_from_meta(log_path: str):
    """The robot description a log was recorded with, from its ``.psdlog.json`` (a simulation
    config's relative contour files resolve against the original config's directory)."""
    import tomllib

    from psdtrace.robot_description import description_from_text

    meta_path = os.fspath(log_path) + ".json"
    meta = read_meta(log_path, required=True)
    text = meta.get("config_text")
    if not isinstance(text, str):
        raise ValueError(f"{meta_path}: damaged log sidecar (no string 'config_text'); give --config CONFIG.toml")
    config_path = meta.get("config_path")
    source = config_path if isinstance(config_path, str) else meta_path
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{meta_path}: damaged log sidecar (its config_text is not valid TOML: {error}); "
                         "give --config CONFIG.toml") from None
    return description_from_text(text, source, base_dir=os.path.dirname(os.path.abspath(source)))


def info_from_meta(meta: dict) -> Optional[p.Info]:
    """The device's Info saved in a sidecar (``device_info``), or None if absent or damaged."""
    values = meta.get("device_info")
    if not isinstance(values, dict):
        return None
    try:
        values = dict(values)
        values["psd_format"] = p.PsdFormat[values["psd_format"]] if isinstance(values.get("psd_format"), str) \
            else values.get("psd_format", p.PsdFormat.RAW_INT16)
        values["encoder_counts_per_revolution"] = np.asarray(values["encoder_counts_per_revolution"], np.uint32)
        known = {item.name for item in fields(p.Info)}
        return p.Info(**{key: value for key, value in values.items() if key in known})
    except (KeyError, TypeError, ValueError, OverflowError):
        return None


def info_dict(info: p.Info) -> dict:
    """The device's Info as plain JSON values."""
    values = {}
    for item in fields(info):
        value = getattr(info, item.name)
        if isinstance(value, np.ndarray):
            value = value.tolist()
        elif hasattr(value, "name"):
            value = value.name
        values[item.name] = value
    return values


# ---------------------------------------------------------------------------------------------
# the device against the config


def host_description(cfg):
    """The RobotDescription of ``cfg`` (a RobotDescription, a simulation Config, a path or a dict)."""
    from psdtrace.robot_description import load_host_description

    return load_host_description(cfg)


def expected_info(cfg) -> dict:
    """What a device must report in its Info for this description (field -> (value, key))."""
    robot = host_description(cfg)
    o = robot.options
    chain = o.psd
    names = robot.joint_names
    expected = {
        "encoder_counts_per_revolution": ([int(j.encoder_counts_per_revolution) for j in o.joints],
                                          "joints." + "/".join(names) + " encoder_counts_per_revolution"),
        "force_channel_count": (2, "the 2-axis force sensor"),
        "force_adc_bits": (int(o.force_sensor.adc_bits), "force_sensor.adc_bits"),
        "psd_channel_count": (4, "the 4-electrode PSD"),
        "led_slot_count": (int(chain.led_count), "psd.led_count"),
        "control_rate": (float(o.run.control_rate), "run.control_rate"),
        "led_modulation_frequency": (float(chain.modulation_frequency), "psd.modulation_frequency"),
        "psd_samples_per_slot": (int(chain.samples_per_slot), "psd.samples_per_slot"),
    }
    simulation = robot.simulation
    if simulation is not None:  # a simulation config also says what the device streams
        fast = bool(simulation.plant.fast_psd)
        expected["psd_format"] = (p.PsdFormat.AMPLITUDE_FLOAT32.name if fast else p.PsdFormat.RAW_INT16.name,
                                  f'run.psd_mode = "{"fast" if fast else "full"}"')
        if not fast:
            expected["psd_adc_bits"] = (int(simulation.plant.camera.adc_bits), "psd.adc_bits")
            expected["psd_sample_rate"] = (float(chain.sample_rate), "psd sample rate")
    return expected


def check_info(info: p.Info, cfg, port: str = "the device") -> None:
    """Raise :class:`DeviceMismatchError` (one line, every differing field) unless the device's
    Info matches what the config describes."""
    actual = info_dict(info)
    problems = []
    expected = expected_info(cfg)
    if "psd_format" not in expected and info.psd_format == p.PsdFormat.RAW_INT16:
        expected["psd_sample_rate"] = (float(host_description(cfg).options.psd.sample_rate), "psd.sample_rate")
    for name, (want, key) in expected.items():
        have = actual[name]
        if isinstance(want, float):
            same = isinstance(have, (int, float)) and math.isclose(float(have), want, rel_tol=1e-9, abs_tol=1e-12)
        else:
            same = have == want
        if not same:
            problems.append(f"{name} is {have} on the device, {want} in the config ({key})")
    if problems:
        raise DeviceMismatchError(f"device on {port} does not match {host_description(cfg).source}: " + "; ".join(problems))


# ---------------------------------------------------------------------------------------------
# one tick


class TickController:
    """The C++ Controller (built from the robot description) fed from telemetry frames, with the
    in-process run's end rule: the run ends after the tick on which the controller stops (end of
    travel or a safety stop) or the ``ceil(max_duration * control_rate)``-th tick. Every tick is
    appended to ``record`` (a ``ControllerRecord``, the optional sink beside the tick)."""

    def __init__(self, cfg, info: p.Info, chain_options=None, calibration=None, force_offset=None):
        from psdtrace.simulate import attach_estimator

        robot = host_description(cfg)
        self.robot = robot
        self.core = _core.Controller(robot.controller_options())
        if chain_options is not None:  # e.g. the preflight's measured dark offsets and min_intensity
            self.core.set_chain_options(chain_options)
        if force_offset is not None:  # the preflight's force tare, off contact [counts]
            self.core.set_force_offset(force_offset)
        self.record = _core.ControllerRecord()
        #: "estimate" (the online estimator with the calibration; the default) or "encoder"
        self.position_reference = attach_estimator(self.core, robot.simulation if robot.simulation is not None
                                                   else robot, calibration, robot)
        self.max_ticks = int(math.ceil(robot.options.run.max_duration * robot.options.run.control_rate))
        self.fast = info.psd_format == p.PsdFormat.AMPLITUDE_FLOAT32
        self.chain = self.core.chain_options
        self.led_count = max(1, int(self.chain.led_count))
        self.led_mask = (1 << self.led_count) - 1  # every LED lit (the command's LED enable mask)
        self.ticks = 0
        self.info = info

    def check(self, frame: p.Frame) -> None:
        """Raise :class:`~psdtrace.hardware.session.MalformedFrame` (one line naming the frame)
        unless the telemetry matches the device's Info: joint, force and PSD channel counts,
        the PSD format, finite amplitudes."""
        from psdtrace.hardware.session import MalformedFrame

        message, info = frame.message, self.info
        if not isinstance(message, p.Telemetry):
            raise MalformedFrame(f"malformed telemetry frame (sequence {frame.sequence}): a {type(message).__name__} message")
        problems = []
        if message.encoder_counts.shape[0] != info.joint_count:
            problems.append(f"{message.encoder_counts.shape[0]} encoder counts, the Info says {info.joint_count} joints")
        if message.force_adc.shape[0] != info.force_channel_count:
            problems.append(f"{message.force_adc.shape[0]} force values, the Info says {info.force_channel_count} channels")
        if message.psd.shape[0] and message.psd.shape[1] != info.psd_channel_count:
            problems.append(f"{message.psd.shape[1]} PSD channels, the Info says {info.psd_channel_count}")
        if message.psd.shape[0]:
            want = np.float32 if self.fast else np.int16
            if message.psd.dtype != want:
                problems.append(f"PSD block of {message.psd.dtype}, the Info says {info.psd_format.name}")
            elif self.fast and not np.all(np.isfinite(message.psd)):
                problems.append("non-finite PSD amplitudes")
        if problems:
            raise MalformedFrame(f"malformed telemetry frame (sequence {frame.sequence}): " + "; ".join(problems))

    @property
    def finished(self) -> bool:
        return bool(self.core.finished) or self.ticks >= self.max_ticks

    @property
    def end_reason(self) -> str:
        if self.core.finished:
            return "end of travel" if self.core.stop == _core.ControlStop.end_of_travel else self.core.stop_message
        if self.ticks >= self.max_ticks:
            return "max_duration reached"
        return ""

    @property
    def safety_stop(self) -> bool:
        """The controller stopped on a safety stop (follower, soft limit, ...), not at the end of travel."""
        return bool(self.core.safety_stop)

    @property
    def reached_end(self) -> bool:
        return self.core.stop == _core.ControlStop.end_of_travel

    def step(self, telemetry: p.Telemetry) -> np.ndarray:
        """One tick from one telemetry frame; the joint rates to command [rad/s]."""
        encoders = telemetry.encoder_counts.astype(np.int64)
        forces = telemetry.force_adc.astype(np.int32)
        if self.fast:  # one row per LED slot, numbered from psd_first_sample; LEDs lit in turn
            rows = telemetry.psd.shape[0]
            slots = int(telemetry.psd_first_sample) + np.arange(rows, dtype=np.int64)
            leds = _core.slot_led(self.chain, int(telemetry.led_slot) + np.arange(rows, dtype=np.int64))
            rates = self.core.step(telemetry.device_time, encoders, forces, None, telemetry.psd.astype(np.float64),
                                   leds, np.asarray(_core.slot_time(self.chain, slots), np.float64), record=self.record)
        else:
            rates = self.core.step(telemetry.device_time, encoders, forces, np.ascontiguousarray(telemetry.psd),
                                   record=self.record)
        self.ticks += 1
        return np.asarray(rates, dtype=np.float64)

    def __call__(self, frame: p.Frame) -> Optional[p.Command]:
        """``run_session``'s controller: a Command answering ``frame``, or None once finished."""
        self.check(frame)
        rates = self.step(frame.telemetry)
        if self.finished:
            return None
        return p.Command(rates, led_enable_mask=self.led_mask, reference_sequence=frame.sequence)


# ---------------------------------------------------------------------------------------------
# the recording, from the log


class RecordingBuilder:
    """A :func:`psdtrace.hardware.psdlog.convert` writer: runs a fresh :class:`TickController`
    over the logged telemetry (in log order, up to the end rule) and builds the Recording —
    ``telemetry``, ``psd``, ``follower`` as ``psdtrace simulate`` writes them, plus ``device``
    (per tick: sequence, device time, status bits, LED slot, PSD first sample and rows, whether a
    command answered it and which) and ``device_stops`` (the device's Stop messages)."""

    def __init__(self, cfg, port: str = "the device", sent_commands: Optional[Dict[int, np.ndarray]] = None,
                 backwards: str = "refuse", source: str = "log", preflight: Optional[dict] = None,
                 calibration=None):
        self.preflight = preflight  # the run's preflight (hardware.preflight.PreflightResult.to_meta())
        if backwards not in ("refuse", "first"):
            raise ValueError(f"backwards must be 'refuse' or 'first' (got {backwards!r})")
        self.backwards = backwards  #: a log whose sequence or time runs backwards: refuse it, or keep the first part
        self.source = source
        self.frames_seen = 0
        self.backwards_at: Optional[int] = None  # frame index where the log ran backwards
        self.frames_after_break = 0
        self.end_note = ""  # why the replay stopped early (a malformed frame, a host error, the log running backwards)
        self._last_sequence: Optional[int] = None
        self._last_time_us: Optional[int] = None
        self._telemetry_seen = False
        self.cfg = cfg
        self.calibration = calibration
        self.port = port
        self.sent_commands = sent_commands
        self.controller: Optional[TickController] = None
        self.info: Optional[p.Info] = None
        self.device: Dict[str, list] = {key: [] for key in (
            "sequence", "device_time_us", "status", "led_slot", "psd_first_sample", "psd_rows")}
        self.stops: Dict[str, list] = {"after_tick": [], "reason": []}
        self.errors: List[str] = []
        self.ignored_telemetry = 0  # telemetry after the end rule (the device ran on until the Stop)
        self.psd_sample_gaps = 0
        self._next_psd_sample: Optional[int] = None
        self.summary: dict = {}
        self.recording: Optional[Recording] = None

    def begin(self, info: p.Info, header) -> None:
        check_info(info, self.cfg, self.port)
        self.info = info
        self.controller = TickController(self.cfg, info, chain_options=_preflight_chain(self.cfg, self.preflight),
                                         calibration=self.calibration, force_offset=_preflight_tare(self.preflight))

    def _begun(self) -> Tuple[TickController, p.Info]:
        """The replay's controller and the device's Info (set by :meth:`begin`, which
        :func:`~psdtrace.hardware.psdlog.convert` calls before any other frame)."""
        if self.controller is None or self.info is None:
            raise ValueError(f"{self.source}: a frame before the device's Info")
        return self.controller, self.info

    def _order_problem(self, frame: p.Frame) -> str:
        """Why ``frame`` cannot follow the frames before it ("" if it can)."""
        message = frame.message
        if isinstance(message, p.Info):
            return "a second session (a new Info) starts" if self._telemetry_seen else ""
        if self._last_sequence is not None and frame.sequence <= self._last_sequence \
                and self._last_sequence - frame.sequence < 2 ** 31:  # (not a 32-bit wrap)
            return f"the sequence runs backwards ({frame.sequence} after {self._last_sequence})"
        if isinstance(message, p.Telemetry) and self._last_time_us is not None \
                and message.device_time_us < self._last_time_us:
            return f"the device time runs backwards ({message.device_time_us} us after {self._last_time_us} us)"
        return ""

    def append(self, frame: p.Frame) -> None:
        index = self.frames_seen
        self.frames_seen += 1
        if self.backwards_at is not None:
            self.frames_after_break += 1
            return
        problem = self._order_problem(frame)
        if problem:
            what = (f"{self.source}: {problem} at frame {index + 1} after the Info (a duplicated chunk or a second "
                    "session appended)")
            if self.backwards == "refuse":
                raise LogOrderError(f"{what}; give --first-session to convert the frames before it")
            self.backwards_at = index
            self.frames_after_break = 1
            self.end_note = f"{problem} at frame {index + 1}: the later frames are not in this recording"
            return
        self._last_sequence = frame.sequence
        message = frame.message
        controller, _ = self._begun()
        if isinstance(message, p.Info):  # hello answered twice before any telemetry
            return
        if isinstance(message, p.Stop):
            self.stops["after_tick"].append(controller.ticks)
            self.stops["reason"].append(int(message.reason))
            return
        if isinstance(message, p.Error):
            self.errors.append(f"{getattr(message.code, 'name', message.code)}: {message.text}")
            return
        if not isinstance(message, p.Telemetry):
            return
        self._telemetry_seen = True
        self._last_time_us = int(message.device_time_us)
        if controller.finished or self.end_note:
            self.ignored_telemetry += 1
            return
        try:  # a frame the live run could not take ended it there: so does the replay
            controller.check(frame)
            controller.step(message)
        except Exception as error:  # noqa: BLE001 - the recording keeps every tick before it
            self.end_note = str(error).splitlines()[0] if str(error) else type(error).__name__
            self.ignored_telemetry += 1
            return
        if self._next_psd_sample is not None and message.psd_first_sample != self._next_psd_sample:
            self.psd_sample_gaps += 1
        self._next_psd_sample = int(message.psd_first_sample) + int(message.psd.shape[0])
        device = self.device
        device["sequence"].append(frame.sequence)
        device["device_time_us"].append(message.device_time_us)
        device["status"].append(int(message.status))
        device["led_slot"].append(message.led_slot)
        device["psd_first_sample"].append(message.psd_first_sample)
        device["psd_rows"].append(message.psd.shape[0])

    def finish(self, summary: dict) -> None:
        from psdtrace.recording import Recording

        self.summary = summary
        controller, info = self._begun()
        groups = dict(controller.record.to_dict())
        device: Dict[str, np.ndarray] = {
            "sequence": np.asarray(self.device["sequence"], np.int64),
            "device_time_us": np.asarray(self.device["device_time_us"], np.uint64),
            "status": np.asarray(self.device["status"], np.uint8),
            "led_slot": np.asarray(self.device["led_slot"], np.uint8),
            "psd_first_sample": np.asarray(self.device["psd_first_sample"], np.uint64),
            "psd_rows": np.asarray(self.device["psd_rows"], np.int32),
        }
        if self.sent_commands is not None:
            sent = np.full((len(device["sequence"]), controller.core.joint_count), np.nan)
            for row, sequence in enumerate(device["sequence"]):
                rates = self.sent_commands.get(int(sequence))
                if rates is not None:
                    sent[row] = rates
            device["commanded"] = ~np.isnan(sent[:, 0])
            device["sent_joint_velocity"] = sent
        groups["device"] = device
        groups["device_stops"] = {key: np.asarray(values, np.int64) for key, values in self.stops.items()}
        if self.preflight is not None:
            from psdtrace.hardware.preflight import PreflightResult

            groups["preflight"] = PreflightResult.from_meta(self.preflight).group()
        robot = controller.robot
        simulation = robot.simulation
        times = groups["telemetry"]["time"]
        tips = groups["telemetry"]["encoder_tool_centre"]
        attrs = {
            "source": "device",
            "device_id": info.device_id,
            "firmware_version": info.firmware_version,
            "port": self.port,
            "end_reason": controller.end_reason or self.end_note or "log ended",
            "replay_note": self.end_note,
            "log_frames_after_break": int(self.frames_after_break),
            "control_stop": controller.core.stop.name,
            "safety_stop": not controller.reached_end,
            "robot_description": robot.kind,
            "joint_names": ",".join(robot.joint_names),
            "control_rate": float(robot.options.run.control_rate),
            "psd_mode": "fast" if info.psd_format == p.PsdFormat.AMPLITUDE_FLOAT32 else "full",
            "follower_states": ",".join(state.name for state in _core.FollowerState.__members__.values()),
            "device_seconds": float(times[-1] - times[0]) if len(times) else 0.0,
            "start_y": float(tips[0, 0]) if len(tips) else float("nan"),
            "start_z": float(tips[0, 1]) if len(tips) else float("nan"),
            "tool_radius": float(robot.options.tool_radius),
            "end_y": float(robot.options.follower.end_y),
            "log_frames": int(summary["frames"]),
            "log_sequence_gaps": int(summary["sequence_gaps"]),
            "log_rejected": int(summary["rejected"]),
            "log_truncated_tail_bytes": int(summary["truncated_tail_bytes"]),
            "telemetry_after_end": int(self.ignored_telemetry),
            "psd_sample_gaps": int(self.psd_sample_gaps),
        }
        if simulation is not None:  # labels of the simulation config the description came from
            attrs["seed"] = int(simulation.plant.seed)
            attrs["contour"] = simulation.contour_name
        texts = {"config": robot.text, "device_info": json.dumps(info_dict(info))}
        if self.errors:
            texts["device_errors"] = "\n".join(self.errors)
        self.recording = Recording(groups=groups, attrs=attrs, texts=texts)


def _preflight_chain(cfg, preflight: Optional[dict]):
    """The PSD chain options of a run with this preflight (None: the config's own)."""
    if preflight is None:
        return None
    from psdtrace.hardware.preflight import PreflightResult

    return PreflightResult.from_meta(preflight).chain_options(host_description(cfg).options.psd)


def _preflight_tare(preflight: Optional[dict]):
    """The force sensor's zero reading a preflight measured off contact [counts] (None: the
    description's ``offset_counts``)."""
    if preflight is None:
        return None
    return [float(x) for x in preflight["force_tare_counts"]]


def sent_commands(path: str) -> Dict[int, np.ndarray]:
    """reference_sequence -> joint velocity of the first Command answering it, from a sent log."""
    from psdtrace.hardware.psdlog import PsdLogReader

    commands: Dict[int, np.ndarray] = {}
    for message in PsdLogReader(path).messages():
        if isinstance(message, p.Command):
            commands.setdefault(int(message.reference_sequence), np.array(message.joint_velocity, np.float64))
    return commands


def replay(log_path, cfg=None, sent_log: Optional[str] = None, port: Optional[str] = None, calibration=None,
           backwards: str = "refuse"):
    """The Recording of a run, rebuilt from its ``.psdlog`` (a truncated last frame is skipped).

    ``cfg``: the run's Config (default: the log's ``.psdlog.json``); ``sent_log``: the frames
    sent (default: ``RUN.sent.psdlog`` beside it, if present) to mark which ticks were answered.
    A damaged Info frame is replaced by the sidecar's copy of the device's Info. ``backwards``:
    a log whose sequence or device time runs backwards (a duplicated chunk, a second session
    appended) is refused with :class:`LogOrderError` (``"refuse"``), or only its part before
    that point is converted (``"first"``; the recording's ``replay_note`` says so).
    """
    from psdtrace.hardware import psdlog

    log_path = os.fspath(log_path)
    if not os.path.exists(log_path):
        raise FileNotFoundError(f"{log_path}: no such log")
    meta = read_meta(log_path, required=False)
    if cfg is None:
        cfg = config_from_meta(log_path)
    if sent_log is None:
        candidate = log_paths(log_path, log_path)["sent"]
        sent_log = candidate if os.path.exists(candidate) else None
    commands = sent_commands(sent_log) if sent_log is not None else None
    if calibration is None and meta.get("calibration") is not None:
        from psdtrace import calibration as calibration_module

        calibration = calibration_module.from_dict(meta["calibration"], where=f"{log_path}.json calibration")
    builder = RecordingBuilder(cfg, port or meta.get("port", "the device"), commands, preflight=meta.get("preflight"),
                               calibration=calibration,
                               backwards=backwards,
                               source=log_path)
    summary = psdlog.convert(log_path, builder, info=info_from_meta(meta))
    recording = builder.recording
    assert recording is not None  # convert() calls finish()
    if summary.get("info_from_sidecar"):
        recording.attrs["info_from_sidecar"] = True
    document = calibration.to_dict() if calibration is not None else meta.get("calibration")
    if document is not None:
        recording.texts["calibration"] = json.dumps(document)
    return recording


# ---------------------------------------------------------------------------------------------
# psdtrace run


EXIT_TERMINATED = 143  # SIGTERM: 128 + 15


class _Signals:
    """SIGINT and SIGTERM raise KeyboardInterrupt while the session runs (``received`` says
    which came); while the recording is being written they only print a note (the write is not
    cut short)."""

    def __init__(self):
        self.finalising = False
        self.previous = {}
        self.received: Optional[int] = None

    def _handler(self, signum, frame):
        if self.finalising:
            print("psdtrace: writing the recording, please wait", file=sys.stderr, flush=True)
            return
        if self.received is None:
            self.received = signum
        raise KeyboardInterrupt

    def __enter__(self):
        import threading

        if threading.current_thread() is threading.main_thread():
            for number in (signal.SIGINT, signal.SIGTERM):
                self.previous[number] = signal.signal(number, self._handler)
        return self

    def __exit__(self, *exc):
        for number, handler in self.previous.items():
            signal.signal(number, handler)


def _remove(paths) -> None:
    for path in paths:
        try:
            os.remove(path)
        except OSError:
            pass


class RunFiles:
    """The files of one run, written so that nothing of a previous run is lost before the new one
    has started: the raw logs are written under temporary names in their directory until the
    device has answered hello and matched the config (:meth:`started`); then they are renamed
    into place (replacing a previous run's logs only with ``overwrite``), the sidecar is written,
    and a previous recording at ``output`` is removed. A failed hello (:meth:`discard`) leaves
    the previous files untouched. From then on the logs are kept on every way out."""

    def __init__(self, output: str, log: Optional[str], overwrite: bool, inputs=()):
        from psdtrace.hardware.psdlog import TO_DEVICE, PsdLogWriter

        self.output = os.fspath(output)
        self.paths = self.check(self.output, log, overwrite, inputs)
        self.staging = {key: self._staging_name(self.paths[key]) for key in ("received", "sent")}
        self.received = PsdLogWriter(self.staging["received"])
        try:
            self.sent = PsdLogWriter(self.staging["sent"], direction=TO_DEVICE)
        except BaseException:
            self.received.close()
            _remove([self.staging["received"]])
            raise
        self.is_started = False

    @staticmethod
    def check(output: str, log: Optional[str], overwrite: bool, inputs=()) -> Dict[str, str]:
        """The run's paths, after refusing bad outputs (:func:`check_run_outputs`) and, without
        ``overwrite``, an existing recording or raw log (one line, before anything is opened)."""
        paths = check_run_outputs(output, log, inputs)
        if not overwrite:
            for path in (output, paths["received"], paths["sent"]):
                if os.path.lexists(path):
                    raise FileExistsError(f"{path} already exists (remove it, give another --output or --log, "
                                          "or --overwrite)")
        return paths

    @staticmethod
    def _staging_name(path: str) -> str:
        directory, name = os.path.split(os.path.abspath(path))
        return os.path.join(directory, f".{name}.{os.getpid()}.starting")

    def started(self, meta: dict) -> None:
        """The device answered hello and matches: the new logs replace the previous run's."""
        for key in ("received", "sent"):
            os.replace(self.staging[key], self.paths[key])
            getattr(self, key).path = self.paths[key]
        self.is_started = True
        _write_meta(self.paths["meta"], meta)
        if os.path.lexists(self.output):  # the previous recording belongs to the logs just replaced
            os.remove(os.path.realpath(self.output))

    def close(self) -> None:
        for writer in (self.received, self.sent):
            try:
                writer.close()
            except OSError:
                pass

    def discard(self) -> None:
        """Nothing moved (hello failed): remove the new, unstarted logs; keep everything else."""
        self.close()
        if not self.is_started:
            _remove(self.staging.values())


def _run_status(result, live: Optional[TickController], signals: _Signals) -> int:
    if result.reason == StopReason.USER_INTERRUPT:
        return EXIT_TERMINATED if signals.received == signal.SIGTERM else EXIT_INTERRUPTED
    if result.error or result.reason in _FAULT_REASONS or (live is not None and not live.reached_end):
        return EXIT_FAULT  # every safety stop, and a run that did not reach the end of travel
    return EXIT_OK


class RunOutcome:
    """What ``run`` did: the recording (None if it could not be rebuilt from the log), the
    session result, the exit status, and ``note``: why the recording is missing, if it is."""

    def __init__(self, recording, result, status: int, note: str = ""):
        self.recording, self.result, self.status, self.note = recording, result, status, note

    def __iter__(self):  # (recording, result, status), as run_experiment always returned
        return iter((self.recording, self.result, self.status))


def run_experiment(cfg, port: str, output: str, log: Optional[str] = None, force_limit: Optional[float] = None,
                   overwrite: bool = False, hello_timeout: Optional[float] = None,
                   telemetry_timeout: Optional[float] = None, calibration=None, inputs=(), preflight: bool = True,
                   live=None):
    """``psdtrace run``: returns a :class:`RunOutcome`, which unpacks as ``(recording,
    session_result, exit_status)`` (see the module docstring). ``cfg``: the robot description (or
    a simulation config: the description it implies). ``force_limit`` [N]: host-side stop on any
    force channel beyond it (default 90 % of the force sensor's full scale); timeouts default to
    the description's [serial]; ``calibration``: the PSD camera's calibration map, kept beside the
    log and in the recording; ``inputs``: the command's input files, which no output may be;
    ``preflight``: measure the PSD dark offsets with the LEDs off and tare the force sensor first
    (hardware.preflight, its own session, not in the run's log; its result is in the log's
    metadata and the recording's ``preflight`` group). ``live``: a
    :class:`psdtrace.viewer.LiveView` that polls the controller's new ticks from its own thread
    (the tick never waits on it).

    Every way out after hello (the end of the run, a safety stop, Ctrl-C, SIGTERM, a lost link,
    an exception in the controller) sends Stop, keeps the raw logs and writes the recording
    rebuilt from them; a failed hello leaves no new file and the previous run's files intact."""
    from psdtrace import recording as recording_module
    from psdtrace.hardware.link import SerialLink
    from psdtrace.hardware.session import run_session

    cfg = host_description(cfg)
    options = session_options(cfg, hello_timeout, telemetry_timeout, force_limit)
    inputs = [path for path in inputs if path is not None]
    RunFiles.check(output, log, overwrite, inputs)  # before the port: a bad output moves nothing

    link = SerialLink(port, baudrate=int(cfg.serial.baud_rate))  # a missing port raises here, before any file exists
    try:
        measured = _run_preflight(link, cfg, port, options) if preflight else None  # before any file
        files = RunFiles(output, log, overwrite, inputs)
    except BaseException:
        link.close()
        raise
    paths = files.paths
    holder: Dict[str, TickController] = {}
    started = time.perf_counter()
    meta = {"config_path": os.path.abspath(cfg.source) if os.path.exists(cfg.source) else cfg.source,
            "config_text": cfg.text, "port": port, "started_unix": time.time(),
            "calibration": calibration.to_dict() if calibration is not None else None, "preflight": measured}
    link.frame_sink, link.sent_sink = files.received.append, files.sent.append

    def on_info(info: p.Info) -> None:
        check_info(info, cfg, port)
        holder["controller"] = TickController(cfg, info, chain_options=_preflight_chain(cfg, measured),
                                               calibration=calibration, force_offset=_preflight_tare(measured))
        files.started({**meta, "device_info": info_dict(info)})
        if live is not None:
            live.follow(holder["controller"].record.tail)

    with _Signals() as signals:
        try:
            with steady_host_loop():
                result = run_session(link, lambda frame: holder["controller"](frame), options, on_info=on_info)
        except BaseException:
            link.close()
            files.discard()  # hello failed: nothing moved; a previous run's files are untouched
            raise
        signals.finalising = True
        link.close()
        files.close()
        wall = time.perf_counter() - started
        live = holder.get("controller")
        status = _run_status(result, live, signals)
        try:
            recording = replay(paths["received"], cfg, paths["sent"], port, backwards="first")
            recording.attrs.update(
                session_reason=result.reason_name, session_detail=result.detail,
                stop_confirmed=bool(result.stop_confirmed), wall_seconds=float(wall),
                device_watchdog_stops=int(result.device_watchdog_stops),
                commands_sent=int(result.commands_sent), live_ticks=int(live.ticks if live else 0))
            if result.error:
                recording.attrs["session_error"] = result.error
            recording.texts["link_stats"] = json.dumps(result.link_stats)
            recording_module.save(output, recording, inputs=[*inputs, *paths.values()])
        except Exception as error:  # noqa: BLE001 - the raw log is kept: convert it later
            reason = str(error).splitlines()[0] if str(error) else type(error).__name__
            note = (f"recording not written ({reason}); the raw log {paths['received']} is kept: "
                    f"psdtrace convert {paths['received']} --output RUN.h5")
            from psdtrace.safe_write import DiskFullError

            return RunOutcome(None, result, 1 if isinstance(error, DiskFullError) else EXIT_FAULT, note)
    return RunOutcome(recording, result, status)


def session_options(robot, hello_timeout: Optional[float] = None, telemetry_timeout: Optional[float] = None,
                    force_limit: Optional[float] = None):
    """The session's options for a robot description: its ``[serial]`` timeouts (unless given)
    and the host-side force stop at ``force_limit`` [N] (default 90 % of the sensor's full scale)
    in ADC counts."""
    from psdtrace.hardware.session import SessionOptions

    robot = host_description(robot)
    sensor = robot.options.force_sensor
    lsb = _core.force_lsb(sensor)  # [N per count]
    hello_timeout = robot.serial.hello_timeout if hello_timeout is None else hello_timeout
    telemetry_timeout = robot.serial.telemetry_timeout if telemetry_timeout is None else telemetry_timeout
    limit_newtons = 0.9 * sensor.full_scale if force_limit is None else float(force_limit)
    if not (math.isfinite(limit_newtons) and limit_newtons > 0):
        raise ValueError(f"--force-limit must be > 0 N and finite (got {limit_newtons:g})")
    return SessionOptions(hello_timeout=hello_timeout, telemetry_timeout=telemetry_timeout,
                          force_limit_adc=int(limit_newtons / lsb))


def _run_preflight(link, cfg, port, session_options) -> dict:
    """PSD dark offsets with the LEDs off and the force tare (hardware.preflight), as its own
    session before the run's; the result as the log's metadata records it."""
    from psdtrace.hardware.preflight import PreflightOptions, run_preflight

    robot = host_description(cfg)
    result = run_preflight(link, robot.options.psd, PreflightOptions(min_intensity=robot.fixed_min_intensity),
                           session_options,
                           check_info=lambda info: check_info(info, cfg, port))
    return result.to_meta()


@contextlib.contextmanager
def steady_host_loop():
    """The host loop's timing guard: Python's garbage collector frozen and disabled (no
    collection pause mid-run; what exists is moved out of its generations), the process's
    memory locked in RAM where permitted (``mlockall``: no page fault on a swapped-out page),
    and the interpreter's thread switch interval cut to ``SWITCH_INTERVAL`` (a thread woken by
    its frame — the link's reader, the loop — waits at most that long for the GIL instead of
    Python's 5 ms). All are restored afterwards. Yields whether the memory lock was granted."""
    import gc

    from psdtrace.hardware.realtime import lock_memory

    gc.collect()
    gc.freeze()
    was_enabled = gc.isenabled()
    gc.disable()
    switch_interval = sys.getswitchinterval()
    sys.setswitchinterval(SWITCH_INTERVAL)
    try:
        with lock_memory() as locked:
            yield locked
    finally:
        sys.setswitchinterval(switch_interval)
        if was_enabled:
            gc.enable()
        gc.unfreeze()


#: the GIL switch interval during a real-time loop [s]: a tenth of the 1 ms control period
SWITCH_INTERVAL = 1e-4

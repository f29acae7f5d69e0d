"""Design studies: many simulated runs over a grid of parameters and seeds (``psdtrace sweep``).

A sweep file (TOML)::

    base = "paper_sinusoid.toml"   # a simulation config (path relative to this file), or a [base] table
    seeds = [1, 2, 3]              # or: seeds = 5  (1..5)
    random_seed = 0                # seeds the [random] draws (default 0)
    [grid]                         # every combination of these values
    "robot.pan.deadband_plus" = [0.02, 0.05, 0.08]
    [random]                       # uniform samples, drawn reproducibly from `random_seed`
    "follower.travel_speed" = { min = 0.004, max = 0.016, count = 4 }   # log = true for a log scale
    [linked]                       # keys set from an axis value: scale * value + offset
    "robot.pan.deadband_minus" = { from = "robot.pan.deadband_plus", scale = -1.0 }

Keys address the simulation config as ``section.key`` (``run.seed`` is set by ``seeds``):
``robot.pan.deadband_plus`` is ``[robot.pan] deadband_plus``. Every ``[random]`` key is an
axis of ``count`` values drawn once; the runs are every combination of all axes' values, times
every seed. Each run (:func:`run_one`, a pure function of its inputs) simulates, recovers the
contour with every method of ``psdtrace.recovery.METHODS`` and measures each against the true
contour over the traced span with every metric of ``psdtrace metrics``.

Results (:class:`ResultStore`): one Parquet table, a row per run: the axis keys as written,
``seed``, ``<method>_<metric>`` [m], ``end_reason``, ``error`` (empty when the run succeeded),
``simulated_seconds``, ``wall_seconds`` and ``run_id`` (the run's inputs as canonical JSON).
Rows are appended as runs finish to part files in ``OUTPUT.parts/`` (each written atomically);
the table itself is written atomically once every run is done, and the parts removed. A sweep
started again with the same output reads the table and the parts and skips the runs they hold.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence

import numpy as np

import tomllib

from psdtrace.errors import PsdtraceError

#: top-level keys of a sweep file
SWEEP_KEYS = ("base", "seeds", "random_seed", "grid", "random", "linked")
#: the most runs one sweep may have (a larger study is several sweeps): the runs, their tasks
#: and their rows are held in memory
MAX_RUNS = 1_000_000
#: columns every row has besides the axes and the metrics
FIXED_COLUMNS = ("seed", "end_reason", "error", "simulated_seconds", "wall_seconds", "run_id")


class SweepError(ValueError):
    """A bad sweep file: the message names the file and the key."""


class SweepIncomplete(PsdtraceError):
    """Runs not done because the cluster was lost (not because they failed): their rows are not
    written, so the sweep started again with the same output runs them."""


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its axis values (key -> value, in the file's order) and seed."""

    values: tuple  # ((key, value), ...)
    seed: int

    @property
    def run_id(self) -> str:
        return json.dumps({"seed": self.seed, "values": [[k, v] for k, v in self.values]}, sort_keys=True)


@dataclass
class Sweep:
    """A parsed sweep: the base config (TOML data), the axes, the seeds and the runs."""

    source: str
    base: Dict[str, Any]
    base_dir: str
    axes: List[tuple]  # [(key, [values])] in file order: grid first, then random
    seeds: List[int]
    linked: Dict[str, tuple] = field(default_factory=dict)  # key -> (from key, scale, offset)
    inputs: tuple = ()  # the files the sweep was read from (its file, the base config, a contour file)
    sweep_dir: str = "."  # the sweep file's directory: a contour file an axis names is read from there

    @property
    def keys(self) -> List[str]:
        return [key for key, _ in self.axes]

    def runs(self) -> List[Run]:
        """Every combination of the axes' values, for every seed (seed varies fastest)."""
        grids = [values for _, values in self.axes]
        out: List[Run] = []
        for combination in itertools.product(*grids):
            values = tuple(zip(self.keys, combination))
            out.extend(Run(values=values, seed=seed) for seed in self.seeds)
        return out

    def config_data(self, run: Run) -> Dict[str, Any]:
        """The base config's TOML data with the run's values (and linked keys) set."""
        return apply_values(self.base, resolved_files(dict(run.values), self.sweep_dir), run.seed, self.linked)

    def fingerprint(self) -> str:
        """Identifies the sweep's inputs (base config, linked keys); the runs carry their own values."""
        text = json.dumps({"base": self.base, "linked": self.linked}, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------------------------
# Keys and values


def config_keys() -> set:
    """Every address ``section.key`` a sweep may set (what ``psdtrace config`` prints)."""
    from psdtrace import config as config_module

    keys = {f"{section}.{key}" for section, key, _ in config_module.defaults_table("paper")}
    keys |= {"robot.preset", "contour.builtin", "contour.file"}
    # the old spellings of a config ([psd] for [camera], [contour] tip_radius) keep their addresses
    keys |= {f"{old}.{key.split('.', 1)[1]}" for old, new in config_module.DEPRECATED_SECTIONS.items()
             for key in list(keys) if key.startswith(f"{new}.")}
    keys |= {f"contour.{old}" for old in config_module.DEPRECATED_CONTOUR_KEYS}
    return keys


def _config_address(key: str) -> str:
    """Where an address lands in the config data: an old spelling at its new name (a sweep's
    results keep the address as written)."""
    from psdtrace import config as config_module

    section, _, rest = key.partition(".")
    if section in config_module.DEPRECATED_SECTIONS:
        return f"{config_module.DEPRECATED_SECTIONS[section]}.{rest}"
    if section == "contour" and rest in config_module.DEPRECATED_CONTOUR_KEYS:
        return f"contour.{config_module.DEPRECATED_CONTOUR_KEYS[rest]}"
    return key


def _split(key: str) -> tuple:
    """``robot.pan.deadband_plus`` -> (("robot", "pan"), "deadband_plus")."""
    parts = key.split(".")
    return tuple(parts[:-1]), parts[-1]


def apply_values(base: Dict[str, Any], values: Dict[str, Any], seed: Optional[int],
                 linked: Optional[Dict[str, tuple]] = None) -> Dict[str, Any]:
    """A deep copy of the config data ``base`` with ``values`` (address -> value) set, linked
    keys derived and ``run.seed`` = ``seed``."""
    data = copy.deepcopy(base)
    assigned = dict(values)
    for key, (source, scale, offset) in (linked or {}).items():
        if source in assigned:
            assigned[key] = scale * float(assigned[source]) + offset
    if seed is not None:
        assigned["run.seed"] = int(seed)
    for key, value in assigned.items():
        sections, name = _split(_config_address(key))
        table = data
        for section in sections:
            table = table.setdefault(section, {})
        table[name] = value.item() if isinstance(value, np.generic) else value
    return data


def resolved_files(values: Dict[str, Any], sweep_dir: str) -> Dict[str, Any]:
    """``values`` with a relative contour file of an axis made absolute from ``sweep_dir``: a file
    is read relative to the file that names it (the base config's own contour, relative to the
    base config, is made absolute when the base is read)."""
    return {key: os.path.join(sweep_dir, value)
            if _config_address(key) == "contour.file" and isinstance(value, str) and not os.path.isabs(value)
            else value for key, value in values.items()}


def _scalar(value) -> bool:
    return isinstance(value, (bool, int, float, str)) and not (isinstance(value, float) and not math.isfinite(value))


def _seeds(value, where: str) -> List[int]:
    if isinstance(value, bool):
        raise SweepError(f"{where}: seeds must be a positive integer or a list of integers (got {value!r})")
    if isinstance(value, int):
        if value < 1:
            raise SweepError(f"{where}: seeds must be >= 1 (got {value})")
        if value > MAX_RUNS:
            raise SweepError(f"{where}: seeds must be <= {MAX_RUNS} (the most runs of one sweep; got {value})")
        return list(range(1, value + 1))
    if isinstance(value, list) and value and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                                  for s in value):
        if len(set(value)) != len(value):
            raise SweepError(f"{where}: seeds has repeated values")
        return list(value)
    raise SweepError(f"{where}: seeds must be a positive integer or a non-empty list of integers >= 0 (got {value!r})")


def _random_axis(spec, rng: np.random.Generator, where: str) -> list:
    if not isinstance(spec, dict):
        raise SweepError(f"{where} must be a table {{ min = ..., max = ..., count = ... }}")
    unknown = set(spec) - {"min", "max", "count", "log"}
    if unknown:
        raise SweepError(f"{where}: unknown key {sorted(unknown)[0]!r}; allowed keys: min, max, count, log")
    for name in ("min", "max", "count"):
        if name not in spec:
            raise SweepError(f"{where}: {name} is missing")
    lo, hi, count, log = spec["min"], spec["max"], spec["count"], spec.get("log", False)
    for name, value in (("min", lo), ("max", hi)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise SweepError(f"{where}: {name} must be a finite number (got {value!r})")
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise SweepError(f"{where}: count must be an integer >= 1 (got {count!r})")
    if count > MAX_RUNS:
        raise SweepError(f"{where}: count must be <= {MAX_RUNS} (the most runs of one sweep; got {count})")
    if not isinstance(log, bool):
        raise SweepError(f"{where}: log must be true or false (got {log!r})")
    if not lo < hi:
        raise SweepError(f"{where}: min must be < max (got {lo}, {hi})")
    if log:
        if not lo > 0:
            raise SweepError(f"{where}: min must be > 0 with log = true (got {lo})")
        return [float(v) for v in np.exp(rng.uniform(math.log(lo), math.log(hi), count))]
    return [float(v) for v in rng.uniform(float(lo), float(hi), count)]


def parse(data: Dict[str, Any], source: str = "<sweep>", base_dir: str = ".") -> Sweep:
    """A Sweep from parsed TOML data; raises SweepError (one line naming ``source`` and the key)."""
    from psdtrace import config as config_module

    for key in data:
        if key not in SWEEP_KEYS:
            raise SweepError(f"{source}: unknown key {key!r}; allowed keys: {', '.join(SWEEP_KEYS)}")
    if "base" not in data:
        raise SweepError(f"{source}: base is missing (a config path or a [base] table)")
    base = data["base"]
    base_path = None
    if isinstance(base, str):
        base_path = base if os.path.isabs(base) else os.path.join(base_dir, base)
        if not os.path.exists(base_path):
            raise SweepError(f"{source}: base: no such config file {base_path}")
        if not os.path.isfile(base_path):
            raise SweepError(f"{source}: base: {base_path} is not a config file (a directory or a device)")
        try:
            with open(base_path, "rb") as handle:
                base_data = tomllib.load(handle)
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
            raise SweepError(f"{source}: base: {base_path} is not valid TOML ({error})") from None
        config_dir = os.path.dirname(os.path.abspath(base_path))
    elif isinstance(base, dict):
        base_data, config_dir = copy.deepcopy(base), base_dir
    else:
        raise SweepError(f"{source}: base must be a config path (string) or a [base] table")
    # A contour file is read relative to the config that names it: make it absolute.
    contour = base_data.get("contour")
    if isinstance(contour, dict) and isinstance(contour.get("file"), str) and not os.path.isabs(contour["file"]):
        contour["file"] = os.path.join(config_dir, contour["file"])

    seeds = _seeds(data.get("seeds", 1), f"{source}: seeds")
    random_seed = data.get("random_seed", 0)
    if isinstance(random_seed, bool) or not isinstance(random_seed, int) or random_seed < 0:
        raise SweepError(f"{source}: random_seed must be an integer >= 0 (got {random_seed!r})")

    allowed = config_keys()

    addressed: Dict[str, str] = {}  # config address -> the key as written that sets it
    old_spellings: List[str] = []  # deprecation lines, said once the whole file is good

    def check_key(key: str, where: str) -> None:
        if key == "run.seed":
            raise SweepError(f"{source}: {where} {key!r}: the seed is set by seeds, not an axis")
        if key not in allowed:
            raise SweepError(f"{source}: {where} unknown key {key!r} (not a simulation config key; "
                             f"see `psdtrace config`)")
        address = _config_address(key)
        if address != key:
            old_spellings.append(f"{source}: {where} {key!r} is now {address!r}; rename it")
        if address in addressed and addressed[address] != key:  # an old and a new spelling of one key
            raise SweepError(f"{source}: {where} {key!r} sets the same config key as {addressed[address]!r}; "
                             f"give it once")
        addressed.setdefault(address, key)

    axes: List[tuple] = []
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise SweepError(f"{source}: [grid] must be a table")
    for key, values in grid.items():
        check_key(key, "[grid]")
        if not isinstance(values, list) or not values:
            raise SweepError(f"{source}: [grid] {key!r} must be a non-empty list of values")
        for value in values:
            if not _scalar(value):
                raise SweepError(f"{source}: [grid] {key!r}: every value must be a finite number, a string or "
                                 f"a boolean (got {value!r})")
        # 1 and 1.0 are one value of a number key (bool stays apart from the numbers)
        if len({(type(v) is bool, v) for v in values}) != len(values):
            raise SweepError(f"{source}: [grid] {key!r} has repeated values")
        axes.append((key, list(values)))
    rng = np.random.default_rng(random_seed)
    random_axes = data.get("random", {})
    if not isinstance(random_axes, dict):
        raise SweepError(f"{source}: [random] must be a table")
    for key, spec in random_axes.items():
        check_key(key, "[random]")
        if key in grid:
            raise SweepError(f"{source}: [random] {key!r} is also in [grid]")
        axes.append((key, _random_axis(spec, rng, f"{source}: [random] {key!r}")))

    total = len(seeds) * math.prod(len(values) for _, values in axes)
    if total > MAX_RUNS:
        raise SweepError(f"{source}: {total} runs ({' x '.join(str(len(v)) for _, v in axes) or '1'} values x "
                         f"{len(seeds)} seeds); one sweep has at most {MAX_RUNS}: split it")

    linked: Dict[str, tuple] = {}
    links = data.get("linked", {})
    if not isinstance(links, dict):
        raise SweepError(f"{source}: [linked] must be a table")
    axis_keys = [key for key, _ in axes]
    for key, spec in links.items():
        check_key(key, "[linked]")
        where = f"{source}: [linked] {key!r}"
        if not isinstance(spec, dict) or "from" not in spec:
            raise SweepError(f"{where} must be a table {{ from = \"AXIS KEY\", scale = 1.0, offset = 0.0 }}")
        unknown = set(spec) - {"from", "scale", "offset"}
        if unknown:
            raise SweepError(f"{where}: unknown key {sorted(unknown)[0]!r}; allowed keys: from, scale, offset")
        if spec["from"] not in axis_keys:
            raise SweepError(f"{where}: from = {spec['from']!r} is not an axis of [grid] or [random]")
        if key in axis_keys:
            raise SweepError(f"{where} is an axis itself")
        source_values = dict(axes)[spec["from"]]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in source_values):
            raise SweepError(f"{where}: from = {spec['from']!r} is not a numeric axis (scale * value + offset "
                             f"needs numbers)")
        numbers = []
        for name, default in (("scale", 1.0), ("offset", 0.0)):
            value = spec.get(name, default)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SweepError(f"{where}: {name} must be a finite number (got {value!r})")
            numbers.append(float(value))
        linked[key] = (spec["from"], numbers[0], numbers[1])

    inputs = [source] + ([base_path] if base_path else [])
    if isinstance(contour, dict) and isinstance(contour.get("file"), str):
        inputs.append(contour["file"])
    sweep_dir = os.path.abspath(base_dir)
    for key, values in axes:  # contour files named by an axis are inputs too (never an output)
        if _config_address(key) == "contour.file":
            inputs += [resolved_files({key: v}, sweep_dir)[key] for v in values if isinstance(v, str)]
    sweep = Sweep(source=source, base=base_data, base_dir=config_dir, axes=axes, seeds=seeds, linked=linked,
                  inputs=tuple(inputs), sweep_dir=sweep_dir)
    # Every value must make a valid config: check each axis value once (others at the base).
    try:
        config_module.from_dict(apply_values(base_data, {}, seeds[0]), source=f"{source}: base", base_dir=config_dir,
                                warn_deprecated=False)
    except ValueError as error:
        raise SweepError(str(error)) from None
    for key, values in axes:
        for value in values:
            try:
                config_module.from_dict(apply_values(base_data, resolved_files({key: value}, sweep_dir), seeds[0], linked),
                                        source=f"{source}: {key} = {value!r}", base_dir=config_dir,
                                        warn_deprecated=False)  # said once, for the base
            except ValueError as error:
                raise SweepError(str(error)) from None
    # A good file: its old spellings, one line each (the base's as the config says them), never
    # again per axis value or per run.
    from psdtrace.errors import deprecated

    for line in old_spellings:
        deprecated(line)
    config_module.from_dict(apply_values(base_data, {}, seeds[0]), source=f"{source}: base", base_dir=config_dir)
    return sweep


def load(path: str | os.PathLike) -> Sweep:
    """Read and check a sweep file (see the module docstring)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such sweep file")
    try:
        with open(path, "rb") as handle:
            data = tomllib.loads(handle.read().decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise SweepError(f"{path}: not valid TOML ({error})") from None
    return parse(data, source=path, base_dir=os.path.dirname(os.path.abspath(path)))


# ---------------------------------------------------------------------------------------------
# One run


def methods() -> List[str]:
    """The recovery methods every run measures (``psdtrace.recovery.METHODS``)."""
    from psdtrace import recovery

    return list(recovery.METHODS)


def metric_columns(method_names: Optional[Sequence[str]] = None) -> List[str]:
    from psdtrace import metrics

    return [f"{method}_{key}" for method in (method_names or methods()) for key in metrics.METRIC_KEYS]


def run_one(config_data: Dict[str, Any], base_dir: str, keep_path: Optional[str] = None) -> Dict[str, Any]:
    """Simulate, recover and measure one run of a sweep. Pure: the result depends only on the
    config data (which carries the seed). Never raises: a failure is ``error`` (one line) with
    NaN metrics. Returns the metric columns, ``end_reason``, ``error``, ``simulated_seconds``
    and ``wall_seconds``."""
    from psdtrace import config as config_module
    from psdtrace import metrics, recovery
    from psdtrace.simulate import simulate

    started = time.perf_counter()
    names = methods()
    row: Dict[str, Any] = {column: math.nan for column in metric_columns(names)}
    row.update(end_reason="", error="", simulated_seconds=math.nan)
    try:
        # an old spelling in the base was said once when the sweep was read, not again per run
        cfg = config_module.from_dict(config_data, source="sweep run", base_dir=base_dir, warn_deprecated=False)
        run = simulate(cfg)
        row["end_reason"] = str(run.attrs.get("end_reason", ""))
        row["simulated_seconds"] = float(run.attrs.get("simulated_seconds", math.nan))
        if keep_path is not None:
            from psdtrace import recording as recording_module

            os.makedirs(os.path.dirname(os.path.abspath(keep_path)), exist_ok=True)
            recording_module.save(keep_path, run)
        truth = recovery.traced_truth(run)
        comparison = metrics.truth_comparison(truth)
        problems = []
        for method in names:
            try:
                path = recovery.recover(run, method)
                if len(path.contour) < 2:
                    raise ValueError("no contact recorded")
                values = metrics.as_dict(comparison.evaluate(np.ascontiguousarray(path.contour)))
                for key in metrics.METRIC_KEYS:
                    row[f"{method}_{key}"] = float(values[key])
            except Exception as error:  # noqa: BLE001 - a method that fails is reported, not fatal
                problems.append(f"{method}: {_one_line(error)}")
        row["error"] = "; ".join(problems)
    except Exception as error:  # noqa: BLE001 - a failing run is a row, never the end of the sweep
        row["error"] = _one_line(error)
    row["wall_seconds"] = time.perf_counter() - started
    return row


def _one_line(error: BaseException) -> str:
    text = " ".join(str(error).split()) or type(error).__name__
    return f"{type(error).__name__}: {text}"


def _task(config_data, base_dir, keep_path, run_id):  # what a Dask worker calls
    row = run_one(config_data, base_dir, keep_path)
    row["run_id"] = run_id
    return row


# ---------------------------------------------------------------------------------------------
# The results table


def _arrow_type(values: Iterable):
    import pyarrow as pa

    values = list(values)
    if all(isinstance(v, bool) for v in values):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return pa.int64()
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return pa.float64()
    return pa.string()


def schema(sweep: Sweep, method_names: Sequence[str]):
    import pyarrow as pa

    fields = []
    for key, values in sweep.axes:
        kind = _arrow_type(values)
        fields.append(pa.field(key, kind))
    fields.append(pa.field("seed", pa.int64()))
    fields += [pa.field(column, pa.float64()) for column in metric_columns(method_names)]
    fields += [pa.field("end_reason", pa.string()), pa.field("error", pa.string()),
               pa.field("simulated_seconds", pa.float64()), pa.field("wall_seconds", pa.float64()),
               pa.field("run_id", pa.string())]
    return pa.schema(fields, metadata={"psdtrace.sweep": sweep.fingerprint(),
                                       "psdtrace.sweep_source": os.path.basename(sweep.source)})


def write_table_atomic(table, path: str, inputs: Iterable[Any] = ()) -> None:
    """Write a Parquet table through psdtrace's one safe writer (temporary file, fsync, rename;
    never onto one of ``inputs``, a directory or a device)."""
    import pyarrow.parquet as pq

    from psdtrace.safe_write import atomic_output

    with atomic_output(path, inputs=inputs, what="results table") as handle:
        pq.write_table(table, handle)


class ResultStore:
    """Rows of one sweep's output: the finished table plus the parts of an unfinished sweep."""

    def __init__(self, output: str, sweep: Sweep, method_names: Sequence[str]):
        from psdtrace.safe_write import check_output

        self.output = os.fspath(output)
        self.inputs = sweep.inputs
        check_output(self.output, inputs=self.inputs, what="results table")  # one line, before any run
        self.parts = self.output + ".parts"
        if os.path.lexists(self.parts) and not os.path.isdir(self.parts):
            raise ValueError(f"{self.parts} is not a directory: the sweep keeps its finished rows there until "
                             f"the table is written; remove it or choose another --output")
        self.schema = schema(sweep, method_names)
        self.fingerprint = sweep.fingerprint()
        self._pending: List[dict] = []
        self._next_part = 0
        self.rows: Dict[str, dict] = {}
        self._read_existing()

    def _check(self, table, path: str) -> None:
        metadata = table.schema.metadata or {}
        found = metadata.get(b"psdtrace.sweep", b"").decode()
        if found != self.fingerprint:
            raise ValueError(f"{path} holds the results of another sweep (base config or linked keys differ); "
                             f"choose another --output or remove it")
        missing = [name for name in self.schema.names if name not in table.schema.names]
        if missing:
            raise ValueError(f"{path} holds the results of another sweep (no column {missing[0]!r}); "
                             f"choose another --output or remove it")

    def _read_existing(self) -> None:
        import pyarrow.parquet as pq

        sources = []
        if os.path.exists(self.output):
            sources.append(self.output)
        if os.path.isdir(self.parts):
            names = sorted(n for n in os.listdir(self.parts) if n.startswith("part-") and n.endswith(".parquet"))
            sources += [os.path.join(self.parts, n) for n in names]
            if names:
                self._next_part = int(names[-1][len("part-"):-len(".parquet")]) + 1
        for path in sources:
            try:
                table = pq.read_table(path)
            except Exception as error:  # noqa: BLE001 - a damaged file is named in one line
                raise ValueError(f"{path}: not a readable Parquet file ({_one_line(error)})") from None
            self._check(table, path)
            for row in table.select(self.schema.names).to_pylist():
                self.rows[row["run_id"]] = row

    def add(self, row: dict) -> None:
        self.rows[row["run_id"]] = row
        self._pending.append(row)

    def flush(self) -> None:
        """Write the pending rows as one part file (atomically)."""
        import pyarrow as pa

        if not self._pending:
            return
        os.makedirs(self.parts, exist_ok=True)
        table = pa.Table.from_pylist(self._pending, schema=self.schema)
        write_table_atomic(table, os.path.join(self.parts, f"part-{self._next_part:06d}.parquet"), self.inputs)
        self._next_part += 1
        self._pending = []

    def finish(self, order: Sequence[str]) -> None:
        """Write the whole table (rows in sweep order) atomically and remove the parts."""
        import pyarrow as pa

        self.flush()
        rows = [self.rows[run_id] for run_id in order if run_id in self.rows]
        write_table_atomic(pa.Table.from_pylist(rows, schema=self.schema), self.output, self.inputs)
        if os.path.isdir(self.parts):
            for name in os.listdir(self.parts):
                os.unlink(os.path.join(self.parts, name))
            os.rmdir(self.parts)


# ---------------------------------------------------------------------------------------------
# Running a sweep


def _row(run: Run, result: dict) -> dict:
    row = {key: value for key, value in run.values}
    row["seed"] = run.seed
    row.update(result)
    return row


def check_keep_directory(directory: Optional[str]) -> None:
    """``--keep-recordings DIR`` on this machine: refused in one line (before any run) when DIR
    exists and is not a directory (every run would fail to save its recording)."""
    if directory is not None and os.path.exists(directory) and not os.path.isdir(directory):
        raise ValueError(f"--keep-recordings {directory}: exists and is not a directory")


def keep_path(directory: Optional[str], index: int, run: Run) -> Optional[str]:
    if directory is None:
        return None
    digest = hashlib.sha256(run.run_id.encode()).hexdigest()[:10]
    return os.path.join(os.path.abspath(directory), f"run-{index:05d}-seed{run.seed}-{digest}.h5")


class LocalCluster:
    """A Dask LocalCluster of ``workers`` single-threaded processes on 127.0.0.1 (dashboard off)."""

    def __init__(self, workers: int):
        from distributed import LocalCluster as DaskLocalCluster

        import signal
        import threading

        # The workers ignore SIGINT: Ctrl-C reaches the whole process group, and only this process
        # should answer it (it writes the finished rows and closes the cluster); a worker process
        # started while SIGINT is ignored keeps ignoring it.
        main_thread = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main_thread else None
        try:
            # the scheduler's HTTP server (no dashboard: bokeh is not started) on a free port of
            # 127.0.0.1 rather than 8787, which another cluster may hold (Dask then warns on stderr)
            self.cluster = DaskLocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                            host="127.0.0.1", dashboard_address=None, silence_logs=40,
                                            worker_dashboard_address=None,
                                            scheduler_kwargs={"dashboard": False,
                                                              "dashboard_address": "127.0.0.1:0"})
        finally:
            if main_thread:  # (None: a handler not set from Python; the default then)
                signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)

    def close(self) -> None:
        self.cluster.close()


def client_for(workers: Optional[int] = None, scheduler: Optional[str] = None):
    """A Dask Client: on ``scheduler`` (an address) or a new local cluster of ``workers``.
    Returns (client, cluster-or-None)."""
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - dependency missing
        raise ValueError("psdtrace sweep needs dask[distributed]: pip install 'dask[distributed]' pyarrow") from None
    if scheduler is not None:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as error:
            raise ValueError(f"--scheduler {scheduler}: cannot connect ({_one_line(error)})") from None
        except (ValueError, TypeError) as error:  # a malformed address
            raise ValueError(f"--scheduler {scheduler!r}: not a scheduler address like tcp://host:8786 "
                             f"({_one_line(error)})") from None
    cluster = LocalCluster(workers or 1)
    return Client(cluster.cluster), cluster


def execute(sweep: Sweep, output: str, client, keep_recordings: Optional[str] = None,
            progress: Optional[Callable[[int, int, float], None]] = None, flush_seconds: float = 1.0) -> dict:
    """Run every run of ``sweep`` not already in ``output`` on the Dask ``client``; write rows as
    runs finish; returns ``{"runs", "skipped", "done", "errors", "dropped", "wall_seconds",
    "task_seconds"}`` (``dropped``: rows in ``output`` of runs no longer in the sweep, not written)."""
    from distributed import as_completed

    names = methods()
    store = ResultStore(output, sweep, names)
    runs = sweep.runs()
    order = [run.run_id for run in runs]
    todo = [(index, run) for index, run in enumerate(runs) if run.run_id not in store.rows]
    skipped = len(runs) - len(todo)
    started = time.perf_counter()
    errors, task_seconds, done = 0, 0.0, 0
    if todo:
        futures = client.map(
            _task,
            [sweep.config_data(run) for _, run in todo],
            [sweep.base_dir] * len(todo),
            [keep_path(keep_recordings, index, run) for index, run in todo],
            [run.run_id for _, run in todo],
            key=[f"psdtrace-sweep-{sweep.fingerprint()}-{hashlib.sha256(run.run_id.encode()).hexdigest()[:16]}"
                 for _, run in todo],
            pure=False,
        )
        by_key = {future.key: run for future, (_, run) in zip(futures, todo)}
        last_flush = time.perf_counter()
        if progress is not None:  # the bar before the first run is done (which may take minutes)
            progress(0, len(todo), time.perf_counter() - started)
        lost: List[str] = []  # runs the cluster lost (scheduler gone, cancelled): no row, run again
        try:
            for future in as_completed(futures):
                run = by_key[future.key]
                try:
                    result = future.result()
                except Exception as error:  # noqa: BLE001 - the run never returned its row
                    if not _run_failed(error):
                        lost.append(_one_line(error))
                        future.release()
                        continue
                    result = {column: math.nan for column in metric_columns(names)}
                    result.update(end_reason="", error=_one_line(error), simulated_seconds=math.nan,
                                  wall_seconds=math.nan, run_id=run.run_id)
                future.release()
                row = _row(run, result)
                store.add(row)
                done += 1
                errors += bool(row["error"])
                if math.isfinite(row["wall_seconds"]):
                    task_seconds += row["wall_seconds"]
                now = time.perf_counter()
                if now - last_flush >= flush_seconds:
                    store.flush()
                    last_flush = now
                if progress is not None:
                    progress(done, len(todo), now - started)
        except BaseException:  # Ctrl-C or a lost scheduler: the finished rows are kept for the restart
            store.flush()
            raise
        if lost:
            store.flush()
            raise SweepIncomplete(f"{len(lost)} of {len(todo)} runs were not done: the Dask cluster lost them "
                                  f"({lost[0]}); {done} finished rows are kept in {store.parts}: start the "
                                  f"sweep again with the same --output to run the rest")
    # rows of runs that are no longer in the sweep (a value or a seed taken out) are not written
    dropped = len(set(store.rows) - set(order))
    store.finish(order)
    return {"runs": len(runs), "skipped": skipped, "done": done, "errors": errors, "dropped": dropped,
            "wall_seconds": time.perf_counter() - started, "task_seconds": task_seconds}


def _run_failed(error: BaseException) -> bool:
    """Whether a future's exception is the run's own failure (a row): a worker that died running it
    again and again (``KilledWorker``: the run crashes its process). A cancelled future or a lost
    connection to the scheduler is the cluster's failure: the run is not done."""
    try:
        from distributed import KilledWorker
    except ImportError:  # pragma: no cover
        return True
    return isinstance(error, KilledWorker)


def run_serially(sweep: Sweep) -> List[dict]:
    """Every run of ``sweep`` one by one in this process (the reference a Dask sweep must equal)."""
    return [_row(run, _task(sweep.config_data(run), sweep.base_dir, None, run.run_id)) for run in sweep.runs()]


__all__ = ["FIXED_COLUMNS", "LocalCluster", "ResultStore", "Run", "Sweep", "SweepError", "SweepIncomplete", "apply_values", "client_for",
           "check_keep_directory", "config_keys", "execute", "load", "metric_columns", "methods", "parse", "run_one", "run_serially",
           "write_table_atomic"]

"""Fleet runs: many logs, grouped (bike model, market), into usage profiles per log,
per bike, per group and for the whole fleet, on Dask.

:func:`run_fleet` takes :class:`FleetGroup` s (from a manifest, :func:`load_manifest`,
or from a list of logs, :func:`single_group`) and:

1. hashes every log (SHA-256 of its content) and derives its *key* from the hash and
   the settings (analysis options, vehicle, channel map, DBC content, schema): a log
   whose result file ``DIR/logs/<key>.json`` exists is not analysed again, so a rerun,
   or a run after a killed one, computes only what is missing (result files are written
   atomically, ``scenarios.jsonio.write_json``: a killed run leaves no half file);
2. analyses the others as one Dask task each (:func:`process_log`, the same function a
   plain loop would call) on a ``dask.distributed`` client: a ``LocalCluster`` of
   ``workers`` processes by default, or the scheduler at ``scheduler`` (a real
   cluster; its workers must see the logs and the DBC/vehicle files at the same
   paths).  The same code path runs with one worker and with many;
3. a log that cannot be analysed (unreadable, no speed, a decoding error, a worker
   that died) is recorded with its reason and never stops the fleet; failed logs are
   tried again on a rerun;
4. merges the per-log profiles (``UsageProfile.merge``) per bike, per group and for the
   fleet, each as a flat :func:`~roadclass.scenarios.usage.profile.merge_profiles` of
   its logs sorted by log id, so the results are identical for any number of workers
   and any order of completion; a file whose content is already in the fleet is
   reported as a duplicate instead of being counted twice;
5. writes ``DIR/groups/<group>/usage_profile.json`` (and ``.html``),
   ``DIR/fleet/usage_profile.json`` (and ``.html``), ``DIR/logs.parquet`` (one row per
   log) and ``DIR/segments.parquet`` (one row per road-class segment of every log)
   beside them, ``DIR/fleet.json`` (schema ``roadclass.fleet/1``: logs, failures,
   per-group and per-bike figures, percentiles) and ``DIR/fleet_report.html``
   (``reports.fleet``).

Manifest (TOML)
---------------
::

    [defaults]                  # optional, for every group
    vehicle = "bike.toml"       # VehicleParams TOML (default: the paper's Table 2)
    dbc = "bike.dbc"            # decodes raw CAN logs (BLF, ASC, MF4 bus logging)
    map = ["speed=VehSpd[km/h]"]  # channel map: entries, or one TOML file
    bike = "stem"               # bike of a log given as a string: "stem" (file name) or "folder"

    [groups.touring_de]
    logs = ["de/*.blf", { path = "x.asc", bike = "VIN123" }]
    vehicle = "touring.toml"    # overrides the default

Paths are relative to the manifest's folder; globs are expanded and sorted.
"""
from __future__ import annotations

import dataclasses
import glob
import hashlib
import json
import os
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

from roadclass.models.iso8608 import ROAD_CLASSES
from roadclass.scenarios.jsonio import check_writable, to_jsonable, write_json
from roadclass.scenarios.sources.base import optional_import
from roadclass.scenarios.usage.analyze import AnalyzeOptions, analyze_log, load_vehicle, vehicle_estimator_settings
from roadclass.scenarios.usage.profile import SCHEMA, UsageProfile, log_id, merge_profiles

__all__ = ["FLEET_SCHEMA", "RESULT_SCHEMA", "FleetGroup", "FleetResult", "load_manifest", "single_group",
           "file_sha256", "settings_key", "process_log", "make_client", "run_tasks", "run_fleet", "fleet_summary",
           "percentiles"]

FLEET_SCHEMA = "roadclass.fleet/1"
RESULT_SCHEMA = "roadclass.fleet_log/1"
#: Changes whenever a change of the code changes per-log results (part of every key).
RESULT_VERSION = 1
_GROUP_KEYS = {"logs", "vehicle", "dbc", "map", "bike"}
_CLASSES = ROAD_CLASSES


@dataclass(frozen=True)
class FleetGroup:
    """Logs of one kind (a bike model, a market) and how to read them.

    Attributes
    ----------
    name : str
        Group name (a folder name under ``DIR/groups``).
    logs : tuple of (str, str)
        ``(path, bike)`` per log.
    vehicle : str or None
        Vehicle TOML (``VehicleParams``); None: the paper's Table 2.
    dbc : str or None
        DBC file decoding raw CAN logs.
    channel_map : tuple of str, str or None
        Channel-map entries (``canonical=raw[unit]``) or a TOML file.
    """

    name: str
    logs: tuple
    vehicle: str | None = None
    dbc: str | None = None
    channel_map: tuple | str | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip() or "/" in self.name or self.name in (".", ".."):
            raise ValueError(f"FleetGroup.name: must be a plain non-empty name, got {self.name!r}")
        object.__setattr__(self, "logs", tuple((str(p), str(b)) for p, b in self.logs))
        if isinstance(self.channel_map, list):
            object.__setattr__(self, "channel_map", tuple(self.channel_map))


def _bike_of(path: Path, rule: str) -> str:
    return path.parent.name if rule == "folder" else path.stem


def single_group(logs: Sequence, name: str = "fleet", vehicle=None, dbc=None, channel_map=None,
                 bike: str = "stem") -> FleetGroup:
    """One group of the logs given on the command line (bike: file name, or folder)."""
    if bike not in ("stem", "folder"):
        raise ValueError(f"bike: must be 'stem' or 'folder', got {bike!r}")
    return FleetGroup(name, tuple((str(p), _bike_of(Path(p), bike)) for p in logs), vehicle, dbc,
                      tuple(channel_map) if isinstance(channel_map, list) else channel_map)


def load_manifest(path: str | os.PathLike) -> list[FleetGroup]:
    """The groups of a fleet manifest (module notes).

    Raises
    ------
    FileNotFoundError, ValueError
        For a missing file, invalid TOML, unknown keys, a group without logs or a glob
        that matches nothing (naming the manifest and the group).
    """
    p = Path(path)
    try:
        cfg = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileNotFoundError(f"manifest: no such file {str(p)!r}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"manifest {p}: invalid TOML: {exc}") from None
    unknown = set(cfg) - {"defaults", "groups"}
    if unknown:
        raise ValueError(f"manifest {p}: unknown table(s) {', '.join(sorted(unknown))}; valid: defaults, groups")
    base = p.parent
    defaults = cfg.get("defaults", {})
    groups_cfg = cfg.get("groups")
    if not isinstance(groups_cfg, dict) or not groups_cfg:
        raise ValueError(f"manifest {p}: no [groups.NAME] table")

    def rel(x):
        return None if x is None else str((base / x) if not Path(x).is_absolute() else Path(x))

    out = []
    for name, g in groups_cfg.items():
        if not isinstance(g, dict):
            raise ValueError(f"manifest {p}: groups.{name} must be a table")
        for where, t in (("defaults", defaults), (f"groups.{name}", g)):
            bad = set(t) - _GROUP_KEYS - ({"logs"} if where == "defaults" else set())
            if bad:
                raise ValueError(f"manifest {p}: {where}: unknown key(s) {', '.join(sorted(bad))}; valid: "
                                 f"{', '.join(sorted(_GROUP_KEYS))}")
        merged = {**defaults, **g}
        rule = merged.get("bike", "stem")
        if rule not in ("stem", "folder"):
            raise ValueError(f"manifest {p}: groups.{name}.bike: 'stem' or 'folder', got {rule!r}")
        logs = []
        for item in g.get("logs", []):
            if isinstance(item, dict):
                if "path" not in item or set(item) - {"path", "bike"}:
                    raise ValueError(f"manifest {p}: groups.{name}: a log table has path and optionally bike, "
                                     f"got {item!r}")
                lp = Path(rel(item["path"]))
                logs.append((str(lp), str(item.get("bike") or _bike_of(lp, rule))))
                continue
            matches = sorted(glob.glob(rel(item))) if any(ch in item for ch in "*?[") else [rel(item)]
            if not matches:
                raise ValueError(f"manifest {p}: groups.{name}: {item!r} matches no file")
            logs.extend((m, _bike_of(Path(m), rule)) for m in matches)
        if not logs:
            raise ValueError(f"manifest {p}: groups.{name} has no logs")
        cmap = merged.get("map")
        if isinstance(cmap, str) and cmap.lower().endswith(".toml"):
            cmap = rel(cmap)
        out.append(FleetGroup(name, tuple(logs), rel(merged.get("vehicle")), rel(merged.get("dbc")),
                              tuple(cmap) if isinstance(cmap, list) else cmap))
    return out


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 of a file's content (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def settings_key(sha: str, settings: Mapping) -> str:
    """The key of a log's result: its content hash and the settings (hex SHA-256)."""
    text = json.dumps({"sha256": sha, "settings": to_jsonable(dict(settings)), "schema": SCHEMA,
                       "version": RESULT_VERSION}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _date(t) -> str | None:
    """ISO 8601 UTC of an absolute time stamp [s since 1970]; None for a relative one."""
    import datetime

    if t is None or not (t > 1e8):  # relative time stamps (CSV, simulated logs) start near 0
        return None
    return datetime.datetime.fromtimestamp(t, datetime.timezone.utc).isoformat(timespec="seconds")


def process_log(task: Mapping) -> dict:
    """Analyse one log of a fleet: the function every Dask task (and a plain loop) runs.

    Parameters
    ----------
    task : mapping
        ``path``, ``sha256``, ``key``, ``group``, ``bike``, ``vehicle`` (TOML or None),
        ``dbc``, ``channel_map``, ``options`` (``AnalyzeOptions`` fields).

    Returns
    -------
    dict
        The result record (schema ``roadclass.fleet_log/1``): ``status`` ``"ok"`` with
        ``profile`` (usage profile with its provenance in ``logs``), or ``"failed"``
        with ``error`` (one line); never raises for a bad log.
    """
    t0 = time.perf_counter()
    rec = {"schema": RESULT_SCHEMA, "key": task["key"], "path": task["path"], "sha256": task["sha256"],
           "group": task["group"], "bike": task["bike"]}
    try:
        opts = AnalyzeOptions(**task["options"])
        vehicle = load_vehicle(task.get("vehicle"))
        # a calibrated vehicle's fitted estimator settings, where the options do not set them
        fitted = {k: v for k, v in vehicle_estimator_settings(task.get("vehicle")).items()
                  if getattr(opts, k) is None}
        if fitted:
            opts = dataclasses.replace(opts, **fitted)
        cmap = task.get("channel_map")
        prof = analyze_log(task["path"], vehicle=vehicle, channel_map=list(cmap) if isinstance(cmap, (list, tuple))
                           else cmap, options=dataclasses.replace(opts, timestamps=True), dbc=task.get("dbc"))
        start = prof.source.get("start_time_s")
        prov = {"id": log_id(task["sha256"]), "sha256": task["sha256"], "format": prof.source.get("format"),
                "path": task["path"], "group": task["group"], "bike": task["bike"],
                "vehicle": Path(task["vehicle"]).stem if task.get("vehicle") else "Table 2 (default)",
                "t_start_s": start, "t_end_s": None if start is None else start + prof.duration_s,
                "date_start": _date(start), "date_end": _date(None if start is None else start + prof.duration_s),
                "duration_s": prof.duration_s, "distance_m": prof.distance_m}
        prof.logs = [{k: v for k, v in prov.items() if v is not None}]
        if not opts.timestamps:
            prof = prof.without_timestamps()
        rec.update(status="ok", profile=prof.to_dict())
    except Exception as exc:  # one bad log never stops the fleet
        rec.update(status="failed", error=f"{type(exc).__name__}: {' '.join(str(exc).split())}")
    rec["compute_s"] = time.perf_counter() - t0
    return rec


@dataclass
class FleetResult:
    """What :func:`run_fleet` did.

    Attributes
    ----------
    summary : dict
        ``fleet.json`` (schema ``roadclass.fleet/1``).
    fleet : UsageProfile or None
        The fleet's profile (None when no log succeeded).
    groups : dict of str to UsageProfile
    computed, reused, failed : int
        Logs analysed in this run, taken from earlier result files, failed.
    files : list of Path
        Files written.
    """

    summary: dict
    fleet: UsageProfile | None
    groups: dict
    computed: int
    reused: int
    failed: int
    files: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"summary": self.summary, "computed": self.computed, "reused": self.reused, "failed": self.failed,
                "files": [str(f) for f in self.files]}


#: Dask sets this for its worker processes (glibc's malloc trim threshold, 64 KiB), which
#: sends every large numpy temporary through mmap/munmap: the analysis ran 2x slower in a
#: worker than in a plain loop (measured, benchmarks/bench_fleet.py); our local cluster
#: leaves it unset.  (Dask's one BLAS/OpenMP thread per worker is kept: no
#: oversubscription, and the same arithmetic with any number of workers.)
_SLOW_WORKER_ENV = ("MALLOC_TRIM_THRESHOLD_",)


def make_client(workers: int = 1, scheduler: str | None = None, processes: bool = True):
    """A ``distributed.Client``: to the scheduler at ``scheduler``, else to a new
    ``LocalCluster`` of ``workers`` single-threaded workers (processes, or threads with
    ``processes=False``).  Returns ``(client, cluster)``, cluster None for a scheduler;
    close both when done.  A missing Dask is a one-line ImportError naming the extra."""
    distributed = optional_import("distributed", "fleet", "roadclass fleet (Dask)")
    if scheduler:
        return distributed.Client(scheduler), None
    import dask

    env = {k: v for k, v in (dask.config.get("distributed.nanny.pre-spawn-environ", None) or {}).items()
           if k not in _SLOW_WORKER_ENV}
    with dask.config.set({"distributed.nanny.pre-spawn-environ": env}):
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=processes,
                                           dashboard_address=None)
    return distributed.Client(cluster), cluster


def run_tasks(tasks: list, on_result, *, client=None, workers: int = 1, scheduler: str | None = None,
              processes: bool = True, progress: bool = False) -> None:
    """Run :func:`process_log` on every task as one Dask task each; ``on_result(record)``
    in this process as each one finishes (in the order they finish).

    ``client``: a ``distributed.Client`` to use (left open); else one to the scheduler
    at ``scheduler``, else to a new ``LocalCluster`` of ``workers`` processes (threads
    with ``processes=False``), closed at the end.  A task whose worker dies is recorded
    as failed with the reason.
    """
    if not tasks:
        return
    import logging

    from roadclass.scenarios.progress import progress as _progress

    distributed = optional_import("distributed", "fleet", "roadclass fleet (Dask)")
    logging.getLogger("distributed").setLevel(logging.ERROR)
    own = client is None
    cluster = None
    if own:
        client, cluster = make_client(workers, scheduler, processes)
    try:
        futures = {client.submit(process_log, t, key=f"roadclass-log-{t['key']}", pure=False): t for t in tasks}
        for fut in _progress(distributed.as_completed(futures), "fleet", total=len(tasks), enabled=progress):
            t = futures[fut]
            try:
                rec = fut.result()
            except Exception as exc:  # the worker died (memory, a crash): this log only
                rec = {"schema": RESULT_SCHEMA, "key": t["key"], "path": t["path"], "sha256": t["sha256"],
                       "group": t["group"], "bike": t["bike"], "status": "failed",
                       "error": f"worker: {type(exc).__name__}: {' '.join(str(exc).split())}"}
            on_result(rec)
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()


def percentiles(values, qs=(10, 25, 50, 75, 90)) -> dict | None:
    """``{"p10": ..., "p50": ..., "min", "max", "n"}`` of ``values`` (linear interpolation), None if empty."""
    import numpy as np

    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return None
    out = {f"p{q}": float(np.percentile(v, q)) for q in qs}
    out.update(min=float(v.min()), max=float(v.max()), n=int(v.size))
    return out


def _figures(p: dict) -> dict:
    """Per-profile figures for the spread: class shares, curviness, hilliness per km."""
    d = p["distance_m"]
    rcd = p.get("road_class_distance_m") or {}
    classified = sum(rcd.get(c, 0.0) for c in _CLASSES)
    eg = p.get("elevation_gain_m")
    cpk = p.get("curviness_per_km")
    return {"distance_m": d, "duration_s": p["duration_s"],
            "share": {c: (rcd.get(c, 0.0) / classified if classified > 0 else None) for c in _CLASSES},
            "unclassified_share": rcd.get("unclassified", 0.0) / d if d > 0 else None,
            "curviness_rad_per_km": None if cpk is None else cpk.get("mean_rad_per_km"),
            "n_curves": None if p.get("curves") is None else len(p["curves"]),
            "climb_m_per_km": (1000.0 * eg["positive"] / eg["measured_distance_m"]
                               if eg is not None and eg["measured_distance_m"] > 0 else None),
            "descent_m_per_km": (-1000.0 * eg["negative"] / eg["measured_distance_m"]
                                 if eg is not None and eg["measured_distance_m"] > 0 else None)}


def fleet_summary(records: list, groups: dict, fleet: UsageProfile | None, bikes: dict, options: dict) -> dict:
    """``fleet.json``: logs with status, failures, per-group and per-bike figures, spread."""
    logs = []
    for r in records:
        row = {"path": r["path"], "group": r["group"], "bike": r["bike"], "id": log_id(r["sha256"] or "?" * 16),
               "sha256": r["sha256"], "status": r["status"]}
        if r["status"] == "ok":
            row.update(_figures(r["profile"]))
        else:
            row["error"] = r["error"]
        logs.append(row)
    gsum = {}
    for g in dict.fromkeys(r["group"] for r in records):
        if g not in groups:  # no log of the group could be analysed
            gsum[g] = {"logs_ok": 0, "logs_failed": sum(1 for r in records if r["group"] == g), "bikes": 0,
                       "distance_m": 0.0, "duration_s": 0.0, "road_class_distance_m": {},
                       "curviness_rad_per_km": None, "climb_m_per_km": None,
                       "spread": {"share": {c: None for c in _CLASSES}, "curviness_rad_per_km": None,
                                  "climb_m_per_km": None}}
            continue
        prof = groups[g]
        d = prof.to_dict()
        gb = [b for (gg, _), b in bikes.items() if gg == g]
        figs = [_figures(b.to_dict()) for b in gb]
        gsum[g] = {"logs_ok": sum(1 for r in records if r["group"] == g and r["status"] == "ok"),
                   "logs_failed": sum(1 for r in records if r["group"] == g and r["status"] != "ok"),
                   "bikes": len(gb), **_figures(d), "road_class_distance_m": d["road_class_distance_m"],
                   "spread": {
                       "share": {c: percentiles([f["share"][c] for f in figs]) for c in _CLASSES},
                       "curviness_rad_per_km": percentiles([f["curviness_rad_per_km"] for f in figs]),
                       "climb_m_per_km": percentiles([f["climb_m_per_km"] for f in figs])}}
    bsum = [{"group": g, "bike": b, "logs": p.source.get("logs", 1), **_figures(p.to_dict())}
            for (g, b), p in sorted(bikes.items())]
    return {"schema": FLEET_SCHEMA, "classes": list(_CLASSES), "options": options, "groups": gsum, "bikes": bsum, "logs": logs,
            "failed": [x for x in logs if x["status"] != "ok"],
            "fleet": None if fleet is None else {**_figures(fleet.to_dict()), "logs": fleet.source["logs"],
                                                 "road_class_distance_m": fleet["road_class_distance_m"]}}


def _write_parquet(rows: list[dict], path: Path, columns: dict) -> Path:
    """Rows as a Parquet table (pyarrow), atomically; ``columns`` name -> pyarrow type."""
    pa = optional_import("pyarrow", "fleet", "writing Parquet tables")
    pq = optional_import("pyarrow.parquet", "fleet", "writing Parquet tables")
    schema = pa.schema([(n, t) for n, t in columns.items()])
    table = pa.Table.from_pylist([{n: r.get(n) for n in columns} for r in rows], schema=schema)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _tables(records: list, out: Path) -> list[Path]:
    pa = optional_import("pyarrow", "fleet", "writing Parquet tables")
    f64, s, i64 = pa.float64(), pa.string(), pa.int64()
    log_rows, seg_rows = [], []
    for r in records:
        row = {"group": r["group"], "bike": r["bike"], "path": r["path"], "sha256": r["sha256"],
               "log_id": log_id(r["sha256"] or "?" * 16), "status": r["status"], "error": r.get("error")}
        if r["status"] == "ok":
            p = r["profile"]
            f = _figures(p)
            row.update(format=p["source"].get("format"), duration_s=p["duration_s"], distance_m=p["distance_m"],
                       bridged_distance_m=p["bridged_distance_m"], curviness_rad_per_km=f["curviness_rad_per_km"],
                       n_curves=f["n_curves"], climb_m_per_km=f["climb_m_per_km"],
                       descent_m_per_km=f["descent_m_per_km"],
                       **{f"distance_{c}_m": v for c, v in p["road_class_distance_m"].items()})
            for k, sg in enumerate(p.get("segments") or []):
                seg_rows.append({"group": r["group"], "bike": r["bike"], "log_id": row["log_id"], "index": k,
                                 **{c: sg.get(c) for c in ("t_start_s", "t_end_s", "duration_s", "distance_m",
                                                           "mean_speed_mps", "road_class", "reason")}})
        log_rows.append(row)
    lcols = {"group": s, "bike": s, "path": s, "sha256": s, "log_id": s, "status": s, "error": s, "format": s,
             "duration_s": f64, "distance_m": f64, "bridged_distance_m": f64,
             **{f"distance_{c}_m": f64 for c in _CLASSES + ("unclassified",)},
             "curviness_rad_per_km": f64, "n_curves": i64, "climb_m_per_km": f64, "descent_m_per_km": f64}
    scols = {"group": s, "bike": s, "log_id": s, "index": i64, "t_start_s": f64, "t_end_s": f64, "duration_s": f64,
             "distance_m": f64, "mean_speed_mps": f64, "road_class": s, "reason": s}
    return [_write_parquet(log_rows, out / "logs.parquet", lcols),
            _write_parquet(seg_rows, out / "segments.parquet", scols)]


def run_fleet(groups: Sequence[FleetGroup], out: str | os.PathLike, *, options: AnalyzeOptions | None = None,
              workers: int = 1, scheduler: str | None = None, processes: bool = True,
              progress: bool = False, client=None) -> FleetResult:
    """Analyse a fleet (module notes).

    Parameters
    ----------
    groups : sequence of FleetGroup
    out : str or path-like
        Output folder (also the cache of per-log results).
    options : AnalyzeOptions, optional
        Settings of every analysis (``timestamps=False``: no time stamps anywhere).
    workers : int
        Worker processes of the local cluster (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:8786``) instead of a local cluster.
    processes : bool
        Local cluster of processes (default) or of threads in this process (tests).
    progress : bool
        Progress bar on stderr.
    client : distributed.Client, optional
        A client to run on instead (left open; ``workers`` and ``scheduler`` unused).

    Returns
    -------
    FleetResult

    Raises
    ------
    ValueError
        For no groups, duplicate group names, bad options; never for a bad log.
    """
    opts = options or AnalyzeOptions()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: must be an int >= 1, got {workers!r}")
    groups = list(groups)
    if not groups:
        raise ValueError("fleet: no groups (give logs or a manifest)")
    names = [g.name for g in groups]
    if len(set(names)) != len(names):
        raise ValueError(f"fleet: duplicate group name(s) {', '.join(sorted({n for n in names if names.count(n) > 1}))}")
    out = check_writable(out)
    rdir = out / "logs"
    rdir.mkdir(exist_ok=True)
    from roadclass.scenarios.sources.channel_map import as_channel_map

    records, tasks, reused, seen = [], [], 0, {}
    for g in groups:  # settings of the group: errors here are the user's (bad vehicle file, ...)
        vehicle = load_vehicle(g.vehicle)
        cmap = as_channel_map(list(g.channel_map) if isinstance(g.channel_map, tuple) else g.channel_map)
        if g.dbc is not None and not Path(g.dbc).is_file():
            raise FileNotFoundError(f"group {g.name}: no such DBC file {g.dbc!r}")
        settings = {"options": {**opts.to_dict(), "timestamps": opts.timestamps}, "vehicle": vehicle.to_dict(),
                    "channel_map": cmap.to_dict(), "dbc": None if g.dbc is None else file_sha256(g.dbc)}
        for path, bike in g.logs:
            base = {"schema": RESULT_SCHEMA, "path": path, "group": g.name, "bike": bike}
            try:
                sha = file_sha256(path)
            except OSError as exc:
                records.append({**base, "sha256": None, "key": None, "status": "failed",
                                "error": f"cannot read the file ({exc.strerror or exc})"})
                continue
            if sha in seen:
                records.append({**base, "sha256": sha, "key": None, "status": "failed",
                                "error": f"duplicate: same content as {seen[sha]} (counted once)"})
                continue
            seen[sha] = path
            key = settings_key(sha, settings)
            rfile = rdir / f"{key}.json"
            if rfile.is_file():
                try:
                    rec = json.loads(rfile.read_text(encoding="utf-8"))
                    if rec.get("status") == "ok" and rec.get("key") == key:
                        records.append({**rec, "path": path, "group": g.name, "bike": bike})
                        reused += 1
                        continue
                except (OSError, ValueError):
                    pass  # unreadable: computed again
            records.append(None)  # placeholder, filled when the task finishes
            tasks.append({**base, "sha256": sha, "key": key, "index": len(records) - 1,
                          "vehicle": g.vehicle, "dbc": g.dbc, "channel_map": list(g.channel_map)
                          if isinstance(g.channel_map, tuple) else g.channel_map, "options": opts.to_dict()})

    slot = {t["key"]: t["index"] for t in tasks}

    def on_result(rec):
        write_json(rec, rdir / f"{rec['key']}.json")
        records[slot[rec["key"]]] = rec

    run_tasks(tasks, on_result, client=client, workers=workers, scheduler=scheduler, processes=processes,
              progress=progress)
    n_failed = sum(1 for r in records if r["status"] != "ok")

    ok = [r for r in records if r["status"] == "ok"]
    per_log = {}
    for r in ok:
        p = UsageProfile.from_dict(r["profile"])
        per_log[r["sha256"]] = (r, p)
    bikes, gprof = {}, {}
    for g in groups:
        mine = [(r, p) for r, p in per_log.values() if r["group"] == g.name]
        if mine:
            gprof[g.name] = merge_profiles([p for _, p in mine])
            for b in sorted({r["bike"] for r, _ in mine}):
                bikes[(g.name, b)] = merge_profiles([p for r, p in mine if r["bike"] == b])
    fleet = merge_profiles([p for _, p in per_log.values()]) if per_log else None
    files = []
    for name, prof in gprof.items():
        files.extend(prof.save(out / "groups" / name))
    if fleet is not None:
        files.extend(fleet.save(out / "fleet"))
    summary = fleet_summary(records, gprof, fleet, bikes, {**opts.to_dict(), "groups": {
        g.name: {"vehicle": g.vehicle, "dbc": g.dbc, "channel_map": g.channel_map, "logs": len(g.logs)}
        for g in groups}})
    if not opts.timestamps:
        for x in summary["logs"]:
            x.pop("path", None)
    files.append(write_json(summary, out / "fleet.json"))
    files.extend(_tables(records if opts.timestamps else [{**r, "path": None} for r in records], out))
    from roadclass.reports.fleet import write_fleet_html

    files.append(write_fleet_html(summary, out / "fleet_report.html"))
    return FleetResult(summary, fleet, gprof, computed=len(tasks), reused=reused, failed=n_failed, files=files)

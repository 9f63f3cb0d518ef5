"""Run specifications: what a bench run plays (road definition, band limit, ramps).

A StartRun request carries its run specification as YAML text (``spec_yaml``); a run spec
file holds the same mapping. :func:`run_spec_from_dict` and :func:`run_spec_from_yaml`
validate it into a :class:`RunSpec`, naming the key, the value and what is allowed; its
:meth:`RunSpec.profile` is the road the actuator plays, the same samples wherever it is built.

Examples
--------
>>> spec = run_spec_from_dict({"road": {"type": "bump", "height": 0.04, "length": 0.3, "speed": 10.0}})
>>> spec.kind, spec.road["height"]
('bump', 0.04)
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fosusp_core.errors import ParameterError, SampleError

if TYPE_CHECKING:
    from collections.abc import Mapping

    from numpy.typing import ArrayLike, NDArray

    from fosusp_core.actuation import ActuatorLimits, CommandPlan
    from fosusp_core.road import RoadProfile

__all__ = [
    "RUN_KINDS",
    "MAX_RUN_SECONDS",
    "MAX_SPEED",
    "check_speed",
    "RunSpec",
    "run_spec_from_dict",
    "run_spec_from_yaml",
    "read_drive_csv",
    "drive_samples",
    "drive_csv",
    "check_drive",
    "pin_drive",
    "DriveFileError",
]

RUN_KINDS = ("iso8608", "bump", "file")
"""Road kinds a run specification can ask for."""

MAX_RUN_SECONDS = 3600.0
"""Longest road a run spec may ask for [s] (``duration``, a bump's ``lead_in``).

The actuator plans a whole run before it starts (several arrays of every sample): an hour at
the highest bench rate (10 kHz) is 36 M samples, about 0.3 GB each; a longer one would exhaust
the memory instead of being refused.
"""

MAX_SPEED = 1000.0
"""Fastest vehicle speed a run, a campaign or ``fosusp simulate`` may ask for [m/s].

Beyond any vehicle, yet above the speeds whose roads the actuator's limits refuse (400 m/s is
such a run: a campaign refuses it before it starts, the actuator when asked to play it); far
beyond it 1e300 m/s overflows the road's PSD."""

_RUN_KEYS = {
    "iso8608": {"type", "class", "speed", "duration", "seed", "method"},
    "bump": {"type", "height", "length", "speed", "lead_in", "duration"},
    "file": {"type", "path", "speed", "sha256"},
}
_SPEC_KEYS = {"road", "band_limit", "ramp_in", "ramp_out"}
_SHA256 = re.compile(r"[0-9a-f]{64}")


def _spec_number(
    where: str, value: object, unit: str, *, lo: float | None = 0.0, strict: bool = True, hi: float | None = None
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(where, value, f"a number [{unit}]")
    v = float(value)
    low = lo is not None and (v <= lo if strict else v < lo)
    if not math.isfinite(v) or low or (hi is not None and v > hi):
        bound = "" if lo is None else f" {'>' if strict else '>='} {lo:g}"
        top = "" if hi is None else f" and <= {hi:g} {unit}"
        raise ParameterError(where, value, f"a finite number{bound} {unit}".rstrip() + top)
    return v


def check_speed(where: str, value: object) -> float:
    """A vehicle speed [m/s] as every run and every bag manifest takes it: finite, > 0, at most :data:`MAX_SPEED`.

    One definition for the run spec's ``road.speed`` (every road kind) and the speed a bag's
    manifest records (:class:`fosusp_core.records.RunManifest`): a run whose spec passes is one
    the recorder can record. A road defined in time only (a drive file recorded without a
    speed) leaves ``speed`` out; 0 is no speed.

    Parameters
    ----------
    where : str
        The key, for the message (``road.speed``).
    value : object
        The value given.

    Returns
    -------
    float

    Raises
    ------
    ParameterError
        Naming ``where``, the value and what is allowed.

    Examples
    --------
    >>> check_speed("road.speed", 20)
    20.0
    >>> check_speed("road.speed", 0.0)
    Traceback (most recent call last):
    ...
    fosusp_core.errors.ParameterError: road.speed = 0.0 is not allowed: must be a finite number > 0 m/s and <= 1000 m/s
    """
    return _spec_number(where, value, "m/s", hi=MAX_SPEED)


@dataclass(frozen=True)
class RunSpec:
    """What a bench run plays: a road definition, its band limit and the ramps.

    Built from a mapping (the YAML of a StartRun request) by :func:`run_spec_from_dict`::

        road: {type: iso8608, class: C, speed: 20.0, duration: 20.0, seed: 7}
        band_limit: 25.0     # [Hz], the servo plays the road low-passed (road.band_limited)
        ramp_in: 1.0         # [s], cosine ramp-in (optional; the actuator's default otherwise)
        ramp_out: 1.0        # [s]

    Other roads: ``{type: bump, height, length, speed, lead_in, duration}`` (1 - cos bump, [m],
    [m/s], [s]; height and length in the ranges ``fosusp simulate`` takes) and
    ``{type: file, path}`` (a CSV of time [s] and displacement [m], uniformly sampled at the
    bench rate, optional ``speed`` [m/s] and ``sha256``, the SHA-256 of the file's bytes as 64
    lowercase hex digits: the file read must be that one, see :func:`pin_drive`).

    Attributes
    ----------
    road : dict
        The road definition, validated (numbers as floats).
    band_limit : float or None
        Low-pass cut-off [Hz] applied to the profile, ``None`` to play it as it is.
    ramp_in, ramp_out : float or None
        Ramp lengths [s]; ``None`` leaves them to the actuator's configuration.
    """

    road: dict[str, Any]
    band_limit: float | None = None
    ramp_in: float | None = None
    ramp_out: float | None = None

    @property
    def kind(self) -> str:
        return str(self.road["type"])

    def profile(self, fs: float, *, drive: bytes | None = None) -> RoadProfile:
        """The road profile at the bench rate ``fs`` [Hz], band-limited if asked.

        The same call gives the same samples wherever it runs (seeded generators), so an
        offline model of a run is given exactly the road the actuator played.

        Parameters
        ----------
        fs : float
            Bench rate [Hz].
        drive : bytes, optional
            A file road's drive file as bytes (e.g. the copy a bag keeps), read instead of
            ``road.path``; ignored by the other roads.

        Raises
        ------
        ParameterError
            Naming ``road.path``: the drive does not read, is not at ``fs``, or its SHA-256
            differs from ``road.sha256`` (the drive file changed after the run was planned);
            a sample of it that is not allowed as a :class:`DriveFileError`, at its line.
        """
        from fosusp_core.road import band_limited, bump, iso_road

        r = self.road
        if self.kind == "iso8608":
            prof = iso_road(
                str(r["class"]),
                float(r["speed"]),
                float(r["duration"]),
                fs=fs,
                seed=int(r.get("seed", 0)),
                method=str(r.get("method", "filtered_white_noise")),
            )
        elif self.kind == "bump":
            prof = bump(
                float(r.get("height", 0.05)),
                float(r.get("length", 0.3)),
                float(r.get("speed", 10.0)),
                fs=fs,
                lead_in=float(r.get("lead_in", 1.0)),
                duration=None if r.get("duration") is None else float(r["duration"]),
            )
        else:
            prof = _drive_profile(str(r["path"]), drive, r, fs)
        if self.band_limit is not None:
            prof = band_limited(prof, self.band_limit)
        return prof

    def plan(
        self, fs: float, limits: ActuatorLimits, *, ramp_in: float, ramp_out: float
    ) -> tuple[RoadProfile, CommandPlan]:
        """The actuator's plan of this run: :meth:`profile` at ``fs``, ramped and checked.

        The one call the actuator makes when asked to start the run, and that a campaign's
        check makes before anything starts, so the two cannot disagree.

        Parameters
        ----------
        fs : float
            Bench rate [Hz].
        limits : ActuatorLimits
            The actuator's limits.
        ramp_in, ramp_out : float
            The actuator's default ramps [s], for a spec that gives none.

        Returns
        -------
        tuple of RoadProfile and CommandPlan
            The road and the commands the actuator will send
            (:func:`fosusp_core.actuation.plan_run`).

        Raises
        ------
        fosusp_core.actuation.UnsafeProfileError
            The plan breaks a limit (first offending sample, the peak).
        ParameterError
            The road cannot be built at ``fs`` or is shorter than its ramps.

        Examples
        --------
        >>> from fosusp_core.actuation import ActuatorLimits
        >>> road = {"type": "bump", "height": 0.04, "length": 2.0, "speed": 5.0, "lead_in": 1.5, "duration": 4.0}
        >>> profile, plan = run_spec_from_dict({"road": road}).plan(
        ...     1000.0, ActuatorLimits(velocity=1.2, acceleration=150.0), ramp_in=1.0, ramp_out=1.0
        ... )
        >>> len(plan) == profile.z.size == 4000
        True
        """
        from fosusp_core.actuation import plan_run

        prof = self.profile(fs)
        ramp_in = ramp_in if self.ramp_in is None else self.ramp_in
        ramp_out = ramp_out if self.ramp_out is None else self.ramp_out
        return prof, plan_run(prof.z, fs, limits, ramp_in=ramp_in, ramp_out=ramp_out)


def _drive_profile(path: str, drive: bytes | None, road: Mapping[str, Any], fs: float) -> RoadProfile:
    """A file road's profile: its drive (``drive``, else the file at ``path``) checked, at ``fs``.

    Raises
    ------
    DriveFileError
        A sample that is not finite, a time that does not increase or a step off the period,
        at its line of the file.
    ParameterError
        Naming ``road.path``: the drive does not read, its SHA-256 is not ``road.sha256``, or
        its rate is not ``fs``.
    """
    from fosusp_core.road import from_samples

    raw = _read_drive(path) if drive is None else drive
    check_drive(raw, path=path, sha256=road.get("sha256"))
    data, lines = _drive_rows(raw, path=path)
    try:
        prof = from_samples(data[:, 0], data[:, 1], speed=float(road.get("speed", 0.0)), description=f"file {path}")
    except SampleError as e:
        raise DriveFileError(path, lines[e.sample], e) from e
    if abs(prof.fs - fs) > 1e-6 * fs:
        ms = " (the time column is in seconds: this looks like milliseconds)" if _is_ms(prof.fs, fs) else ""
        raise ParameterError("road.path sample rate [Hz]", round(prof.fs, 6), f"the bench rate {fs:g} Hz{ms}")
    return dataclasses.replace(prof, fs=fs)  # the bench's rate, not its estimate from the time column


class DriveFileError(ParameterError):
    """A drive file's sample that is not allowed, at its line of the file.

    Raised as a :class:`~fosusp_core.errors.ParameterError` of ``road.path``; its text names
    the file, the line (header and comment lines counted) and the column:
    ``road.path /lab/drive.csv:102: displacement = nan is not allowed: must be finite``.

    Parameters
    ----------
    path : str
        The drive file.
    line : int
        The 1-based line of the file that holds the sample.
    error : SampleError
        What is wrong with the sample (:func:`fosusp_core.road.from_samples`).
    """

    def __init__(self, path: str, line: int, error: SampleError) -> None:
        super().__init__("road.path", path, error.allowed)
        self.line = line
        self.problem = f"{error.quantity} = {error.value!r} is not allowed: must be {error.allowed}"

    def __str__(self) -> str:
        return f"road.path {self.value}:{self.line}: {self.problem}"


def _is_ms(rate: float, fs: float) -> bool:
    """A drive's rate a thousand times below the bench's: its time column written in milliseconds."""
    return abs(rate * 1000.0 - fs) <= 1e-6 * fs


def read_drive_csv(path: str) -> NDArray[np.float64]:
    """A drive file's samples: two columns, time [s] and displacement [m], comma-separated.

    Lines starting with ``#`` are comments; a first line of column names (``time_s,
    displacement_m``), as spreadsheets and loggers write, is skipped.

    Raises
    ------
    ParameterError
        Naming ``road.path``: the file does not read as such a CSV, or has another shape.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "drive.csv"
    >>> _ = f.write_text("time_s,displacement_m\\n0.0,0.0\\n0.001,0.0001\\n")
    >>> read_drive_csv(str(f)).tolist()
    [[0.0, 0.0], [0.001, 0.0001]]
    """
    return drive_samples(_read_drive(path), path=path)


def _read_drive(path: str) -> bytes:
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as e:
        raise ParameterError("road.path", path, f"a readable CSV of time [s], displacement [m] ({e})") from e


def drive_samples(raw: bytes, *, path: str) -> NDArray[np.float64]:
    """The samples of a drive file given as its bytes (see :func:`read_drive_csv`).

    Parameters
    ----------
    raw : bytes
        The file's content.
    path : str
        The file's name, for messages.

    Raises
    ------
    ParameterError
        Naming ``road.path``: the bytes do not read as such a CSV, or have another shape.

    Examples
    --------
    >>> drive_samples(b"0.0,0.0\\n0.001,0.0001\\n", path="drive.csv").shape
    (2, 2)
    """
    return _drive_rows(raw, path=path)[0]


def drive_csv(z: ArrayLike, fs: float) -> bytes:
    """The bytes of a drive file playing displacements ``z`` [m] at ``fs`` [Hz].

    The file :func:`read_drive_csv` reads: a line of column names, then ``time [s],
    displacement [m]`` per sample, sample ``k`` at ``k / fs``. Every value is written as the
    shortest text that reads back to the same float.

    Parameters
    ----------
    z : array_like
        The displacements, one per sample [m] (at least 2, finite).
    fs : float
        The sample rate [Hz] (the bench's: a drive at another rate is refused when it is played).

    Raises
    ------
    ParameterError
        Naming ``drive`` or ``drive rate [Hz]``: not a 1-D series of two or more finite real
        values (the first that is not finite named, ``drive[3]``), or a rate that is not
        finite and > 0.

    Examples
    --------
    >>> drive_csv([0.0, 0.001], 1000.0).decode().splitlines()
    ['time_s,displacement_m', '0.0,0.0', '0.001,0.001']
    >>> float(drive_samples(drive_csv([0.0, 1 / 3], 1000.0), path="d.csv")[1, 1]) == 1 / 3
    True
    """
    if isinstance(fs, bool) or not (isinstance(fs, int | float) and math.isfinite(fs) and fs > 0):
        raise ParameterError("drive rate [Hz]", fs, "a finite rate > 0")
    fs = float(fs)  # a numpy float's repr is not a number a CSV holds
    allowed = "a 1-D series of two or more real displacements [m]"
    try:
        given = np.asarray(z)
        if given.dtype.kind not in "iuf":
            raise TypeError(f"{given.dtype} values")
        values = given.astype(np.float64)
    except (TypeError, ValueError) as e:
        raise ParameterError("drive", f"{type(z).__name__} ({e})", allowed) from e
    if values.ndim != 1 or values.size < 2:
        raise ParameterError("drive", f"shape {values.shape}", allowed)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise ParameterError(f"drive[{bad[0]}]", float(values[bad[0]]), "a finite displacement [m]")
    # repr: the shortest text that reads back as the same float.
    lines = ["time_s,displacement_m", *(f"{k / fs!r},{v!r}" for k, v in enumerate(values.tolist()))]
    return ("\n".join(lines) + "\n").encode()


def _drive_rows(raw: bytes, *, path: str) -> tuple[NDArray[np.float64], list[int]]:
    """:func:`drive_samples`, and the 1-based line of the file each sample is on."""
    try:
        text = raw.decode("utf-8")
        rows = [(n, ln) for n, ln in enumerate(text.splitlines(), 1) if ln.strip() and not ln.lstrip().startswith("#")]
        if rows and any(c.isalpha() and c not in "eE" for c in rows[0][1]):
            rows = rows[1:]  # the column names
        data = np.loadtxt([ln for _, ln in rows], delimiter=",", ndmin=2)
    except (UnicodeDecodeError, ValueError) as e:
        raise ParameterError("road.path", path, f"a readable CSV of time [s], displacement [m] ({e})") from e
    if data.ndim != 2 or data.shape[1] != 2 or data.shape[0] < 2:
        raise ParameterError("road.path", path, f"two columns (time [s], displacement [m]); got {data.shape}")
    out: NDArray[np.float64] = data.astype(np.float64)
    return out, [n for n, _ in rows]


def check_drive(raw: bytes, *, path: str, sha256: object) -> str:
    """The SHA-256 of a drive file's bytes ``raw``, checked against the run spec's ``road.sha256``.

    Parameters
    ----------
    raw : bytes
        The drive file's content.
    path : str
        The file's name, for messages.
    sha256 : str or None
        The SHA-256 the run spec expects (``None``: no check).

    Returns
    -------
    str
        The SHA-256 of ``raw`` (64 lowercase hex digits).

    Raises
    ------
    ParameterError
        Naming ``road.path``, the file, its SHA-256 and the one expected.

    Examples
    --------
    >>> check_drive(b"", path="drive.csv", sha256=None)[:12]
    'e3b0c44298fc'
    """
    actual = hashlib.sha256(raw).hexdigest()
    if sha256 is not None and actual != sha256:
        raise ParameterError(
            "road.path",
            path,
            f"the file planned, SHA-256 {sha256} (road.sha256); it is {actual}: "
            "the drive file changed after the run was planned",
        )
    return actual


def pin_drive(spec: Mapping[str, Any] | str) -> Mapping[str, Any] | str:
    """A run spec whose file road names its drive file for good: absolute path and ``sha256``.

    The file is read once here; every process that plays or records the run (another working
    directory, another time) then reads the same path and checks that it holds the same bytes.
    Any other spec (another road, text that is not a run spec) is given back as it is: the
    actuator refuses what it cannot play.

    Parameters
    ----------
    spec : mapping or str
        The run spec, as a mapping or YAML text.

    Returns
    -------
    mapping or str
        ``spec`` with ``road.path`` absolute and ``road.sha256`` set, for a readable file road.

    Raises
    ------
    ParameterError
        Naming ``road.path``: the file does not read, or the spec gives a ``sha256`` that its
        bytes do not have (``road.sha256`` or ``road.speed``: not a SHA-256, not a speed).

    Examples
    --------
    >>> pin_drive({"road": {"type": "bump"}})
    {'road': {'type': 'bump'}}
    """
    from pathlib import Path

    from fosusp_core.errors import FosuspError
    from fosusp_core.yaml_files import load_yaml_text

    try:
        d = load_yaml_text(spec, source="run spec") if isinstance(spec, str) else dict(spec)
        road = d.get("road") if isinstance(d, dict) else None
    except (FosuspError, ValueError):
        return spec
    if not isinstance(road, dict) or road.get("type") != "file" or not isinstance(road.get("path"), str):
        return spec
    _file_road(road)  # a sha256 that is no SHA-256 is refused as such, not as another file
    path = str(Path(road["path"]).expanduser().resolve())
    raw = _read_drive(path)
    sha = check_drive(raw, path=path, sha256=road.get("sha256"))
    return {**d, "road": {**road, "path": path, "sha256": sha}}


def run_spec_from_dict(d: object) -> RunSpec:
    """Validate a run specification mapping (see :class:`RunSpec`).

    A road is at most :data:`MAX_RUN_SECONDS` long.

    Raises
    ------
    ParameterError
        Naming the key, the value and what is allowed.
    """
    from fosusp_core.errors import UnknownKeyError

    if not isinstance(d, dict):
        raise ParameterError("run spec", d, "a mapping with a 'road' key")
    for key in d:
        if key not in _SPEC_KEYS:
            raise UnknownKeyError("run spec", str(key), sorted(_SPEC_KEYS), path=(key,))
    road = d.get("road")
    if not isinstance(road, dict):
        raise ParameterError("road", road, "a mapping with a 'type' (" + ", ".join(RUN_KINDS) + ")")
    kind = road.get("type", "iso8608")
    if kind not in RUN_KINDS:
        raise ParameterError("road.type", kind, "one of " + ", ".join(RUN_KINDS))
    for key in road:
        if key not in _RUN_KEYS[kind]:
            raise UnknownKeyError(f"the {kind} road", str(key), sorted(_RUN_KEYS[kind]), path=("road", key))
    road_of = {"iso8608": _iso_road, "bump": _bump_road, "file": _file_road}[kind]
    out: dict[str, Any] = {"type": kind, **road_of(road)}
    band = d.get("band_limit")
    ramps = [d.get(k) for k in ("ramp_in", "ramp_out")]
    return RunSpec(
        road=out,
        band_limit=None if band is None else _spec_number("band_limit", band, "Hz"),
        ramp_in=None if ramps[0] is None else _spec_number("ramp_in", ramps[0], "s", strict=False),
        ramp_out=None if ramps[1] is None else _spec_number("ramp_out", ramps[1], "s", strict=False),
    )


def _iso_road(road: Mapping[str, Any]) -> dict[str, Any]:
    """The checked settings of an ISO 8608 road (class, speed, duration, seed, method)."""
    from fosusp_core.road import ISO_METHODS, iso_level

    for key in ("class", "speed", "duration"):
        if key not in road:
            raise ParameterError(f"road.{key}", None, "given")
    iso_level(str(road["class"]))
    out: dict[str, Any] = {"class": str(road["class"]).strip().upper()}
    out["speed"] = check_speed("road.speed", road["speed"])
    out["duration"] = _spec_number("road.duration", road["duration"], "s", hi=MAX_RUN_SECONDS)
    seed = road.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError("road.seed", seed, "an integer >= 0")
    out["seed"] = seed
    method = road.get("method", "filtered_white_noise")
    if method not in ISO_METHODS:
        raise ParameterError("road.method", method, "one of " + ", ".join(ISO_METHODS))
    out["method"] = method
    return out


def _spec_in(where: str, value: object, unit: str, span: tuple[float, float]) -> float:
    """A number in ``span`` [unit], both ends included, worded as ``fosusp simulate`` words its range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not span[0] <= float(value) <= span[1]:
        raise ParameterError(where, value, f"a number in {span[0]:g} .. {span[1]:g} {unit}")
    return float(value)


def _bump_road(road: Mapping[str, Any]) -> dict[str, Any]:
    """The checked settings given of a bump (the others take the bump's defaults).

    Height and length in :data:`fosusp_core.road.BUMP_HEIGHT_RANGE` and
    :data:`~fosusp_core.road.BUMP_LENGTH_RANGE`, the ranges ``fosusp simulate`` takes.
    """
    from fosusp_core.road import BUMP_HEIGHT_RANGE, BUMP_LENGTH_RANGE

    out: dict[str, Any] = {}
    for key, span in (("height", BUMP_HEIGHT_RANGE), ("length", BUMP_LENGTH_RANGE)):
        if key in road and road[key] is not None:
            out[key] = _spec_in(f"road.{key}", road[key], "m", span)
    if road.get("speed") is not None:
        out["speed"] = check_speed("road.speed", road["speed"])
    for key, unit, lo, strict, hi in (
        ("lead_in", "s", 0.0, False, MAX_RUN_SECONDS),
        ("duration", "s", 0.0, True, MAX_RUN_SECONDS),
    ):
        if key in road and road[key] is not None:
            out[key] = _spec_number(f"road.{key}", road[key], unit, lo=lo, strict=strict, hi=hi)
    return out


def _file_road(road: Mapping[str, Any]) -> dict[str, Any]:
    """The checked settings of a road read from a CSV file (its path, and a SHA-256 and speed if given)."""
    if not isinstance(road.get("path"), str) or not road["path"]:
        raise ParameterError("road.path", road.get("path"), "the path of a CSV file (time [s], displacement [m])")
    out: dict[str, Any] = {"path": road["path"]}
    if "sha256" in road:
        sha = road["sha256"]
        if not isinstance(sha, str) or not _SHA256.fullmatch(sha):
            raise ParameterError("road.sha256", sha, "the SHA-256 of the drive file, 64 lowercase hex digits")
        out["sha256"] = sha
    if "speed" in road:  # a drive recorded without a speed leaves it out
        out["speed"] = check_speed("road.speed", road["speed"])
    return out


def run_spec_from_yaml(text: str, *, source: str = "spec_yaml") -> RunSpec:
    """Validate a run specification given as YAML text (a StartRun request's ``spec_yaml``).

    The text is read by :func:`fosusp_core.yaml_files.load_yaml_text`, as a run spec file is:
    a duplicate key is refused and ``1e-3`` is a number.

    Raises
    ------
    fosusp_core.errors.YamlError
        ``SOURCE:LINE: problem`` if the text is not YAML or holds no mapping.
    ParameterError
        Naming the key, the value and what is allowed (see :func:`run_spec_from_dict`).

    Examples
    --------
    >>> run_spec_from_yaml("road: {type: bump, height: 0.04, length: 0.3, speed: 10.0}").road["type"]
    'bump'
    """
    from fosusp_core.yaml_files import load_yaml_text

    return run_spec_from_dict(load_yaml_text(text, source=source, mapping_of="run settings with a 'road' key"))

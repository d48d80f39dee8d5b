"""heft: robot payload inertial parameters from wrist force/torque data.

The C++ library's bindings (module ``heft._heft``) plus two conveniences written in Python:
:func:`estimate` (what ``heft estimate`` does, on a log file or on arrays) and :func:`simulate`
(what ``heft simulate`` does). See docs/python.md.
"""

import json as _json
import os as _os

import numpy as _np

from ._heft import *  # noqa: F401,F403  (the bindings are the API)
from ._heft import (  # noqa: F401  (named for readers and linters)
    BatchLeastSquares,
    EstimationOptions,
    InertialParameters,
    LogFormatError,
    ParameterKalmanFilter,
    RecursiveLeastSquares,
    RecursiveTotalLeastSquares,
    RigidPayload,
    Robot,
    RobotModel,
    RobotModelError,
    load_robot_model,
    regressor,
    robot_preset,
)
from . import _heft

__version__ = _heft.__version__  # the C++ library's version (heft/version.hpp)

__all__ = [name for name in dir(_heft) if not name.startswith("_")] + ["Live", "estimate", "read_log", "simulate", "spring"]

_ARRAY_KEYS = ("t", "wrench", "specific_force", "a", "g", "w", "dw", "q", "dq", "ddq")


def _robot_model(robot):
    if robot is None:
        return None
    if isinstance(robot, RobotModel):
        return robot
    if isinstance(robot, Robot):
        return robot.model
    if isinstance(robot, (str, _os.PathLike)):
        return load_robot_model(_os.fspath(robot))
    raise TypeError("robot: expected None, a preset name or path, a RobotModel or a Robot, got %r" % type(robot).__name__)


def _array(value, name):
    if value is None:
        return None
    a = _np.asarray(value, dtype=_np.float64)
    return a


def read_log(path, strict=False, joint_count=0, columns=""):
    """A log file (CSV, docs/log_format.md) as numpy arrays, read by heft's C++ reader.

    Returns a dict: ``t`` (n,), ``wrench`` (n, 6), then ``specific_force``, ``w`` and (if logged)
    ``dw``, each (n, 3), for a sensor-frame log, or ``q`` and (if logged) ``dq``, ``ddq``, each
    (n, dof), for a joint-space log; and ``info`` (header, rows_read, rows_skipped, errors, ...).
    Bad rows are skipped and counted (``strict``: the first raises LogFormatError). The arrays
    own the reader's buffers: no copy is made. The dict can be passed to :func:`estimate`.
    ``columns`` maps a foreign CSV's columns to heft's, as the CLI's ``--columns`` (e.g.
    ``"plotjuggler"`` or ``"fx=Fx,fy=Fy,t=stamp*1e-9"``; docs/log_format.md, "Foreign CSVs"); a
    malformed map raises ValueError.
    """
    return _heft.read_log(_os.fspath(path), bool(strict), int(joint_count), str(columns))


# Older keyword names of heft.estimate, kept: each is one EstimationOptions field (or, for
# channel_sigma and q_*, part of one).
_ALIASES = {
    "cutoff_hz": "cutoff",
    "sigma_specific_force": "noise_accel",
    "sigma_angular_velocity": "noise_gyro",
    "sigma_angular_acceleration": "noise_angular_accel",
}
_PROCESS_NOISE_ALIASES = ("q_mass", "q_first_moment", "q_inertia", "q_force_bias", "q_torque_bias")


def _estimate_options(options, keywords, what="estimate()"):
    """The EstimationOptions ``heft.estimate`` runs with: ``options`` (an EstimationOptions or None:
    the CLI's defaults) with ``keywords`` set on it by name. An unknown name is a TypeError naming it
    and the closest valid one."""
    names = EstimationOptions.names()
    keywords = dict(keywords)
    canonical = {}
    for old, new in _ALIASES.items():
        if old in keywords:
            if new in keywords:
                raise TypeError("%s: give %s or %s, not both" % (what, new, old))
            canonical[new] = keywords.pop(old)
    q = {k: keywords.pop(k) for k in _PROCESS_NOISE_ALIASES if k in keywords}
    if q:
        if "process_noise" in keywords:
            raise TypeError("%s: give process_noise or %s, not both" % (what, ", ".join(sorted(q))))
        canonical["process_noise"] = [float(q.get(k, 0.0)) for k in _PROCESS_NOISE_ALIASES]
    if "channel_sigma" in keywords:
        sigma = keywords.pop("channel_sigma")
        if sigma is not None:
            if "noise_force" in keywords or "noise_torque" in keywords:
                raise TypeError("%s: give noise_force/noise_torque or channel_sigma, not both" % what)
            sigma = _np.asarray(sigma, dtype=_np.float64).reshape(-1)
            if sigma.shape != (6,) or not (sigma[0] == sigma[1] == sigma[2] and sigma[3] == sigma[4] == sigma[5]):
                raise ValueError("%s: channel_sigma must be 6 values, the force's three equal and the torque's three "
                                 "equal (the CLI's --noise-force and --noise-torque), got %r" % (what, sigma.tolist()))
            canonical["noise_force"] = float(sigma[0])
            canonical["noise_torque"] = float(sigma[3])
    for name in keywords:
        if name not in names:
            candidates = list(names) + list(_ALIASES) + list(_PROCESS_NOISE_ALIASES) + ["channel_sigma"] + list(_ARRAY_KEYS)
            hint = _heft._closest_name(name, candidates)
            raise TypeError("%s got an unexpected keyword argument %r%s" % (
                what, name, "; did you mean %r?" % hint if hint else ""))
    canonical.update(keywords)
    if options is None:
        return EstimationOptions(**canonical)
    if not isinstance(options, EstimationOptions):
        raise TypeError("%s: options must be a heft.EstimationOptions, got %r" % (what, type(options).__name__))
    return options.replace(**canonical)


def estimate(log=None, *, options=None, **keywords):
    """Estimates the payload from a log, as ``heft estimate`` does; returns the result JSON as a dict.

    ``log`` is a path to a CSV log (read by the C++ reader: bad rows skipped and counted, or fatal
    with ``strict``), or a mapping of arrays (e.g. what :func:`read_log` returns), or None with the
    arrays as keyword arguments: ``t`` (n,), ``wrench`` (n, 6), and either ``specific_force``
    (or ``a`` and ``g``), ``w`` and optionally ``dw`` (each (n, 3), sensor frame), or ``q`` and
    optionally ``dq``, ``ddq`` ((n, dof), with ``robot``). Arrays must be finite with ``t``
    increasing (a ValueError names the array and row otherwise).

    The other keywords are the CLI's options (docs/cli.md), named as :class:`EstimationOptions`
    names them: the option without its dashes, '-' as '_' (``method``, ``bias``, ``bias_drift``,
    ``forgetting``, ``forgetting_mode``, ``huber``, ``wrench_sign``, ``strict``, ``cutoff``,
    ``noise_force``, ``noise_torque``, ``noise_accel``, ``noise_gyro``, ``noise_angular_accel``,
    ``process_noise``, ``static``, ``detect_changes``, ``false_alarm_interval``,
    ``detector_cutoff``, ``columns``, ``bounds``, ``shape``, ``prior``, ``robot``, ``base_link``,
    ``tip``, ``wrench_topic``, ``joint_topic``, ``imu_topic``, ``ignore_joints`` (``log`` a ROS
    bag), ``trace``, ``trace_interval``), each with the CLI's default; ``options`` an
    EstimationOptions to start from. ``robot`` may also be a RobotModel or a Robot. ``cutoff``
    takes a frequency in Hz, "auto" or "none"; None (the default) is heft estimate's default: the
    automatic cutoff for a sensor-frame log with ``dw``, no filter for a joint-space log with
    ``dq`` and ``ddq``. Older names are accepted: ``cutoff_hz`` (cutoff), ``sigma_specific_force``,
    ``sigma_angular_velocity``, ``sigma_angular_acceleration`` (noise_accel, noise_gyro,
    noise_angular_accel), ``q_mass``, ``q_first_moment``, ``q_inertia``, ``q_force_bias``,
    ``q_torque_bias`` (process_noise), ``channel_sigma`` (6 values: noise_force three times, then
    noise_torque three times). An unknown keyword is a TypeError naming it and the closest valid
    name; a bad value a ValueError naming the CLI option; a malformed bounds, shape or prior file
    an error naming file, line and field.
    """
    keywords = dict(keywords)
    arrays = {k: keywords.pop(k) for k in _ARRAY_KEYS if k in keywords}
    robot_model = None
    robot = keywords.get("robot")
    if robot is not None and not isinstance(robot, (str, _os.PathLike)):
        robot_model = _robot_model(keywords.pop("robot"))
    opts = _estimate_options(options, keywords)
    if isinstance(log, (str, _os.PathLike)):
        if arrays:
            raise TypeError("estimate: give a path or arrays, not both (got %s)" % ", ".join(sorted(arrays)))
        text = _heft._estimate_path(_os.fspath(log), opts, robot_model)
    else:
        given = {}
        if log is not None:
            if not hasattr(log, "keys"):
                raise TypeError("estimate: log must be a path, a mapping of arrays or None, got %r" % type(log).__name__)
            given.update({k: v for k, v in log.items() if k != "info"})
        given.update(arrays)
        unknown = sorted(set(given) - set(_ARRAY_KEYS))
        if unknown:
            raise TypeError("estimate: unknown array(s) %s (expected some of %s)" % (", ".join(unknown), ", ".join(_ARRAY_KEYS)))
        text = _heft._estimate_arrays(*(_array(given.get(k), k) for k in _ARRAY_KEYS), opts, robot_model)
    return _json.loads(text)


class Live:
    """``heft live``'s estimation fed one sample at a time, e.g. from a ROS 2 callback.

    The options are :func:`estimate`'s keywords (or ``options``, an EstimationOptions), with ``heft
    live``'s rules: no automatic cutoff (unfiltered unless ``cutoff`` is a frequency in Hz), and
    ``detect_changes`` restarts the estimate at each change. The stream's columns are fixed here:
    sensor-frame samples (``has_dw``: whether each carries ``dw``), or with ``joint_space=True`` and
    ``robot`` joint positions (``has_dq``, ``has_ddq``). ``report_every`` (s of stream time, 0: never)
    sets when :meth:`push` says a report is due; ``compensate``: after each :meth:`result`, every
    sample's contact wrench (the payload's own wrench removed, as ``heft live --compensate``).
    """

    def __init__(self, options=None, *, report_every=0.0, compensate=False, joint_space=False, has_dw=True,
                 has_dq=False, has_ddq=False, **keywords):
        keywords = dict(keywords)
        robot_model = None
        robot = keywords.get("robot")
        if robot is not None and not isinstance(robot, (str, _os.PathLike)):
            robot_model = _robot_model(keywords.pop("robot"))
        opts = _estimate_options(options, keywords, "Live()")
        self._live = _heft._Live(opts, robot_model, float(report_every), bool(compensate), bool(joint_space),
                                 bool(has_dw), bool(has_dq), bool(has_ddq))

    def push(self, t, wrench, *, specific_force=None, a=None, g=None, w=None, dw=None, q=None, dq=None, ddq=None):
        """One sample (SI units, the log format's columns: docs/log_format.md). Returns a dict:
        ``report_due`` (the schedule's time for :meth:`result` came), ``replayed`` (after
        :meth:`load`: at or before the checkpoint's last sample, skipped), ``skipped`` (its time is not after the previous sample's: skipped and counted, as
        ``heft live``'s reader does), ``contact`` (with compensation and an estimate: the contact
        wrench, 6 values, else None), ``contact_std`` and ``contact_t`` with it. A sample the
        estimator rejects is counted, not raised; a malformed one (a wrong shape, a missing column, a
        non-finite t) is a ValueError."""
        return self._live.push(float(t), wrench, specific_force, a, g, w, dw, q, dq, ddq)

    def result(self):
        """The estimate so far, as :func:`estimate`'s dict (the result JSON). With compensation, the
        contact wrenches of the samples after it use this estimate."""
        return _json.loads(self._live.result())

    def save(self, path):
        """Writes the whole state to a checkpoint file (atomically, with a CRC), as ``heft live
        --checkpoint`` does."""
        self._live.save(_os.fspath(path))

    def load(self, path):
        """Restores a state :meth:`save` wrote from a Live with the same options and columns (else a
        RuntimeError naming the mismatch), into this one, which must not have taken a sample yet.
        Samples up to the saved last one are then skipped as ``replayed``: a stream replayed from its
        start ends where the uninterrupted one ends, bit for bit."""
        self._live.load(_os.fspath(path))

    @property
    def samples(self):
        """Samples pushed into the session (after any replay skip)."""
        return self._live.samples

    @property
    def replayed(self):
        """Samples skipped after :meth:`load` as already in the checkpoint."""
        return self._live.replayed


def spring(log, tool, pivot=None, method=None, robot=None, *, cutoff_hz=None, wrench_sign=1.0, strict=False,
           columns="", diagonal=False, max_relative_std=0.2, settle=-1.0, max_frequency_hz=50.0):
    """Identifies an item swinging on a spring-damped ball joint below ``tool``, as ``heft spring``.

    ``log``: a sensor-frame log, or with ``robot`` (preset name, path, RobotModel or Robot) a
    joint-space log (q1..qN, optionally dq, ddq: read through the same joint conditioner as
    :func:`estimate`; ``cutoff_hz`` its low-pass when dq/ddq are derived). ``tool``: a RigidPayload
    or a payload .json path. ``pivot``: x, y, z (m, sensor frame), or None to estimate it (method
    "time" only, then the default; else the default method is "sine"). Returns the result JSON of
    ``heft spring -o`` as a dict (docs/compliant_payload.md). Raises SpringIdentificationError (a
    RuntimeError) with the reason when the data cannot determine a quantity, LogFormatError for a bad
    log, ValueError for bad arguments.
    """
    if method is None:
        method = "time" if pivot is None else "sine"
    if isinstance(tool, (str, _os.PathLike)):
        tool = _heft.resolve_payload(_os.fspath(tool), None)
    pivot_arg = None if pivot is None else _np.asarray(pivot, dtype=_np.float64).reshape(3)
    text = _heft._spring_path(_os.fspath(log), tool, pivot_arg, str(method), _robot_model(robot),
                              None if cutoff_hz is None else float(cutoff_hz), float(wrench_sign), bool(strict),
                              str(columns), bool(diagonal), float(max_relative_std), float(settle),
                              float(max_frequency_hz))
    return _json.loads(text)


def simulate(output, robot="ur5e", payload="hammer", *, grasp=None, trajectory="fourier", duration=0.0,
             rate=1000.0, sensor="ideal", sensor_bias=None, encoder="ideal", imu=None, seed=1, frame="joint",
             write_dq=True, write_ddq=True, q0=None, harmonics=5, period=10.0, waypoints=6, sine_joint=0,
             sine_amplitude=0.3, sine_frequency=1.0, controller_error=0.0, sensor_drift=None):
    """Simulates an arm carrying a payload and writes the log to ``output``, as ``heft simulate``.

    ``robot``: preset name, path or RobotModel; ``payload``: a workshop tool name, a payload .json
    path, or a RigidPayload; ``grasp``: x,y,z[,roll,pitch,yaw] (or 4x4) of the payload in S (names
    and files only); ``trajectory``: "fourier", "sine", "stop-and-go" or a CSV path (t, q1..qN);
    ``sensor_bias``, ``sensor_drift``: a constant F/T offset and its linear drift per second
    (fx,fy,fz,tx,ty,tz; ``--sensor-bias``, ``--sensor-drift``); ``duration`` 0: the trajectory's own. Returns a dict: the run's report (rows, steps, offsets,
    ...), ``truth`` (the payload's mass, com, inertia_com as the CLI's --truth file) and ``payload``.
    """
    robot_arg = _os.fspath(robot) if isinstance(robot, _os.PathLike) else robot
    if isinstance(robot_arg, Robot):
        robot_arg = robot_arg.model
    payload_arg = _os.fspath(payload) if isinstance(payload, _os.PathLike) else payload
    report = _heft._simulate(
        _os.fspath(output), robot_arg, payload_arg, _array(grasp, "grasp"), _os.fspath(trajectory),
        float(duration), float(rate), sensor, _array(sensor_bias, "sensor_bias"), encoder, imu or "", int(seed),
        frame, bool(write_dq), bool(write_ddq), _array(q0, "q0"), int(harmonics), float(period), int(waypoints),
        int(sine_joint), float(sine_amplitude), float(sine_frequency), float(controller_error),
        _array(sensor_drift, "sensor_drift"))
    report["truth"] = _json.loads(report.pop("truth_json"))
    return report

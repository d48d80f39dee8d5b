"""heft.EstimationOptions is the struct the CLI registers its estimation options on (the library's
EstimationSettings): every option `heft estimate` registers with CLI11 (listed by the CLI itself,
`heft estimate --options-json`) is reachable from heft.estimate under the documented name mapping
(the long name without its dashes, '-' as '_'), with the same default; so are `heft live`'s
estimation options. An unknown keyword is a TypeError naming it and the closest valid name."""
import inspect
import json
import subprocess

import pytest

import heft
from test_estimate import assert_same, cli_estimate

# `heft estimate` options with no Python counterpart, and why. Nothing else may be missing.
NOT_IN_PYTHON = {
    "--help": "prints the command's help; Python: help(heft.estimate), help(heft.EstimationOptions)",
    "--output": "where the CLI writes the result JSON; heft.estimate returns it as a dict",
    "--quiet": "silences the CLI's summary on stdout; heft.estimate prints nothing",
    "--fail-on": "sets the CLI's exit status; Python reads result['diagnostics'] (docs/diagnostics.md)",
}


def python_name(option):
    """The documented mapping: LOG is heft.estimate's first parameter, `log`; an option is its
    first long name without the dashes, '-' written '_'."""
    if option["positional"]:
        return option["name"].lower()
    return option["name"].lstrip("-").replace("-", "_")


def cli_options(cli, command):
    listing = subprocess.run([cli, command, "--options-json"], check=True, capture_output=True, text=True).stdout
    data = json.loads(listing)
    assert data["command"] == command
    return data["options"]


def python_default_as_cli_prints_it(value):
    """A Python default written as CLI11 writes a default (an ostream's, 6 significant digits)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "%g" % value
    if isinstance(value, list):
        return "[" + ",".join("%g" % v for v in value) + "]"
    return value


def other_value(value):
    """A value of the same type as `value` and unlike it (set only: not validated until estimate)."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, float):
        return value + 0.25
    if isinstance(value, list):
        return [1.0, 2.0, 3.0]
    return value + "x"


def check_reachable(option, defaults):
    name = python_name(option)
    assert name in defaults, "%s: no Python option %r (add it to EstimationSettings' binding or, with a reason, " \
                             "to NOT_IN_PYTHON)" % (option["name"], name)
    default = defaults[name]
    if option["flag"]:
        assert default is False, "%s: a flag, off unless given; Python's %s defaults to %r" % (option["name"], name,
                                                                                                default)
    else:
        assert python_default_as_cli_prints_it(default) == option["default"], \
            "%s: the CLI's default %r, Python's %s = %r" % (option["name"], option["default"], name, default)
    # Reachable through heft.estimate's keywords: what estimate() would run with carries the value.
    value = other_value(default)
    try:
        got = getattr(heft._estimate_options(None, {name: value}), name)
    except TypeError:  # a list of names, not of numbers (--ignore-joints)
        value = ["a", "b"]
        got = getattr(heft._estimate_options(None, {name: value}), name)
    assert got == value, "%s: estimate(%s=%r) runs with %r" % (option["name"], name, value, got)


def test_every_estimate_option_is_reachable_from_python_with_the_same_default(heft_cli):
    options = cli_options(heft_cli, "estimate")
    names = [o["name"] for o in options]
    assert "--cutoff" in names and "--huber" in names and "LOG" in names, names  # the listing is the real one
    defaults = heft.EstimationOptions().to_dict()
    checked = 0
    for option in options:
        if option["name"] in NOT_IN_PYTHON:
            continue
        if option["positional"]:
            assert python_name(option) in inspect.signature(heft.estimate).parameters
            continue
        check_reachable(option, defaults)
        checked += 1
    stale = sorted(set(NOT_IN_PYTHON) - set(names))
    assert not stale, "NOT_IN_PYTHON names options heft estimate no longer has: %s" % stale
    # ... and nothing in Python that the CLI lacks: each field is one of heft estimate's options.
    mapped = {python_name(o) for o in options}
    assert sorted(set(defaults) - mapped) == [], "Python options the CLI does not have"
    assert checked == len(defaults)
    print("heft estimate: %d options, %d reachable from Python, %d listed as CLI-only" % (
        len(options), checked, len([o for o in options if o["name"] in NOT_IN_PYTHON])))


def test_live_estimation_options_are_the_same_struct(heft_cli):
    """heft live registers the same estimation options (AddEstimationOptions, on the same struct);
    its other options configure its input and output streams (--udp, --netft, --checkpoint, ...),
    which have no Python counterpart."""
    live = [o for o in cli_options(heft_cli, "live") if o["estimation"]]
    estimate = [o for o in cli_options(heft_cli, "estimate") if o["estimation"]]
    assert [(o["name"], o["default"]) for o in live] == [(o["name"], o["default"]) for o in estimate]
    assert len(live) > 20
    defaults = heft.EstimationOptions().to_dict()
    for option in live:
        if option["name"] not in NOT_IN_PYTHON:
            check_reachable(option, defaults)


def test_unknown_keywords_are_type_errors_naming_them(logs):
    path = logs["sensor"]["path"]
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'cutof_hz'; did you mean 'cutoff_hz'\?"):
        heft.estimate(path, cutof_hz=5)
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'hubr'; did you mean 'huber'\?"):
        heft.estimate(path, hubr=2.5)
    with pytest.raises(TypeError, match=r"'forgeting_mode'; did you mean 'forgetting_mode'\?"):
        heft.EstimationOptions(forgeting_mode="directional")
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'zzzz'$"):
        heft.estimate(path, zzzz=1)
    with pytest.raises(TypeError, match=r"EstimationOptions.huber: expected a number, got str"):
        heft.estimate(path, huber="2.5")
    with pytest.raises(TypeError, match=r"EstimationOptions.bias: expected True or False, got int"):
        heft.EstimationOptions(bias=1)
    with pytest.raises(TypeError):  # positions are not options
        heft.estimate(path, "rls")
    with pytest.raises(AttributeError):
        heft.EstimationOptions().cutof = 5
    with pytest.raises(TypeError, match="give cutoff or cutoff_hz, not both"):
        heft.estimate(path, cutoff=5, cutoff_hz=5)


def test_bad_values_name_the_option(logs):
    path = logs["sensor"]["path"]
    with pytest.raises(ValueError, match=r"--cutoff must be a positive frequency in Hz, 'auto' or 'none', got 'fast'"):
        heft.estimate(path, cutoff="fast")
    with pytest.raises(ValueError, match=r"--detector-cutoff must be a positive frequency in Hz or 'none', got '-1'"):
        heft.estimate(path, detect_changes=True, detector_cutoff=-1)
    with pytest.raises(ValueError, match="forgetting mode must be exponential or directional"):
        heft.estimate(path, method="rls", forgetting_mode="sideways")
    with pytest.raises(ValueError, match="--process-noise takes 3 to 5 values"):
        heft.estimate(path, method="kf", process_noise=[1e-4])
    with pytest.raises(ValueError, match="--noise-force must be a positive number"):
        heft.estimate(path, noise_force=0.0)
    with pytest.raises(ValueError, match="--huber applies to --method rls"):
        heft.estimate(path, huber=2.5)


@pytest.mark.parametrize("cli_args,kwargs", [
    (["--method", "rls", "--huber", "2.5"], dict(method="rls", huber=2.5)),
    (["--method", "rls", "--forgetting", "0.999", "--forgetting-mode", "directional"],
     dict(method="rls", forgetting=0.999, forgetting_mode="directional")),
    (["--detect-changes", "--false-alarm-interval", "1e4", "--detector-cutoff", "5"],
     dict(detect_changes=True, false_alarm_interval=1e4, detector_cutoff=5)),
    (["--detect-changes", "--detector-cutoff", "none"], dict(detect_changes=True, detector_cutoff="none")),
    (["--method", "kf", "--process-noise", "1e-4,1e-5,1e-6,1e-3,1e-4"],
     dict(method="kf", process_noise=[1e-4, 1e-5, 1e-6, 1e-3, 1e-4])),
    (["--cutoff", "7.5", "--noise-force", "0.2"], dict(cutoff=7.5, noise_force=0.2)),
], ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_newly_reachable_options_equal_cli(heft_cli, logs, tmp_path, cli_args, kwargs):
    """The options Python lacked before it bound the CLI's struct, against the CLI on the same log."""
    path = logs["sensor"]["path"]
    expected = cli_estimate(heft_cli, path, tmp_path, cli_args)
    assert_same(heft.estimate(path, **kwargs), expected, "path")
    assert_same(heft.estimate(heft.read_log(path), **kwargs), expected, "arrays")


def test_options_object_and_keywords(logs):
    path = logs["sensor"]["path"]
    opts = heft.EstimationOptions(method="rls", forgetting=0.999)
    assert repr(opts) == "EstimationOptions(method='rls', forgetting=0.999)"
    assert opts.replace(forgetting=1.0) == heft.EstimationOptions(method="rls")
    assert heft.EstimationOptions.names()[0] == "method"
    direct = heft.estimate(path, method="rls", forgetting=0.999, huber=2.0)
    assert heft.estimate(path, options=opts, huber=2.0) == direct
    assert opts.huber == 0.0  # options= is not modified
    opts.cutoff = 5
    assert opts.cutoff == "5"
    opts.cutoff = None
    assert opts.cutoff == ""


def test_a_ros_bag_equals_cli(heft_cli, logs, tmp_path):
    """The bag options: a ROS 1 bag written by ROS 1's own rosbag library (as
    tests/oracle/rosbag1_oracle_test.sh), joints in another order with a gripper joint among them,
    estimated from Python as by the CLI."""
    import os
    import sys
    pytest.importorskip("rosbag")
    pytest.importorskip("sensor_msgs.msg")
    source = os.environ.get("HEFT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
    bag = tmp_path / "joint.bag"
    names = "shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,wrist_3_joint"
    subprocess.run([sys.executable, os.path.join(source, "tests", "oracle", "rosbag1", "write_bag1.py"),
                    "--csv", str(logs["joint"]["path"]), "--out", str(bag), "--mode", "joint", "--joint-names", names,
                    "--order", "6,4,2,1,3,5", "--extra-joint", "robotiq_finger_joint"], check=True)
    topics = ["--wrench-topic", "/ft_sensor/wrench", "--joint-topic", "/joint_states"]
    expected = cli_estimate(heft_cli, bag, tmp_path, ["--robot", "ur5e", "--ignore-joints", "robotiq_finger_joint"]
                            + topics)
    got = heft.estimate(bag, robot="ur5e", wrench_topic="/ft_sensor/wrench", joint_topic="/joint_states",
                        ignore_joints=["robotiq_finger_joint"])
    assert_same(got, expected, "bag")
    assert heft.estimate(bag, robot=heft.robot_preset("ur5e"), wrench_topic="/ft_sensor/wrench",
                         joint_topic="/joint_states", ignore_joints="robotiq_finger_joint") == got
    with pytest.raises(ValueError, match="is a ROS bag: give --wrench-topic"):
        heft.estimate(bag, robot="ur5e")
    with pytest.raises(ValueError, match="apply to ROS bags"):
        heft.estimate(logs["sensor"]["path"], wrench_topic="/ft_sensor/wrench")
    with pytest.raises(ValueError, match="not to arrays"):
        heft.estimate(heft.read_log(logs["sensor"]["path"]), wrench_topic="/ft_sensor/wrench")

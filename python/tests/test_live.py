"""heft.Live: heft live's loop fed from Python. Against `heft live` on the same rows (the final line
equal to 1e-12, as heft.estimate against heft estimate), its report schedule, its contact wrenches, and
errors as Python exceptions."""
import json
import subprocess

import numpy as np
import pytest

import heft
from test_estimate import assert_same


def stream(live, d, joint_space=False):
    """Pushes every row of a read_log dict; the steps."""
    steps = []
    for k in range(len(d["t"])):
        if joint_space:
            motion = dict(q=d["q"][k], dq=d["dq"][k], ddq=d["ddq"][k])
        else:
            motion = dict(specific_force=d["specific_force"][k], w=d["w"][k], dw=d["dw"][k])
        steps.append(live.push(d["t"][k], d["wrench"][k], **motion))
    return steps


def cli_live_final(cli, path, args):
    with open(path, "rb") as f:
        out = subprocess.run([cli, "live", "--report-every", "0"] + args, stdin=f, capture_output=True, check=True)
    lines = [json.loads(line) for line in out.stdout.decode().splitlines()]
    assert lines[-1]["type"] == "final"
    final = lines[-1]
    for key in ("type", "t", "live"):
        final.pop(key)
    return final


@pytest.mark.parametrize("log,cli_args,keywords", [
    ("sensor", [], dict()),
    ("sensor", ["--method", "rls", "--bias"], dict(method="rls", bias=True)),
    ("sensor", ["--detect-changes"], dict(detect_changes=True)),
    ("sensor", ["--cutoff", "20", "--method", "kf"], dict(cutoff=20.0, method="kf")),
    ("joint", ["--robot", "ur5e"], dict(robot="ur5e")),
])
def test_live_equals_heft_live_on_the_same_rows(heft_cli, logs, log, cli_args, keywords):
    path = logs[log]["path"]
    d = heft.read_log(path, joint_count=6 if log == "joint" else 0)
    joint_space = log == "joint"
    live = heft.Live(joint_space=joint_space, has_dq=joint_space, has_ddq=joint_space, **keywords)
    stream(live, d, joint_space)
    ours = live.result()
    assert_same(ours, cli_live_final(heft_cli, path, cli_args))


def test_reports_fall_due_on_the_schedule_and_compensation_follows_the_first_result(logs):
    d = heft.read_log(logs["sensor"]["path"])
    live = heft.Live(report_every=1.0, compensate=True)
    due, contacts = 0, []
    for k in range(len(d["t"])):
        step = live.push(d["t"][k], d["wrench"][k], specific_force=d["specific_force"][k], w=d["w"][k], dw=d["dw"][k])
        assert step["replayed"] is False
        if step["contact"] is not None:
            contacts.append((step["contact"], d["wrench"][k]))
        if step["report_due"]:
            due += 1
            live.result()
        elif due == 0:
            assert step["contact"] is None  # no estimate yet: nothing to compensate with
    duration = d["t"][-1] - d["t"][0]
    assert due == int(duration)  # one a second of stream time, from the first sample
    assert len(contacts) > len(d["t"]) // 2
    # The hammer alone, no contact: what is left is the sensor's noise, far below the payload's wrench.
    residual = np.array([c for c, _ in contacts])
    wrench = np.array([w for _, w in contacts])
    assert np.sqrt(np.mean(residual[:, :3] ** 2)) < 0.05 * np.sqrt(np.mean(wrench[:, :3] ** 2))


def test_errors_name_what_is_wrong(logs):
    with pytest.raises(TypeError, match="cutof"):
        heft.Live(cutof=5.0)
    with pytest.raises(ValueError, match="cutoff auto needs the whole log"):
        heft.Live(cutoff="auto")  # as heft live: a stream has no automatic cutoff
    live = heft.Live()
    with pytest.raises(ValueError, match="wrench"):
        live.push(0.0, [1.0, 2.0, 3.0], specific_force=[0, 0, 9.81], w=[0, 0, 0], dw=[0, 0, 0])
    with pytest.raises(ValueError, match="missing dw"):
        live.push(0.0, np.zeros(6), specific_force=[0, 0, 9.81], w=[0, 0, 0])
    with pytest.raises(ValueError, match="robot"):
        heft.Live(joint_space=True)
    with pytest.raises(RuntimeError):
        heft.Live().result()  # nothing estimated yet


def test_a_sample_not_after_the_previous_is_skipped_counted_and_changes_nothing(logs):
    d = heft.read_log(logs["sensor"]["path"])
    plain, hit = heft.Live(), heft.Live()
    stream(plain, d)
    for k in range(len(d["t"])):
        motion = dict(specific_force=d["specific_force"][k], w=d["w"][k], dw=d["dw"][k])
        assert hit.push(d["t"][k], d["wrench"][k], **motion)["skipped"] is False
        if k == 600:  # the same time again, then an earlier one: as heft live's reader, both skipped
            assert hit.push(d["t"][k], d["wrench"][k], **motion)["skipped"] is True
            assert hit.push(d["t"][k - 3], d["wrench"][k], **motion)["skipped"] is True
    a, b = plain.result(), hit.result()
    assert a["phi"] == b["phi"] and a["covariance"] == b["covariance"] and a["samples_used"] == b["samples_used"]
    assert b["rows_skipped"] == 2 and b["rows_read"] == a["rows_read"] + 2
    assert len(b["row_errors"]) == 2 and "not after the previous" in b["row_errors"][0]


def test_a_run_saved_and_loaded_ends_bit_for_bit_where_the_whole_run_ends(logs, tmp_path):
    d = heft.read_log(logs["sensor"]["path"])
    whole = heft.Live(method="rls", bias=True)
    stream(whole, d)
    k = len(d["t"]) // 2
    first = heft.Live(method="rls", bias=True)
    for i in range(k):
        first.push(d["t"][i], d["wrench"][i], specific_force=d["specific_force"][i], w=d["w"][i], dw=d["dw"][i])
    path = tmp_path / "live.ckpt"
    first.save(path)
    resumed = heft.Live(method="rls", bias=True)
    resumed.load(path)
    steps = stream(resumed, d)  # the stream again from its start
    assert [s["replayed"] for s in steps] == [True] * k + [False] * (len(d["t"]) - k)
    assert resumed.replayed == k and resumed.samples == whole.samples
    assert resumed.result() == whole.result()
    with pytest.raises(RuntimeError, match="live.ckpt"):
        heft.Live(method="kf").load(path)  # other options: another fingerprint
    with pytest.raises(ValueError, match="no sample"):
        resumed.load(path)

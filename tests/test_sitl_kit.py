"""The SITL kit's own decisions, without SITL: where it finds binaries and params, which
instance it picks, and that a starved firmware is a failure with the firmware's words."""

from __future__ import annotations

import os
import socket
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from sitl_mock.ardupilot_sitl import (
    Sitl,
    SitlFailed,
    SitlUnavailable,
    base_port,
    binary_for,
    defaults_for,
    free_instance,
)

REPO = Path(__file__).resolve().parents[1]
STARVED = "PreArm: Internal errors 0x100000 l:0 flow_of_ctrl"


def fake_tree(tmp_path):
    """<src>/build/sitl/bin/{arducopter,arduplane} and the two places the params live."""
    bin_dir = tmp_path / "build" / "sitl" / "bin"
    bin_dir.mkdir(parents=True)
    for name in ("arducopter", "arduplane"):
        (bin_dir / name).write_text("#!/bin/sh\n")
        (bin_dir / name).chmod(stat.S_IRWXU)
    autotest = tmp_path / "Tools" / "autotest"
    (autotest / "default_params").mkdir(parents=True)
    (autotest / "models").mkdir()
    (autotest / "default_params" / "copter.parm").write_text("FRAME_CLASS 1\n")
    (autotest / "models" / "plane.parm").write_text("KFF_RDDRMIX 0.5\n")
    return bin_dir


def test_no_binary_is_a_one_line_skip_reason(monkeypatch, tmp_path):
    monkeypatch.delenv("ARDUPILOT_SITL", raising=False)
    one_line = r"^ARDUPILOT_SITL is not set \(path to the copter SITL binary\)$"
    with pytest.raises(SitlUnavailable, match=one_line):
        binary_for("copter")
    monkeypatch.setenv("ARDUPLANE_SITL", str(tmp_path / "nothing"))
    with pytest.raises(SitlUnavailable, match="is not an executable file"):
        binary_for("plane")


def test_params_are_found_beside_the_build_or_where_the_user_says(monkeypatch, tmp_path):
    monkeypatch.delenv("ARDUPILOT_DEFAULTS", raising=False)
    bin_dir = fake_tree(tmp_path)
    assert defaults_for("copter", bin_dir / "arducopter").name == "copter.parm"
    assert defaults_for("plane", bin_dir / "arduplane").parent.name == "models"
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "plane.parm").write_text("")
    monkeypatch.setenv("ARDUPILOT_DEFAULTS", str(mine))
    assert defaults_for("plane", bin_dir / "arduplane") == mine / "plane.parm"
    with pytest.raises(SitlUnavailable, match=r"no copter\.parm there"):
        defaults_for("copter", bin_dir / "arducopter")


def test_an_instance_whose_port_is_taken_is_passed_over():
    taken = socket.socket()
    taken.bind(("127.0.0.1", base_port(61) + 3))  # SERIAL2 of instance 61
    try:
        assert free_instance([61, 62]) == 62
        with pytest.raises(SitlFailed, match="no free SITL instance"):
            free_instance([61])
    finally:
        taken.close()


def test_a_starved_firmware_fails_with_its_own_words(tmp_path):
    sitl = Sitl("copter", tmp_path / "arducopter", texts=["EKF3 IMU0 is using GPS", STARVED])
    assert sitl.starved() == STARVED
    with pytest.raises(SitlFailed, match=r"starved at speedup 10 on this machine: .*flow_of_ctrl"):
        sitl.check()


def test_a_firmware_that_never_listens_is_a_failure_not_a_hang(tmp_path):
    """A binary that exits at once (here a shell script standing in for a broken build)."""
    bin_dir = fake_tree(tmp_path)
    (bin_dir / "arducopter").write_text("#!/bin/sh\necho 'bad option'\nexit 3\n")
    sitl = Sitl("copter", bin_dir / "arducopter", instance=62)
    with pytest.raises(SitlFailed, match=r"did not listen on TCP 6380 .*bad option.*status 3"):
        sitl.start(listen_timeout_s=30)
    assert sitl.process is not None and sitl.process.poll() == 3


@pytest.mark.slow
def test_the_fixture_skips_in_one_line_without_binaries():
    env = {k: v for k, v in os.environ.items() if k not in ("ARDUPILOT_SITL", "ARDUPLANE_SITL")}
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs",
                           "tests/test_sitl_firmware.py::test_upload_right_after_boot"],
                          capture_output=True, text=True, env=env, timeout=120, cwd=REPO)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "SKIPPED [1]" in done.stdout and "ARDUPILOT_SITL is not set" in done.stdout, done.stdout

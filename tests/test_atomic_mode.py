"""Files written atomically get the permissions a plain open() would give them."""

import os

from uavmon.atomic import write_text


def test_new_file_follows_umask(tmp_path):
    old = os.umask(0o022)
    try:
        write_text(tmp_path / "new.csv", "x\n")
    finally:
        os.umask(old)
    assert (tmp_path / "new.csv").stat().st_mode & 0o777 == 0o644


def test_replaced_file_keeps_its_mode(tmp_path):
    target = tmp_path / "kept.csv"
    target.write_text("old\n")
    target.chmod(0o640)
    write_text(target, "new\n")
    assert target.read_text() == "new\n"
    assert target.stat().st_mode & 0o777 == 0o640

"""`uavmon sweep --executor dask://…` against a real `distributed.LocalCluster` on 127.0.0.1:
the same seeds give the same bytes as the local executor; an unreachable scheduler is exit 1."""

import socket

import pytest
from sweep_kit import SMALL, outputs, small_sweep_dir, uavmon

from uavmon.cli.main import main

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    # Worker threads in this process (fast to start), but scheduler and workers talk over real TCP,
    # and the sweep's client is another process.
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
                      scheduler_port=0, dashboard_address=None) as cluster:
        yield cluster


@pytest.mark.timeout(120)
def test_dask_cluster_gives_the_local_executors_results(cluster, tmp_path_factory, tmp_path):
    local = small_sweep_dir(tmp_path_factory)
    host, port = cluster.scheduler_address.removeprefix("tcp://").rsplit(":", 1)
    assert host == "127.0.0.1"
    assert all(w.startswith("tcp://127.0.0.1:") for w in cluster.scheduler_info["workers"])
    out = tmp_path / "dask"
    proc = uavmon("sweep", *SMALL, "--executor", f"dask://127.0.0.1:{port}", "--workers", "2",
                  "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert f"dask at tcp://127.0.0.1:{port}, 2 workers" in proc.stdout
    assert outputs(out) == outputs(local)


@pytest.mark.timeout(60)
def test_unreachable_scheduler_is_one_line_exit_1(tmp_path, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    out = tmp_path / "sweep"
    status = main(["sweep", *SMALL, "--executor", f"dask://127.0.0.1:{port}", "--dask-timeout", "1",
                   "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 1
    assert len(err) == 1 and f"tcp://127.0.0.1:{port}" in err[0] and "cannot use the scheduler" in err[0], err
    assert not out.exists()

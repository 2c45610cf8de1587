"""Dask workers that run in another working directory still write where the client
expects (issue 18 item 5: a relative --out used to land in the workers' folder)."""

from __future__ import annotations

import os

import pytest
from helpers import write_protocol

from shiphandling.experiments.batch import batch_specs, participant_ids, run_batch
from shiphandling.experiments.catalogue import trial_folders
from shiphandling.experiments.protocol import load_protocol


@pytest.mark.slow
def test_relative_out_on_a_cluster_whose_workers_are_elsewhere(tmp_path, monkeypatch):
    from dask.distributed import Client, LocalCluster

    proto = write_protocol(tmp_path / "p.toml", '[[block.trial]]\nname = "t"\nship = "A10-4"\n'
                           'sea = "heavy"\nduration_s = 20.0\nrun_in_s = 2.0\n')
    specs = batch_specs(load_protocol(proto), participant_ids(2))
    client_dir, worker_dir = tmp_path / "client", tmp_path / "elsewhere"
    client_dir.mkdir()
    worker_dir.mkdir()
    monkeypatch.chdir(client_dir)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(os.chdir, str(worker_dir))
        assert set(client.run(os.getcwd).values()) == {str(worker_dir)}
        results = run_batch(specs, "rel2", scheduler=client, progress=False)
    assert [r["status"] for r in results] == ["complete", "complete"]
    assert len(trial_folders(client_dir / "rel2")) == 2
    assert not (worker_dir / "rel2").exists()

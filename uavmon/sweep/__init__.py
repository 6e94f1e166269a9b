"""Parameter sweeps: the paper's ε and grid studies, and any other, at scale.

- `values`: what `--param NAME=VALUES` may sweep and the value syntaxes.
- `spec`: the sweep's specification and its cells (datasets × the cross product), with ids.
- `worker`: one run as a small task, with per-process caches of tracks and scenarios.
- `executors`: local worker processes or a Dask cluster, behind one interface.
- `journal`: the append-only record of finished runs (what `--resume` reads).
- `tables`: the tidy tables (runs, cumulative VoI by hour), CSV or Parquet.
- `store`: the output directory, kept valid while the sweep runs.
- `runner`: the loop that ties them together; `progress`: the bar.
- `figures`: the impact of each swept parameter on VoI by simulation time.
"""

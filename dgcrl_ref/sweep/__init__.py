"""Sweeps: many runs of a grid or of the paper's named campaigns, in parallel on this machine
(a process per point) or on a Ray cluster, resumable at any moment (``python -m dgcrl_ref sweep``).

* :mod:`~dgcrl_ref.sweep.points`: the grid, the campaigns, each point and what it needs;
* :mod:`~dgcrl_ref.sweep.index`: ``sweep.json``, the state of every point, and the lock;
* :mod:`~dgcrl_ref.sweep.engines`: where points run (local processes, Ray);
* :mod:`~dgcrl_ref.sweep.drive`: the loop that starts points as their needs finish;
* :mod:`~dgcrl_ref.sweep.display`, :mod:`~dgcrl_ref.sweep.cost`: progress, ETA, estimates;
* :mod:`~dgcrl_ref.sweep.cli`: the command.
"""

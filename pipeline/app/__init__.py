"""The command line and what it runs above the core: ``cli`` (the ``gaitzmp`` commands) and ``console`` (what they
print), ``run`` (one scenario optimized, validated and drawn; a sweep's point), ``options`` (command-line values
checked before any work), ``examples`` (the examples of ``--help``), and the sweeps: ``sweepfile`` (the sweep
file), ``sweep`` (its points on Dask), ``sweeptable`` (its tables), ``cluster`` (the local Dask cluster)."""

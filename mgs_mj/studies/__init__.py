"""Many runs: grids of run specifications, the resumable results table, executors.

    sweep        run specs, the results table, the local/Dask executor and ``mgs-mj sweep``
"""

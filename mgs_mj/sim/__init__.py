"""The MuJoCo testbench: the MJCF scenes, the per-step coupling, the one ``run``.

    model        load ``models/*.xml`` with a Params applied (names, not indices)
    coupling     the compiled per-step hook between ``mj_step`` calls and the chunk loop
    simulate     ``run(excitation, params, load_ohm, duration_s) -> Result``, sinks, guards
    reference    an independent scipy integrator of the same equations (the oracle)
    benchmark    ``mgs-mj bench-speed``
"""

"""The design optimiser: the best MGS for a wearer's day, found with the testbench.

    mix         a day's activity mix (MIX.json): hours and motion source per activity
    variables   design variables with physical bounds and their couplings (radius, coil turns, ...)
    objective   a design's energy per day over the mix, per subject, evaluated by IMU runs (cached)
    optimise    the Optuna search (resumable SQLite study), held-out subjects, sensitivities, bound
    report      the JSON document and the HTML report
"""

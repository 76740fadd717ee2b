"""Files: the mgs-recording/1 format and run directories.

    recording    the one reader/writer of mgs-recording/1 (see docs/recording-format.md)
    runs         a simulated run to a run directory (recording + summary.json + trace.npz)
"""

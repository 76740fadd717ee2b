"""Files: the mgs-recording/1 format and run directories.

    recording    the mgs-recording/1 data model (docs/recording-format.md)
    reader       reading a recording (meta.json, the binary voltage extension)
    tables       the CSV tables and the rules of their time columns
    writer       writing recordings, atomically, CSV or binary voltage
    atomic       atomic files and directories, scratch space
    runs         a simulated run to a run directory (recording + summary.json + trace.npz)
"""

"""A signal that lands in a callback from C (as during a compile: LLVM calls back into numba's
object cache) still ends the run with one line: Python cannot raise out of a ctypes callback,
so the command line's hook sends the signal again (cli.signal_again)."""
import signal
import sys
import textwrap
import time
from pathlib import Path

import tomli_w

from case_data import valid
from test_faults import WAIT, start_child    # tests/interface is on sys.path (rootdir insertion)

# The solve spends its time in libc's qsort, whose comparisons are Python callbacks: a signal
# that arrives meanwhile is handled inside a callback. Left alone, the run would finish and
# write its output (the interrupt printed as "Exception ignored" and lost).
HELPER = textwrap.dedent("""
    import ctypes, sys
    from pathlib import Path
    import numpy as np, xarray as xr
    from dilaflow import api, cli
    marker = Path(sys.argv[1])
    libc = ctypes.CDLL(None)
    CMP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_double),
                           ctypes.POINTER(ctypes.c_double))

    def compare(a, b):
        return (a[0] > b[0]) - (a[0] < b[0])
    compare_c = CMP(compare)

    def solve(case, progress, checkpoint, restart):
        values = (ctypes.c_double * 5000)()
        marker.write_text("sorting")
        for k in range(400):
            for i in range(len(values)):
                values[i] = (i * 7919 + k) % 20011
            libc.qsort(values, len(values), ctypes.sizeof(ctypes.c_double), compare_c)
        times = case.numerics.times
        return xr.Dataset({"h_m": (("time", "x"), np.zeros((times.size, 3)))},
                          coords={"time": times, "x": np.arange(3.0)})

    api.solve = solve
    sys.exit(cli.main(sys.argv[2:]))
""")


def start(tmp_path, script, marker, case, out):
    """`script marker run case -o out -q` in a child process, once it has written marker."""
    return start_child(tmp_path, [script, marker, "run", case, "-o", out, "-q"], marker)


def test_a_signal_inside_a_c_callback_ends_the_run_with_one_line(tmp_path):
    sig = signal.SIGINT              # any of the stop signals: the same handler
    case = tmp_path / "case.toml"
    case.write_text(tomli_w.dumps(valid(0)))
    marker, out = tmp_path / "marker", tmp_path / "out.nc"
    proc = start(tmp_path, HELPER, marker, case, out)
    time.sleep(0.3)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=WAIT)
    assert proc.returncode == 128 + sig, err
    assert err == (f"error: interrupted ({signal.Signals(sig).name}); no output written, "
                   "an earlier output file is kept as it was\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml", "marker"]


# The command line's start: dilaflow.api (numpy, xarray, the solvers: ~3 s) is imported
# after the handlers are installed. The finder below makes that import slow and marks it.
SLOW_IMPORT = textwrap.dedent("""
    import importlib.abc, sys, time
    from pathlib import Path
    marker = Path(sys.argv[1])

    class Slow(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name == "dilaflow.api":
                marker.write_text("importing")
                time.sleep(30)
            return None

    sys.meta_path.insert(0, Slow())
    from dilaflow import cli
    sys.exit(cli.main(sys.argv[2:]))
""")


def test_a_signal_while_the_command_line_imports_the_solver_is_one_line(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text(tomli_w.dumps(valid(0)))
    marker = tmp_path / "marker"
    proc = start(tmp_path, SLOW_IMPORT, marker, case, tmp_path / "out.nc")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=WAIT)
    assert proc.returncode == 128 + signal.SIGINT, err
    assert err == ("error: interrupted (SIGINT); no output written, an earlier output file "
                   "is kept as it was\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml", "marker"]

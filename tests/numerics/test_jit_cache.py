"""The numba cache guard of dilaflow.jit: a kernel whose callee in another file changed is
recompiled (numba alone stamps a cached kernel with its own file's source only), and an
unchanged one still loads from the cache."""
import json
import os
import subprocess
import sys
import textwrap

from dilaflow.jit import COLD_OPT, LOCK_ENV, STAMPED, StampedLocator, sources_hash

# The child processes import dilaflow's modules without running dilaflow/__init__.py (which
# imports the API, xarray, scipy and matplotlib: ~3 s of CPU per process that these tests
# of jit.py do not need): dilaflow is registered as a bare package over its own folder.
BARE_PACKAGE = textwrap.dedent("""
    import importlib.util, sys, types
    _spec = importlib.util.find_spec("dilaflow")
    _pkg = types.ModuleType("dilaflow")
    _pkg.__path__, _pkg.__spec__ = list(_spec.submodule_search_locations), _spec
    sys.modules["dilaflow"] = _pkg
""")

RUNNER = BARE_PACKAGE + textwrap.dedent("""
    import json, sys
    from dilaflow.jit import StampedLocator, sources_hash
    root = sys.argv[1]
    StampedLocator.ROOT = __import__("pathlib").Path(root).resolve()
    StampedLocator.STAMP = sources_hash(root, ("a.py", "b.py"))
    sys.path.insert(0, root)
    import a
    y = a.f(1.0)
    print(json.dumps(dict(y=y, hits=sum(a.f.stats.cache_hits.values()),
                          misses=sum(a.f.stats.cache_misses.values()))))
""")


def _run(root):
    out = subprocess.run([sys.executable, "-c", RUNNER, str(root)], capture_output=True,
                         text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_kernel_recompiled_when_a_callee_in_another_file_changes(tmp_path):
    (tmp_path / "a.py").write_text("from dilaflow.jit import kernel\nfrom b import g\n\n\n"
                                   "@kernel\ndef f(x):\n    return g(x) + 1.0\n")
    b = tmp_path / "b.py"
    b.write_text("from dilaflow.jit import kernel\n\n\n@kernel\ndef g(x):\n"
                 "    return x * 2.0\n")
    first = _run(tmp_path)
    assert first == dict(y=3.0, hits=0, misses=1)
    second = _run(tmp_path)                       # unchanged: loaded, not compiled
    assert second == dict(y=3.0, hits=1, misses=0)
    b.write_text(b.read_text().replace("2.0", "3.0"))   # a.py itself unchanged
    third = _run(tmp_path)
    assert third == dict(y=4.0, hits=0, misses=1)


def test_sources_hash_follows_the_stamped_files_only(tmp_path):
    for part in ("numerics/x.py", "model/y.py", "jit.py", "model/params.py", "cli.py"):
        (tmp_path / part).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / part).write_text(f"# {part}\n")
    h0 = sources_hash(tmp_path)
    (tmp_path / "cli.py").write_text("# changed\n")
    assert sources_hash(tmp_path) == h0                 # not compiled code
    for part in ("numerics/x.py", "model/y.py", "model/params.py"):
        f = tmp_path / part
        f.write_text(f.read_text() + "# changed\n")
        h1 = sources_hash(tmp_path)
        assert h1 != h0, part
        h0 = h1
    (tmp_path / "numerics" / "new.py").write_text("")    # a new file counts too
    assert sources_hash(tmp_path) != h0


def test_package_kernels_are_stamped_with_the_package_hash():
    from dilaflow.numerics.sources import dilatancy as sd
    loc = StampedLocator.from_function(sd._root.py_func, sd.__file__)
    assert loc is not None and loc.get_source_stamp()[1] == sources_hash(StampedLocator.ROOT)
    assert StampedLocator.from_function(sd._root.py_func, subprocess.__file__) is None
    assert "numerics" in STAMPED and "model" in STAMPED


SERIAL = BARE_PACKAGE + textwrap.dedent("""
    import json, sys
    import numpy as np
    sys.path.insert(0, sys.argv[1])
    import c
    a = np.zeros((3, 5))
    c.outer(a, 2)
    c.outer_s(a, 3)
    print(json.dumps(dict(
        total=float(a.sum()),
        par=[bool(d.targetoptions.get("parallel")) for d in (c.fill, c.outer)],
        twin=[bool(d.targetoptions.get("parallel")) for d in (c.serial(c.fill), c.outer_s)],
        nrt=[c.serial(c.fill).targetoptions.get("_nrt", True),
             c.serial(c.alloc).targetoptions.get("_nrt", True)],
        same=c.serial(c.plain) is c.plain, memo=c.serial(c.outer) is c.outer_s,
        hits=sum(c.outer_s.stats.cache_hits.values()))))
""")


def test_serial_twin_of_a_parallel_call_tree(tmp_path):
    """jit.serial: the twin of a kernel that calls a parallel kernel runs the same code
    with every parallel callee replaced by its serial twin (same results), compiled
    without numba's reference counting where nothing in its tree allocates, cached on
    disk under its own name; a kernel with nothing parallel below is its own twin."""
    (tmp_path / "c.py").write_text(textwrap.dedent("""
        import numpy as np
        from numba import prange
        from dilaflow.jit import kernel, serial


        @kernel(parallel=True)
        def fill(a):
            for j in prange(a.shape[0]):
                for i in range(a.shape[1]):
                    a[j, i] += 1.0


        @kernel(parallel=True)
        def alloc(a):
            c = np.zeros(a.shape[0])
            for j in prange(a.shape[0]):
                c[j] = a[j, 0]
            return c.sum()


        @kernel
        def plain(x):
            return x + 1.0


        @kernel
        def outer(a, n):
            for _ in range(n):
                fill(a)
            return alloc(a)


        outer_s = serial(outer)
    """))
    first = json.loads(subprocess.run([sys.executable, "-c", SERIAL, str(tmp_path)],
                                      capture_output=True, text=True, check=True
                                      ).stdout.strip().splitlines()[-1])
    assert first["total"] == 5 * 15.0
    assert first["par"] == [True, False] and first["twin"] == [False, False]
    assert first["nrt"] == [False, True]          # alloc allocates: it keeps refcounts
    assert first["same"] and first["memo"] and first["hits"] == 0
    second = json.loads(subprocess.run([sys.executable, "-c", SERIAL, str(tmp_path)],
                                       capture_output=True, text=True, check=True
                                       ).stdout.strip().splitlines()[-1])
    assert second["hits"] == 1                      # the twin loads from the disk cache


ONE_ROW_RUN = BARE_PACKAGE + textwrap.dedent("""
    import json, sys
    import numpy as np
    sys.path.insert(0, sys.argv[1])
    import r
    a = np.ones((2, 1, 4))
    b = np.ones((2, 3, 4))
    row = r.outer_row(a)
    y_sigs = len(r.y_pass.signatures)             # the twin alone has run
    print(json.dumps(dict(row=row, y_sigs=y_sigs, whole=r.outer(b), plain=r.outer(a),
                          y_sigs_after=len(r.y_pass.signatures),
                          row_twin=r.outer_row is not r.outer,
                          name=r.outer_row.py_func.__name__)))
""")


def test_one_row_twin_prunes_the_y_passes(tmp_path):
    """jit.serial(..., one_row=True): in the twin ONE_ROW is True before typing, so the
    branch "if not ONE_ROW and ydim(U)" and the kernel it calls are never compiled (1D
    runs compile no y pass); the kernel itself keeps the branch."""
    (tmp_path / "r.py").write_text(textwrap.dedent("""
        from numba import prange
        from dilaflow.jit import kernel, serial
        from dilaflow.numerics.sources.cells import ONE_ROW, ydim


        @kernel(parallel=True)
        def x_pass(U):
            s = 0.0
            for j in prange(U.shape[1]):
                s += U[0, j, :].sum()
            return s


        @kernel
        def y_pass(U):
            return 100.0 * U[1].sum()


        @kernel
        def outer(U):
            s = x_pass(U)
            if not ONE_ROW and ydim(U):
                s += y_pass(U)
            return s


        outer_row = serial(outer, one_row=True)
    """))
    out = json.loads(subprocess.run([sys.executable, "-c", ONE_ROW_RUN, str(tmp_path)],
                                    capture_output=True, text=True, check=True
                                    ).stdout.strip().splitlines()[-1])
    assert out["row"] == 4.0 and out["plain"] == 4.0      # one row: no y pass either way
    assert out["whole"] == 12.0 + 1200.0                   # the kernel keeps its y pass
    assert out["y_sigs"] == 0 and out["y_sigs_after"] == 1   # only the kernel compiled it
    assert out["row_twin"] and out["name"] == "outer_row"


def test_flags_and_boxes_compile_one_signature():
    """cells.ON / OFF and cells.whole_box are typed bool and UniTuple(int64, 4), not
    literals: a kernel called with either flag value, or with the whole box and another
    box, compiles once (docs/performance.md, "First run")."""
    import numpy as np
    from numba import njit, types
    from dilaflow.numerics.sources.cells import OFF, ON, whole_box

    @njit
    def callee(box, flag):
        return box[1] + (1 if flag else 0)

    @njit
    def caller(A):
        b = whole_box(A)
        return callee(b, ON) + callee((b[0], b[1] - 1, b[2], b[3]), OFF)

    assert caller(np.zeros((1, 3, 4))) == 3 + 1 + 2
    assert callee.signatures == [(types.UniTuple(types.int64, 4), types.boolean)]


def test_sides_and_layout_rows_compile_one_signature():
    """line_layout.LEFT / RIGHT (the side of a line: coupling._boundary, _side_source)
    and the rows RS_* (line_solve._cross_shift) are typed bool and int64, not literals: the
    callee of both sides, or of both row sets, compiles once."""
    import numpy as np
    from numba import njit, types
    from dilaflow.numerics.sources.line_layout import (LEFT, RIGHT, RS_U, RS_U2, RS_V, RS_V2,
                                                       RS_XP, RS_XP2, S_U, S_U2, S_V, S_V2,
                                                       S_XP, S_XP2)

    @njit
    def callee(S, left, xp, sv, su):
        return S[xp, 0] + S[sv, 0] - S[su, 0] + (1.0 if left else 0.0)

    @njit
    def caller(S):
        return callee(S, LEFT, RS_XP, RS_V, RS_U) + callee(S, RIGHT, RS_XP2, RS_V2, RS_U2)

    S = np.arange(32.0)[:, None]
    assert caller(S) == (S_XP + S_V - S_U + 1.0) + (S_XP2 + S_V2 - S_U2)
    assert (RS_XP2, RS_V, RS_U2) == (S_XP2, S_V, S_U2)
    assert callee.signatures == [(types.Array(types.float64, 2, "C"), types.boolean)
                                 + (types.int64,) * 3]


PY_TWIN_RUN = textwrap.dedent("""
    import json, sys
    import numpy as np
    sys.path.insert(0, sys.argv[1])
    import p
    from numba.core.registry import CPUDispatcher
    a = np.arange(6.0).reshape(2, 3)
    twin = p.orchestrate_py(a, 2, False)
    rare_sigs = len(p.rare_pass.signatures)        # the twin alone has run
    print(json.dumps(dict(
        twin=twin, rare_sigs=rare_sigs, compiled=p.orchestrate(a.copy(), 2, False),
        dispatcher=isinstance(p.orchestrate_py, CPUDispatcher),
        pass_sigs=[str(t) for s in p.row_pass.signatures for t in s],
        twin_again=p.orchestrate_py(a, 2, True))))
""")


def test_python_twin_runs_the_orchestration_and_compiles_what_it_reaches(tmp_path):
    """jit.python_twin: the orchestration kernel run by Python (its inline helpers too),
    each other kernel through its dispatcher: the results of the compiled kernel, the
    kernels typed as from compiled code (int64 and bool globals, not literals), and a
    kernel on a branch the run does not take is not compiled."""
    (tmp_path / "p.py").write_text(textwrap.dedent("""
        import numpy as np
        from dilaflow.jit import kernel, python_twin

        ROW = np.int64(1)


        @kernel
        def row_pass(a, r, k, flag):
            return a[r].sum() * k + (1.0 if flag else 0.0)


        @kernel
        def rare_pass(a):
            return -1000.0


        @kernel(inline="always")
        def _box(a):
            return np.int64(0), a.shape[0]


        @kernel(inline="always")
        def orchestrate(a, k, rare):
            lo, hi = _box(a)
            s = 0.0
            for _ in range(lo, hi):
                s += row_pass(a, ROW, k, np.True_)
            if rare:
                s += rare_pass(a)
            return s


        orchestrate_py = python_twin(orchestrate)
    """))
    out = json.loads(subprocess.run([sys.executable, "-c", PY_TWIN_RUN, str(tmp_path)],
                                    capture_output=True, text=True, check=True
                                    ).stdout.strip().splitlines()[-1])
    assert out["twin"] == out["compiled"] == 2 * (12.0 * 2 + 1.0)
    assert not out["dispatcher"]                  # Python, not a compiled kernel
    assert out["rare_sigs"] == 0                  # not reached: not compiled
    assert out["pass_sigs"] == ["array(float64, 2d, C)", "int64", "int64", "bool"]
    assert out["twin_again"] == 2 * (12.0 * 2 + 1.0) - 1000.0


# the child of the cold-level tests: records the LLVM level of each module it optimises
LEVELS_RUN = BARE_PACKAGE + textwrap.dedent("""
    import json, sys
    import numpy as np
    from numba.core import codegen, config
    levels = {}
    _optimize = codegen.CPUCodeLibrary._optimize_final_module

    def record(self):
        levels.setdefault(self.name.split(".")[-1].split("$")[0], []).append(int(config.OPT))
        return _optimize(self)
    codegen.CPUCodeLibrary._optimize_final_module = record
    sys.path.insert(0, sys.argv[1])
    import c
    from dilaflow import jit
    x = np.arange(4.0)
""")
COLD_RUN = LEVELS_RUN + textwrap.dedent("""
    vals = [c.cold_outer(x), c.hot_outer(x), c.cold_alone(x), c.cold_alone_serial(x)]
    print(json.dumps(dict(vals=vals, levels=levels, base=int(jit.OptLevels().base),
                          cold=[jit.is_cold(getattr(c, n)) for n in
                                ("cold_outer", "hot_inner", "cold_inner", "hot_outer",
                                 "cold_alone", "cold_alone_serial")])))
""")


def test_cold_kernels_are_optimised_at_their_own_level(tmp_path):
    """@kernel(cold=True): the kernel's module is optimised at jit.COLD_OPT, every other
    kernel's at numba's level, whichever compiles first (a hot callee first compiled
    inside a cold kernel's typing, a cold callee inside a hot one's); a serial twin
    keeps its kernel's level; the results do not change."""
    (tmp_path / "c.py").write_text(textwrap.dedent("""
        from numba import prange
        from dilaflow.jit import kernel, serial


        @kernel
        def hot_inner(a):
            return a.sum() * 2.0


        @kernel(cold=True)
        def cold_inner(a):
            return a.sum() + 1.0


        @kernel(cold=True)
        def cold_outer(a):
            return hot_inner(a) + 3.0          # hot_inner compiles inside this one


        @kernel
        def hot_outer(a):
            return cold_inner(a) * 5.0         # cold_inner compiles inside this one


        @kernel(cold=True, parallel=True)
        def cold_alone(a):
            s = 0.0
            for i in prange(a.shape[0]):
                s += a[i]
            return s


        cold_alone_serial = serial(cold_alone)
    """))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("NUMBA_OPT", None)
    out = json.loads(subprocess.run([sys.executable, "-c", COLD_RUN, str(tmp_path)],
                                    capture_output=True, text=True, check=True, env=env
                                    ).stdout.strip().splitlines()[-1])
    assert out["vals"] == [15.0, 35.0, 6.0, 6.0]
    assert out["base"] == 3 and 0 <= COLD_OPT < 3
    lv = out["levels"]
    assert lv["cold_outer"] == [COLD_OPT] and lv["cold_inner"] == [COLD_OPT]
    assert lv["hot_inner"] == [3] and lv["hot_outer"] == [3]
    assert lv["cold_alone"] == lv["cold_alone_serial"] == [COLD_OPT]
    assert out["cold"] == [True, False, True, False, True, True]


COLD_CALLEES_RUN = LEVELS_RUN + textwrap.dedent("""
    vals = [c.hot_outer(x), c.outer_row(x)]
    print(json.dumps(dict(vals=vals, levels=levels,
                          cold=[jit.is_cold(getattr(c, n)) for n in
                                ("helper", "row", "hot_outer", "outer_row", "plain")])))
""")


def test_helpers_row_kernels_and_one_row_twins_are_compiled_cold(tmp_path):
    """The kernels whose own machine code never runs, since each caller's module holds
    their code and optimises it again at the caller's level, compile at jit.COLD_OPT:
    the forceinline helpers, the row kernels without refcounts (_nrt=False) and the
    one-row twins (jit.serial(..., one_row=True)); a plain kernel and the caller stay at
    numba's level, and the results do not change."""
    (tmp_path / "c.py").write_text(textwrap.dedent("""
        from numba import prange
        from dilaflow.jit import kernel, serial


        @kernel(forceinline=True)
        def helper(x):
            return 2.0 * x + 1.0


        @kernel(_nrt=False)
        def row(a, j):
            s = 0.0
            for i in range(a.shape[0]):
                s += helper(a[i]) * j
            return s


        @kernel
        def plain(a):
            return a[0] + 1.0


        @kernel(parallel=True)
        def outer(a):
            s = 0.0
            for j in prange(3):
                s += row(a, j)
            return s + plain(a)


        @kernel
        def hot_outer(a):
            return outer(a)


        outer_row = serial(outer, one_row=True)
    """))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("NUMBA_OPT", None)
    out = json.loads(subprocess.run([sys.executable, "-c", COLD_CALLEES_RUN, str(tmp_path)],
                                    capture_output=True, text=True, check=True, env=env
                                    ).stdout.strip().splitlines()[-1])
    # sum over j of j * sum(2 a_i + 1), a = 0, 1, 2, 3: 3 * 16, and plain: 1
    assert out["vals"] == [49.0, 49.0]
    lv = out["levels"]
    # row compiles for the prange index of outer and the range index of its twin
    assert set(lv["helper"]) == set(lv["row"]) == set(lv["outer_row"]) == {COLD_OPT}
    assert lv["hot_outer"] == [3] and lv["plain"] == [3] and 3 in lv["outer"]
    assert out["cold"] == [True, True, False, True, False]


LOCKED_RUN = BARE_PACKAGE + textwrap.dedent("""
    import json, sys
    sys.path.insert(0, sys.argv[1])
    import a
    print("ready", flush=True)
    y = a.f(1.0)
    print(json.dumps(dict(y=y, hits=sum(a.f.stats.cache_hits.values()),
                          misses=sum(a.f.stats.cache_misses.values()))), flush=True)
""")


def test_a_compile_under_the_lock_waits_and_loads_what_the_holder_compiled(tmp_path):
    """jit compile locks (LOCK_ENV): a process that reaches a kernel while another holds
    its lock waits, then loads the kernel from the cache instead of compiling it again.
    The test holds the lock, lets a process without locks compile and store the kernel,
    then releases it."""
    import fcntl
    (tmp_path / "a.py").write_text("from dilaflow.jit import kernel\n\n\n"
                                   "@kernel\ndef f(x):\n    return x * 2.0 + 1.0\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop(LOCK_ENV, None)
    probe = BARE_PACKAGE + "import sys; sys.path.insert(0, sys.argv[1]); import a\n" \
        "from dilaflow.jit import compile_lock_path; print(compile_lock_path(a.f))"
    lock = subprocess.run([sys.executable, "-c", probe, str(tmp_path)], env=env, text=True,
                          capture_output=True, check=True).stdout.strip().splitlines()[-1]
    os.makedirs(os.path.dirname(lock), exist_ok=True)
    with open(lock, "a") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        waiter = subprocess.Popen([sys.executable, "-c", LOCKED_RUN, str(tmp_path)],
                                  env=dict(env, **{LOCK_ENV: "1"}), text=True,
                                  stdout=subprocess.PIPE)
        assert waiter.stdout.readline().strip() == "ready"
        other = subprocess.run([sys.executable, "-c", RUNNER_PLAIN, str(tmp_path)], env=env,
                               capture_output=True, text=True, check=True).stdout
        assert json.loads(other.strip().splitlines()[-1]) == dict(y=3.0, hits=0, misses=1)
        fcntl.flock(held, fcntl.LOCK_UN)
    out, _ = waiter.communicate()
    assert waiter.returncode == 0
    assert json.loads(out.strip().splitlines()[-1]) == dict(y=3.0, hits=1, misses=0)


RUNNER_PLAIN = LOCKED_RUN.replace('print("ready", flush=True)\n', "")


PARALLEL_MODULE = textwrap.dedent("""
    import numpy as np
    from numba import prange
    from dilaflow.jit import kernel

    @kernel(parallel=True)
    def two_loops(a):
        out = np.zeros(a.shape[0])
        for j in prange(a.shape[0]):
            out[j] = 2.0 * a[j]
        for j in prange(a.shape[0]):
            out[j] += 1.0
        return out.sum()

    @kernel
    def plain(x):
        return x + 1.0

    @kernel(forceinline=True)
    def scalar_helper(x):
        return 2.0 * plain(x)

    @kernel
    def caller(x):
        return scalar_helper(x) + 1.0
""")


def _import_from(tmp_path, name, source):
    import importlib
    (tmp_path / f"{name}.py").write_text(source)
    sys.path.insert(0, str(tmp_path))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(tmp_path))


def test_parallel_kernels_convert_their_prange_loops_only(tmp_path):
    """@kernel(parallel=True) is jit.PARALLEL: numba's prange conversion without its other
    parfor passes (np.zeros and .sum() stay serial calls) and without fusing adjacent
    prange loops; every parallel kernel of dilaflow takes it (docs/performance.md, "First
    run")."""
    import numpy as np
    from numba.core.registry import CPUDispatcher
    import dilaflow.numerics.reductions, dilaflow.numerics.ghosts            # noqa: E401
    import dilaflow.numerics.sources.step, dilaflow.numerics.transport.boxes  # noqa: E401
    from dilaflow import jit

    m = _import_from(tmp_path, "par_mod", PARALLEL_MODULE)
    a = np.arange(5.0)
    assert m.two_loops(a) == 2.0 * a.sum() + 5.0
    diag = m.two_loops.overloads[m.two_loops.signatures[0]].metadata["parfor_diagnostics"]
    assert len(diag.initial_parfors) == 2            # the two prange loops, no np.zeros, .sum()
    assert not diag.fusion_enabled and not any(diag.fusion_info.values())   # nothing fused
    opts = jit.PARALLEL
    assert opts.prange and not (opts.fusion or opts.numpy or opts.setitem or opts.stencil
                                or opts.reduction or opts.inplace_binop or opts.comprehension)
    kernels = [v for mod in list(sys.modules.values())
               if getattr(mod, "__name__", "").startswith("dilaflow.numerics")
               for v in vars(mod).values() if isinstance(v, CPUDispatcher)]
    parallel = [k for k in kernels if k.targetoptions.get("parallel")]
    assert len(parallel) > 20
    assert all(k.targetoptions["parallel"] is jit.PARALLEL for k in parallel)


def test_forceinline_is_not_inherited_by_the_callees(tmp_path):
    """A kernel compiled inside the compile of a forceinline kernel (@kernel(forceinline=True),
    LLVM's alwaysinline) stays a plain one: numba would let it inherit the flag where the
    kernel does not set it, so jit.OPTIONS sets forceinline=False."""
    m = _import_from(tmp_path, "inl_mod", PARALLEL_MODULE)
    assert m.caller(1.0) == 5.0

    def inline_flag(d):
        return d.overloads[d.signatures[0]].fndesc.inline

    assert inline_flag(m.scalar_helper) and not inline_flag(m.plain)
    assert not inline_flag(m.caller)


def test_compile_for_compiles_the_call_signature_without_running(tmp_path):
    """jit.compile_for: the kernel gets the signature a call with those arguments gives
    (small arrays stand for large ones of the same type), and it does not run: a later
    call with the run's arrays adds no signature (solvers/warm2d.py)."""
    import numpy as np
    from numba import types
    from dilaflow.jit import compile_for
    m = _import_from(tmp_path, "compile_for_mod", textwrap.dedent("""
        from dilaflow.jit import kernel

        @kernel
        def mark(a, box, x, flag):
            a[box[0], box[1]] += x if flag else -x
            return a.sum()
    """))
    small = np.zeros((2, 2))
    compile_for(m.mark, small, (0, 1), 1.0, False)
    assert not small.any()                                    # not run
    assert m.mark.signatures == [(types.Array(types.float64, 2, "C"),
                                  types.UniTuple(types.int64, 2), types.float64,
                                  types.boolean)]
    big = np.zeros((50, 40))
    assert m.mark(big, (np.int64(3), 4), np.float64(2.0), True) == 2.0
    assert len(m.mark.signatures) == 1

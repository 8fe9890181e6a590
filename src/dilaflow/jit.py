"""The one numba decorator of the project: every compiled function is ``@kernel`` (or
``@kernel(option=...)``), a module-level ``numba.njit`` with

- ``cache=True``: compiled once per machine into __pycache__ (module-level functions
  only, never ones built inside a factory);
- ``error_model="numpy"``: a float division by zero gives inf or nan as in numpy (which
  the finiteness checks report) instead of a tested divisor per division that raises
  ZeroDivisionError and blocks vectorisation; no result changes where no divisor is zero
  (docs/performance.md, "Rules of speed");
- ``forceinline=False``: a kernel compiled inside the compile of a ``forceinline=True``
  one would otherwise inherit that flag.

Further options (``inline``, ``forceinline``, ``_nrt``) pass through unchanged;
``parallel=True`` is :data:`PARALLEL` (the ``prange`` conversion only). ``cold=True``,
and every kernel that only compiled code calls (the ``forceinline=True`` helpers, the
``_nrt=False`` row and line kernels, the one-row twins), compiles at LLVM level COLD_OPT:
its own module never runs, since each caller links and optimises its code again at the
caller's level (:class:`OptLevels`; docs/performance.md, "First run").

Compile locks (``_locked``, ``compile_locks``): a first 2D run and its helper process;
``make warm``.

Stale caches: numba stamps a cached kernel with the source of its own file only, so a
kernel whose callee in another file changed would load its old machine code. Every
kernel of dilaflow is stamped with the hash of all the sources compiled code can come
from (``STAMPED``) by :class:`StampedLocator`, first in numba's list of cache locators
(it keeps the place numba would choose). Where NUMBA_CACHE_LOCATOR_CLASSES is set, numba
uses that list and this guard is off.
"""
import contextlib
import hashlib
import os
import types
from pathlib import Path

try:
    import fcntl
except ImportError:                      # not POSIX: no compile locks (jit._locked)
    fcntl = None

from numba import njit
from numba.core import caching, config, event
from numba.core.cpu_options import ParallelOptions
from numba.core.registry import CPUDispatcher

OPTIONS = dict(cache=True, error_model="numpy", forceinline=False)
_IMPL = getattr(caching, "CacheImpl", None) or caching._CacheImpl     # older numba: _CacheImpl
PACKAGE = Path(__file__).resolve().parent
STAMPED = ("numerics", "model", "jit.py", "solvers/solver0d.py")


def sources_hash(root, parts=STAMPED):
    """sha256 (hex) of the .py files of the parts of root (folders recursively), each
    with its path relative to root, in sorted order."""
    root = Path(root)
    files = []
    for part in parts:
        p = root / part
        files += sorted(p.rglob("*.py")) if p.is_dir() else [p] if p.exists() else []
    h = hashlib.sha256()
    for f in files:
        h.update(f.relative_to(root).as_posix().encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return h.hexdigest()


class StampedLocator(caching._CacheLocator):
    """numba cache locator for the files under ROOT: the locator numba would pick
    otherwise, with STAMP (sources_hash of ROOT) added to its source stamp."""

    ROOT = PACKAGE
    STAMP = sources_hash(PACKAGE)

    def __init__(self, inner):
        self._inner = inner
        self._py_file = getattr(inner, "_py_file", None)   # numba's warnings read it

    def ensure_cache_path(self):
        self._inner.ensure_cache_path()

    def get_cache_path(self):
        return self._inner.get_cache_path()

    def get_source_stamp(self):
        return (self._inner.get_source_stamp(), self.STAMP)

    def get_disambiguator(self):
        return self._inner.get_disambiguator()

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            Path(py_file).resolve().relative_to(cls.ROOT)
        except (ValueError, OSError):
            return None
        for other in _IMPL._locator_classes:
            if other is not cls:
                inner = other.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner)
        return None


if StampedLocator not in _IMPL._locator_classes:
    _IMPL._locator_classes.insert(0, StampedLocator)


COLD_OPT = 1          # LLVM level of the cold kernels (docs/performance.md, "First run")
_COLD = set()         # the dispatchers of the cold kernels and of their twins


class OptLevels(event.Listener):
    """Sets numba.config.OPT for the compile of each dispatcher ("numba:compile" events,
    nested for the callees a kernel's typing compiles): COLD_OPT for a cold kernel, the
    level numba read from NUMBA_OPT for every other, and the caller's level back at the
    end. numba's pass builders read config.OPT when a module is optimised (the function
    passes of a kernel's own module and the module passes over it with its callees
    linked in); the machine code keeps the level of numba's target machine."""

    def __init__(self):
        self.base = config.OPT
        self.saved = []

    def level(self, dispatcher):
        if dispatcher in _COLD:
            return config._OptLevel(min(COLD_OPT, int(self.base)))
        return self.base

    def on_start(self, ev):
        self.saved.append(config.OPT)
        config.OPT = self.level(ev.data["dispatcher"])

    def on_end(self, ev):
        config.OPT = self.saved.pop()


event.register("numba:compile", OptLevels())


LOCK_ENV = "DILAFLOW_COMPILE_LOCKS"   # "1": compile under the kernels' file locks


def compile_lock_path(dispatcher):
    """The lock file of a kernel's compiles: beside its numba cache index (None where the
    kernel has no cache file)."""
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    index = getattr(cache_file, "_index_path", None)
    return None if index is None else index + ".lock"


def _locked(dispatcher):
    """dispatcher, whose compiles (numba's Dispatcher.compile: the cache look-up, the
    compile and the cache write of one signature) run under an exclusive lock of its
    file compile_lock_path (fcntl.flock) where LOCK_ENV is "1". Processes that compile
    the same kernels at once (a first run and its helper, solvers/warm2d.py) then compile
    each signature once: the second one waits and loads it from the cache, and no two
    write a kernel's cache index at once (its entries are numbered by position: two
    writers of different signatures would give one file two meanings). A compile nested
    in another (a callee typed by its caller) takes its own lock; the call graph has no
    cycles, so the locks cannot deadlock."""
    if not isinstance(dispatcher, CPUDispatcher):      # NUMBA_DISABLE_JIT: a function
        return dispatcher
    compile_one = dispatcher.compile

    def compile(sig):
        if os.environ.get(LOCK_ENV) != "1" or fcntl is None:
            return compile_one(sig)
        path = compile_lock_path(dispatcher)
        if path is None:
            return compile_one(sig)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "a") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            try:
                return compile_one(sig)
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)

    dispatcher.compile = compile
    return dispatcher


def compile_for(dispatcher, *args):
    """Compile the kernel for the numba types of args, as a call with them would (the
    same signature, under its compile lock), without running it: a first 2D run and its
    helper compile some kernels so before they reach them (solvers/warm2d.py). A
    signature depends on the types only, so small arrays of the right dtype and number
    of dimensions stand for the run's."""
    if isinstance(dispatcher, CPUDispatcher):
        dispatcher.compile(tuple(dispatcher.typeof_pyval(a) for a in args))


@contextlib.contextmanager
def compile_locks():
    """Compiles in this process (and in the processes it starts) take the kernels' file
    locks while the context lasts."""
    old = os.environ.get(LOCK_ENV)
    os.environ[LOCK_ENV] = "1"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(LOCK_ENV, None)
        else:
            os.environ[LOCK_ENV] = old


# ``parallel=True`` of a kernel: numba's parfor conversions reduced to the ``prange`` loops
# the kernels are written with (its other passes, array expressions, numpy calls, fusion,
# ..., cost compile time and find nothing: docs/performance.md, "First run"). A reduction
# in a ``prange`` loop (``s += x``) stays; "reduction" is functools.reduce only.
PARALLEL = ParallelOptions(dict(prange=True, fusion=False, comprehension=False,
                                inplace_binop=False, setitem=False, numpy=False,
                                reduction=False, stencil=False))


def kernel(fn=None, *, cold=False, **options):
    """``@kernel`` or ``@kernel(**options)`` (module doc)."""
    if fn is None:
        return lambda f: kernel(f, cold=cold, **options)
    if options.get("parallel") is True:
        options["parallel"] = PARALLEL
    dispatcher = _locked(njit(**{**OPTIONS, **options})(fn))
    if cold or options.get("forceinline") or options.get("_nrt") is False:
        _COLD.add(dispatcher)
    return dispatcher


def is_cold(dispatcher):
    """Whether the kernel (or twin) is compiled at COLD_OPT."""
    return dispatcher in _COLD


_TWINS = {}
_ALLOCATING = frozenset(("zeros", "empty", "full", "ones", "copy", "zeros_like", "empty_like",
                         "full_like", "array", "arange", "concatenate", "reshape"))


def _allocates(f, seen=None):
    """Whether f or a kernel it calls may allocate (an array constructor or .copy by name):
    the others can run without numba's reference counting (numerics/__init__.py)."""
    seen = set() if seen is None else seen
    if f in seen:
        return False
    seen.add(f)
    for name in f.__code__.co_names:
        if name in _ALLOCATING:
            return True
        callee = f.__globals__.get(name)
        if isinstance(callee, CPUDispatcher) and _allocates(callee.py_func, seen):
            return True
    return False


def clone(f, glob, suffix=""):
    """f's code as a module-level function of its own with globals glob, named
    f.__name__ + suffix (the twins below and numerics/splitting.bind)."""
    twin = types.FunctionType(f.__code__, glob, f.__name__ + suffix, f.__defaults__,
                              f.__closure__)
    twin.__qualname__ = f.__qualname__ + suffix
    twin.__module__, twin.__doc__ = f.__module__, f.__doc__
    return twin


def python_callees(f, glob):
    """glob with the ``inline="always"`` kernels that f calls by their Python twins."""
    for name in f.__code__.co_names:
        callee = glob.get(name)
        if isinstance(callee, CPUDispatcher) and callee.targetoptions.get("inline") == "always":
            glob[name] = python_twin(callee)
    return glob


def serial(dispatcher, one_row=False):
    """The serial twin of a kernel (docs/architecture.md, "One source step, one
    transport, one set of reductions for both dimensions"): the same source compiled
    without ``parallel``, its callees replaced by their serial twins; the kernel itself
    where nothing in its call tree is parallel. A twin is a module-level function of its
    own name (``NAME_serial``, cached on disk) that sees the globals of the kernel's
    module as they are when it is made: make it after the last kernel of that module.
    one_row: the twin runs on one row of cells only; in its tree the global ``ONE_ROW``
    is True (``NAME_row``), and it is compiled at COLD_OPT (module doc)."""
    key = (dispatcher, one_row)
    if key in _TWINS:
        return _TWINS[key]
    f = dispatcher.py_func
    glob = dict(f.__globals__)
    changed = False
    for name in f.__code__.co_names:
        callee = glob.get(name)
        if isinstance(callee, CPUDispatcher):
            twin = serial(callee, one_row)
            if twin is not callee:
                glob[name], changed = twin, True
    if one_row and "ONE_ROW" in f.__code__.co_names:
        glob["ONE_ROW"], changed = True, True
    opts = dict(dispatcher.targetoptions)
    if not opts.pop("parallel", False) and not changed:
        _TWINS[key] = dispatcher
        return dispatcher
    opts.pop("nopython", None)
    if not _allocates(f):
        opts["_nrt"] = False          # no refcounts: ~5 ns per array argument of a helper
    suffix = "_row" if one_row else "_serial"
    twin = _locked(njit(cache=True, **opts)(clone(f, glob, suffix)))
    if dispatcher in _COLD or one_row:
        _COLD.add(twin)
    _TWINS[key] = twin
    return twin


_PY_TWINS = {}


def python_twin(dispatcher):
    """The source of an orchestration kernel run by the Python interpreter: its
    ``inline="always"`` callees by their own Python twins, every other kernel through its
    dispatcher, compiled at its first call (step.source_step2d; docs/performance.md,
    "First run"). The kernels get the argument types they get in compiled
    code (int64, bool, tuples of int64) and so the same results."""
    if dispatcher in _PY_TWINS:
        return _PY_TWINS[dispatcher]
    f = dispatcher.py_func
    twin = clone(f, python_callees(f, dict(f.__globals__)))
    _PY_TWINS[dispatcher] = twin
    return twin

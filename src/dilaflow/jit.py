"""The one numba decorator of the project: every compiled function is ``@kernel`` (or
``@kernel(option=...)``), a module-level ``numba.njit`` with

- ``cache=True``: compiled once per machine into __pycache__ (it works only for functions
  defined at module level, never for ones built inside a factory);
- ``error_model="numpy"``: a float division by zero gives inf or nan as in numpy (which
  the solvers' finiteness checks then report), where numba's default ("python") tests
  every divisor and raises ZeroDivisionError. The test is a compare and a branch per
  division, and it keeps LLVM from vectorising a loop; no result changes where no divisor
  is zero (docs/numerics2d.md §5; the 2D full-model step is ~9 % faster with it,
  docs/performance.md).

Further options (``parallel``, ``inline``, ``_nrt``) pass through unchanged
(numerics/__init__.py for when to use them).

Stale caches. numba stamps a cached kernel with the source of the file that defines it
only, so a kernel whose callee in another file has changed (a ``git pull``, an edit)
would load its old machine code. Every kernel of dilaflow is therefore stamped with the
hash of all the sources compiled code can come from (``STAMPED``: numerics/, model/,
this file, model/params.py, solvers/solver0d.py): :class:`StampedLocator`, put first in numba's list of
cache locators, applies to the files under the package and keeps the place numba would
choose (__pycache__, or NUMBA_CACHE_DIR, or the user-wide cache), adding that hash to
the stamp. A change to any of those files recompiles every kernel once (~2 minutes).
Where NUMBA_CACHE_LOCATOR_CLASSES is set, numba uses that list and this guard is off.
"""
import hashlib
from pathlib import Path

from numba import njit
from numba.core import caching

OPTIONS = dict(cache=True, error_model="numpy")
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


def kernel(fn=None, **options):
    """``@kernel`` or ``@kernel(**options)``: numba.njit with OPTIONS and these options."""
    if fn is None:
        return njit(**OPTIONS, **options)
    return njit(**OPTIONS, **options)(fn)

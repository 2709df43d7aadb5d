"""Numba's on-disk cache, kept fresh for code compiled from more than one file.

Numba stamps a cached function with its own source file only. A kernel compiles in the jitted
functions it calls from other modules and the module-level constants it reads from them, so a
change to physics/two_shock.py alone leaves core/hydro.py's cached kernels running the old
solver. An upgrade by `pip install .` over an older gsph leaves the caches beside the package
(pip does not know them) and Numba 0.68 stamps by content, so the stale code would be
reused after every upgrade that leaves a caller's file unchanged (tests/test_jit_cache.py
shows it on a two-file package).

Here a function of the package, or of any file that imports it (tools, a user's own script),
is stamped with the hash of its file and of every module of the package that the file
imports, directly or through other modules: any change to what it was compiled from
recompiles it, and a change elsewhere (the command line, the outputs) does not. Imports are
read from the source text, function bodies included, so the set errs on the side of too many
files. Each file is read again when its size or mtime changes, so an edit within a process
(a reload) shows too. The cache's locations are Numba's own (NUMBA_CACHE_DIR, else
__pycache__ beside the source, else the user's cache directory). Not covered: functions
decorated before the package is first imported, notebook cells (Numba's own locator stamps
a cell by its text), and NUMBA_CACHE_LOCATOR_CLASSES, which overrides all of this.
"""

import hashlib
import os
import re
from functools import cache

from numba.core import caching

# `from X import names` (names parenthesised over several lines, or to the end of the line)
# and `import X, Y as Z`, in a text without comments, continuations or `;` (_statements).
_FROM_IMPORT = re.compile(r"^[ \t]*from[ \t]+(\.*[\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)", re.MULTILINE)
_IMPORT = re.compile(r"^[ \t]*import[ \t]+([^\n]*)", re.MULTILINE)

_roots: list[str] = []  # package directories whose functions are stamped here


def _base(name: str):
    """Numba's locator class `name` (named with a leading underscore up to 0.61)."""
    return getattr(caching, name, None) or getattr(caching, "_" + name)


def _stat_key(path: str) -> tuple[int, int]:
    st = os.stat(path)
    return st.st_mtime_ns, st.st_size


def _module_file(root: str, dotted: str) -> str | None:
    """The file of module `dotted` (its first part is the package of root), or None."""
    parts = dotted.split(".")
    if parts[0] != os.path.basename(root):
        return None
    path = os.path.join(os.path.dirname(root), *parts)
    for candidate in (path + ".py", os.path.join(path, "__init__.py")):
        if os.path.isfile(candidate):
            return candidate
    return None


def _package_of(root: str, path: str) -> str:
    """The dotted package a file inside root belongs to (for its relative imports)."""
    rel = os.path.relpath(os.path.dirname(path), os.path.dirname(root))
    return ".".join(rel.split(os.sep))


def _statements(text: str) -> str:
    """The source with its comments cut, its continuation lines joined and each `;` a line
    break: one simple statement a line, as the import patterns read them. (A ';' in a string
    only splits it, which can add a file; a '#' in a string cuts the rest of its line, so an
    import after such a string on the same line is the one form missed.)"""
    text = re.sub(r"#[^\n]*", "", text)
    return text.replace("\\\n", " ").replace(";", "\n")


def imported_files(root: str, path: str) -> frozenset[str]:
    """The files of root's package that the source at path imports by name: the module of
    each import, and each name imported from it that is a submodule. The __init__ of a
    package on the way runs at the import, but compiled code can reach only what the file
    names, so it counts only when the package itself is imported."""
    return _imported_files(root, path, *_stat_key(path))


@cache
def _imported_files(root: str, path: str, mtime_ns: int, size: int) -> frozenset[str]:
    with open(path, encoding="utf-8", errors="replace") as f:
        text = _statements(f.read())
    inside = _within(root, path)
    names = []
    for module, imported in _FROM_IMPORT.findall(text):
        if module.startswith("."):
            if not inside:
                continue
            dots = len(module) - len(module.lstrip("."))
            package = _package_of(root, path).split(".")
            module = ".".join(package[:len(package) - (dots - 1)] + ([module[dots:]] if module[dots:] else []))
        names.append(module)
        for name in imported.strip().strip("()").split(","):
            name = name.split(" as ")[0].strip()
            if name:
                names.append(module + "." + name)  # a submodule, if it is one
    for imported in _IMPORT.findall(text):
        for name in imported.split(","):
            names.append(name.split(" as ")[0].strip())
    files = (_module_file(root, dotted) for dotted in names)
    return frozenset(os.path.abspath(f) for f in files if f is not None)


def _within(root: str, path: str) -> bool:
    return os.path.abspath(path).startswith(root + os.sep)


def dependencies(root: str, path: str) -> list[str]:
    """path and every file of root's package it imports, directly or through others, sorted."""
    seen = {os.path.abspath(path)}
    todo = list(seen)
    while todo:
        for found in imported_files(root, todo.pop()):
            if found not in seen:
                seen.add(found)
                todo.append(found)
    return sorted(seen)


_stamps: dict = {}  # (roots, path): (its files, their stat keys, the stamp)


def source_stamp(roots: tuple[str, ...], path: str) -> str:
    """The hash of path and of the files of each package of roots it depends on
    (dependencies), each named by its path. Kept while none of those files changes (a module's
    functions are decorated one after another, and each asks)."""
    key = (roots, os.path.abspath(path))
    held = _stamps.get(key)
    if held is not None:
        files, stats, stamp = held
        try:
            if [_stat_key(f) for f in files] == stats:
                return stamp
        except OSError:
            pass
    files = sorted({dep for root in roots for dep in dependencies(root, path)})
    stats = [_stat_key(f) for f in files]
    h = hashlib.sha256()
    for f, st in zip(files, stats):
        h.update(_name(roots, f).encode() + b"\0")
        h.update(_file_digest_at(f, *st))
    stamp = h.hexdigest()
    _stamps[key] = (files, stats, stamp)
    return stamp


def _name(roots: tuple[str, ...], path: str) -> str:
    """A file's path within its package (the stamp survives a move of the package), else as it is."""
    for root in roots:
        if _within(root, path):
            return os.path.relpath(path, os.path.dirname(root))
    return os.path.abspath(path)


def package_digest(root: str) -> str:
    """The hash of every Python file of the package at root, each named by its path in it:
    which code ran, where every revision carries the same version number. Hidden files (an
    editor's lock files) and links are left out; a file that cannot be read counts by name."""
    h = hashlib.sha256()
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__" and not d.startswith("."))
        for name in sorted(filenames):
            path = os.path.join(dirpath, name)
            if not name.endswith(".py") or name.startswith(".") or os.path.islink(path):
                continue
            h.update(os.path.relpath(path, os.path.dirname(root)).encode() + b"\0")
            try:
                h.update(_file_digest(path))
            except OSError:
                h.update(b"unreadable")
    return h.hexdigest()


def _file_digest(path: str) -> bytes:
    """sha256 of a file's bytes, read again when its stat changes."""
    return _file_digest_at(path, *_stat_key(path))


@cache
def _file_digest_at(path: str, mtime_ns: int, size: int) -> bytes:
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).digest()


def _roots_for(py_file: str) -> tuple[str, ...]:
    """The registered packages that py_file belongs to or imports."""
    if not os.path.isfile(py_file):
        return ()
    return tuple(root for root in _roots if _within(root, py_file) or imported_files(root, py_file))


class _DependentSources:
    """Locator mixin: Numba's locator, with the stamp of source_stamp."""

    _roots: tuple[str, ...]

    def get_source_stamp(self):
        return source_stamp(self._roots, self._py_file)

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            roots = _roots_for(py_file)
        except (OSError, ValueError):  # a source that cannot be read: Numba's own locators
            return None
        if not roots:
            return None  # Numba's own locators take it
        locator = super().from_function(py_func, py_file)
        if locator is not None:
            locator._roots = roots
        return locator


class UserProvidedDependentLocator(_DependentSources, _base("UserProvidedCacheLocator")):
    """NUMBA_CACHE_DIR, when set."""


class InTreeDependentLocator(_DependentSources, _base("InTreeCacheLocator")):
    """__pycache__ beside the source, when writable."""


class UserWideDependentLocator(_DependentSources, _base("UserWideCacheLocator")):
    """The user's cache directory."""


_LOCATORS = [UserProvidedDependentLocator, InTreeDependentLocator, UserWideDependentLocator]


def install(root: str) -> None:
    """Stamp the cached functions of the package at root, and of the files that import it, by
    their dependencies (before any of them is compiled or loaded: at the package's import)."""
    root = os.path.abspath(root)
    if root not in _roots:
        _roots.append(root)
    classes = caching.CacheImpl._locator_classes
    if classes[:len(_LOCATORS)] != _LOCATORS:
        classes[:0] = _LOCATORS

"""Numba's on-disk cache against code compiled from several files (gsph_cli.jit_cache).

Numba stamps a cached function with its own file: a kernel that inlines a callee from another
module keeps the old callee's machine code after only the callee's file changed. These tests
make that happen on a two-file package, and show that the package's stamp (every module a
file imports) recompiles what changed and only that."""

import os
import subprocess
import sys
import textwrap

import pytest

import gsph_cli
from gsph_cli import jit_cache
from gsph_cli.core import hydro

ROOT = os.path.dirname(os.path.abspath(gsph_cli.__file__))

# pkgstale.a.f calls pkgstale.b.g and reads its constant; pkgstale.c is imported by no one.
FILES = {
    "__init__.py": "",
    "a.py": """
        from numba import njit
        from pkgstale.b import g, SCALE
        @njit(cache=True)
        def f():
            return g() * SCALE
    """,
    "b.py": """
        from numba import njit
        SCALE = 10
        @njit(cache=True)
        def g():
            return 1
    """,
    "c.py": "X = 1\n",
}

RUN = """
import sys
if sys.argv[1] == "stamped":
    from gsph_cli.jit_cache import install
    install(sys.argv[2])
from pkgstale.a import f
print(f(), f.stats.cache_hits and 'hit' or 'miss')
"""


def _package(tmp_path):
    pkg = tmp_path / "pkgstale"
    pkg.mkdir()
    for name, text in FILES.items():
        (pkg / name).write_text(textwrap.dedent(text))
    return pkg


def _f(tmp_path, pkg, mode):
    """f() in a new process, and whether its code came from the cache."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}  # __pycache__ beside
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, "-c", RUN, mode, str(pkg)], cwd=tmp_path, env=env,
                         capture_output=True, text=True, check=True).stdout.split()
    return int(out[0]), out[1]


def _edit(pkg, name, old, new):
    path = pkg / name
    path.write_text(path.read_text().replace(old, new))


def test_numba_alone_keeps_a_changed_callee_stale(tmp_path):
    """The hazard itself: without the stamp, f runs the old g after g's file changed. (If a
    Numba release follows callees itself, this fails, and jit_cache can go.)"""
    pkg = _package(tmp_path)
    assert _f(tmp_path, pkg, "plain") == (10, "miss")
    _edit(pkg, "b.py", "return 1", "return 2")
    assert _f(tmp_path, pkg, "plain") == (10, "hit")  # stale: the new g gives 20


def test_the_stamp_recompiles_what_a_file_imports_and_only_that(tmp_path):
    pkg = _package(tmp_path)
    assert _f(tmp_path, pkg, "stamped") == (10, "miss")
    assert _f(tmp_path, pkg, "stamped") == (10, "hit")
    _edit(pkg, "b.py", "return 1", "return 2")  # the callee
    assert _f(tmp_path, pkg, "stamped") == (20, "miss")
    _edit(pkg, "b.py", "SCALE = 10", "SCALE = 100")  # a constant compiled in
    assert _f(tmp_path, pkg, "stamped") == (200, "miss")
    _edit(pkg, "c.py", "X = 1", "X = 2")  # a module f does not import
    assert _f(tmp_path, pkg, "stamped") == (200, "hit")


def test_imports_are_read_in_every_form(tmp_path):
    pkg = tmp_path / "pk"
    (pkg / "sub").mkdir(parents=True)
    for name in ("__init__.py", "one.py", "two.py", "three.py", "four.py", "five.py", "sub/__init__.py",
                 "sub/six.py", "sub/seven.py", "unused.py", "eight.py", "nine.py", "ten.py"):
        (pkg / name).write_text("")
    (pkg / "sub" / "main.py").write_text(textwrap.dedent("""
        import os, pk.one as first
        from pk import (two,  # a comment, with a comma (and a bracket)
                        ten)
        x = 1; from pk.eight import w
        from pk import unknown, \\
            nine
        from pk import three
        from . import six
        from .seven import x
        from ..four import y
        from numpy import zeros
        def later():
            from pk.five import z
    """))
    root = os.path.abspath(pkg)
    found = jit_cache.imported_files(root, os.path.abspath(pkg / "sub" / "main.py"))
    names = sorted(os.path.relpath(f, root) for f in found)
    assert names == ["__init__.py", "eight.py", "five.py", "four.py", "nine.py", "one.py", "sub/__init__.py",
                     "sub/seven.py", "sub/six.py", "ten.py", "three.py", "two.py"]


def test_the_kernels_are_stamped_with_the_physics_they_compile_in():
    locator = hydro.godunov_rates._cache._impl.locator
    assert isinstance(locator, jit_cache._DependentSources)
    deps = {os.path.relpath(f, ROOT) for f in jit_cache.dependencies(ROOT, hydro.__file__)}
    # the solvers it inlines, the geometry columns it reads, the EOS rows it dispatches on
    assert {"core/hydro.py", "physics/two_shock.py", "physics/riemann.py", "core/neighbours.py",
            "physics/eos.py", "materials/tillotson.py"} <= deps
    assert not deps & {"cli.py", "output/series.py", "runner/simulation.py", "deck/validate.py"}
    assert locator.get_source_stamp() == jit_cache.source_stamp((ROOT,), os.path.abspath(hydro.__file__))


def test_every_cached_kernel_of_the_package_is_stamped_by_its_imports():
    from numba.core.registry import CPUDispatcher

    import gsph_cli.cli  # noqa: F401  (the modules a run loads)
    import gsph_cli.core.avsph  # noqa: F401
    import gsph_cli.core.gsph  # noqa: F401
    import gsph_cli.core.tlsph  # noqa: F401

    kernels = [f for name, m in list(sys.modules.items()) if name.startswith("gsph_cli")
               for f in vars(m).values() if isinstance(f, CPUDispatcher) and f._cache is not None
               and type(f._cache).__name__ != "NullCache"]
    assert len(kernels) > 100
    assert all(isinstance(f._cache._impl.locator, jit_cache._DependentSources) for f in kernels)


@pytest.mark.parametrize("imports", [True, False])
def test_files_outside_the_package_are_stamped_when_they_import_it(tmp_path, imports):
    script = tmp_path / "study.py"
    script.write_text("from gsph_cli.physics.two_shock import two_shock\n" if imports else "import numpy\n")
    assert jit_cache._roots_for(str(script)) == ((ROOT,) if imports else ())


def test_the_package_digest_follows_its_python_sources_only(tmp_path):
    pkg = _package(tmp_path)
    root = str(pkg)
    first = jit_cache.package_digest(root)
    (pkg / "__pycache__").mkdir()
    (pkg / "__pycache__" / "a.f-3.py311.nbi").write_bytes(b"cache")
    (pkg / "notes.txt").write_text("not code")
    assert jit_cache.package_digest(root) == first
    _edit(pkg, "c.py", "X = 1", "X = 22")  # read again: its size changed
    edited = jit_cache.package_digest(root)
    (pkg / "d.py").write_text("")
    assert len({first, edited, jit_cache.package_digest(root)}) == 3


def test_an_edit_within_the_process_gives_a_new_stamp(tmp_path):
    """A reload after an edit (a notebook's autoreload) must not load the old file's code."""
    pkg = _package(tmp_path)
    root, a = str(pkg), str(pkg / "a.py")
    before = jit_cache.source_stamp((root,), a)
    _edit(pkg, "b.py", "SCALE = 10", "SCALE = 100")
    assert jit_cache.source_stamp((root,), a) != before


def test_a_file_importing_two_registered_packages_is_stamped_by_both(tmp_path, monkeypatch):
    pkg = _package(tmp_path)
    script = tmp_path / "both.py"
    script.write_text("from pkgstale.b import g\nfrom gsph_cli.physics.two_shock import two_shock\n")
    monkeypatch.setattr(jit_cache, "_roots", [ROOT, str(pkg)])
    assert jit_cache._roots_for(str(script)) == (ROOT, str(pkg))
    before = jit_cache.source_stamp((ROOT, str(pkg)), str(script))
    _edit(pkg, "b.py", "return 1", "return 22")
    assert jit_cache.source_stamp((ROOT, str(pkg)), str(script)) != before


def test_the_digest_skips_lock_files_and_links(tmp_path):
    pkg = _package(tmp_path)
    first = jit_cache.package_digest(str(pkg))
    os.symlink("user@host.1:1", pkg / ".#a.py")  # an editor's lock: a dangling link
    os.symlink(pkg / "a.py", pkg / "e.py")
    assert jit_cache.package_digest(str(pkg)) == first

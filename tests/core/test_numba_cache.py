"""Importing never fails because numba cannot write its cache.

Each test runs a fresh interpreter on a copy of the package that numba cannot write to:
every ``__pycache__`` is a regular file (so even root cannot create the folder) and the
copy is read-only; the home and the user cache lie below a regular file.
"""

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import skautomata

FIT = ("from skautomata.datasets import make_quantisation_demo\n"
       "from sklearn.pipeline import make_pipeline\n"
       "X, y = make_quantisation_demo(300, random_state=0)\n"
       "model = make_pipeline(skautomata.OptimisedQuantiser(),\n"
       "                      skautomata.StochasticAutomatonClassifier()).fit(X, y)\n"
       "print('score', model.score(X, y))\n")


@pytest.fixture
def unwritable_install(tmp_path):
    """A read-only copy of the package and an environment without a writable cache."""
    site = tmp_path / "site"
    shutil.copytree(Path(skautomata.__file__).parent, site / "skautomata",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    for folder in [site, *[p for p in site.rglob("*") if p.is_dir()]]:
        (folder / "__pycache__").write_text("")
    blocker = tmp_path / "blocker"
    blocker.write_text("a regular file: nothing can be created below it")
    (tmp_path / "tmp").mkdir()
    for path in site.rglob("*"):
        path.chmod(path.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(PYTHONPATH=str(site), HOME=str(blocker / "home"),
               XDG_CACHE_HOME=str(blocker / "cache"), TMPDIR=str(tmp_path / "tmp"))
    yield site, blocker, env, tmp_path
    for path in site.rglob("*"):
        path.chmod(path.stat().st_mode | stat.S_IWUSR)


def _run(code, env, cwd):
    proc = subprocess.run([sys.executable, "-W", "always", "-c", code], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def test_unwritable_package_and_home_fall_back_to_a_private_temp_cache(unwritable_install):
    site, _, env, tmp_path = unwritable_install
    code = ("import os, skautomata\n"
            "assert skautomata.__file__.startswith(os.environ['PYTHONPATH'])\n"
            "print('cache', os.environ['NUMBA_CACHE_DIR'])\n" + FIT)
    proc = _run(code, env, tmp_path)
    assert proc.stderr.count("NumbaCacheWarning") == 1, proc.stderr
    cache = Path(proc.stdout.split("cache ", 1)[1].splitlines()[0])
    assert cache.parent == tmp_path / "tmp"
    assert float(proc.stdout.split("score ", 1)[1]) > 0.9
    assert any(cache.rglob("*.nbi")), "the compiled kernels were not cached"
    # a second process finds the same private cache (and warns again, once)
    again = _run("import os, skautomata\nprint('cache', os.environ['NUMBA_CACHE_DIR'])", env,
                 tmp_path)
    assert f"cache {cache}" in again.stdout and again.stderr.count("NumbaCacheWarning") == 1


def test_unwritable_numba_cache_dir_is_not_fatal(unwritable_install):
    _, blocker, env, tmp_path = unwritable_install
    env = dict(env, NUMBA_CACHE_DIR=str(blocker / "numba"))
    proc = _run("import os, skautomata\nprint('cache', os.environ['NUMBA_CACHE_DIR'])", env,
                tmp_path)
    assert "NUMBA_CACHE_DIR=" in proc.stderr and proc.stderr.count("NumbaCacheWarning") == 1
    assert f"cache {tmp_path / 'tmp'}" in proc.stdout


def test_nothing_writable_compiles_without_a_cache(unwritable_install):
    _, blocker, env, tmp_path = unwritable_install
    code = (f"import tempfile\ntempfile.tempdir = {str(blocker / 'tmp')!r}\n"
            "import os, skautomata\nassert 'NUMBA_CACHE_DIR' not in os.environ\n" + FIT)
    proc = _run(code, env, tmp_path)
    assert "without a cache" in proc.stderr and proc.stderr.count("NumbaCacheWarning") == 1
    assert float(proc.stdout.split("score ", 1)[1]) > 0.9


def test_a_writable_install_changes_nothing(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
    proc = subprocess.run(
        [sys.executable, "-W", "error::UserWarning", "-c",
         "import os, skautomata\nprint(skautomata._numba_cache.ensure_numba_cache())\n"
         "print(os.environ['NUMBA_CACHE_DIR'])"],
        env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.split() == ["default", str(tmp_path / "numba")]

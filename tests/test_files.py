"""Every file the package writes is replaced whole or left as it was."""

import os
import stat
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from skautomata import StochasticAutomatonClassifier
from skautomata._files import atomic_write, save_figure, write_text
from skautomata.benchmark import run_benchmark, write_report
from skautomata.datasets import make_quantisation_demo
from skautomata.inference import load_model, save_model
from skautomata.inference import model_file as model_file_module


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


def test_a_written_file_replaces_the_old_one(tmp_path):
    path = tmp_path / "a.txt"
    write_text(path, "old")
    with atomic_write(path, "w") as f:
        f.write("new")
    assert path.read_text() == "new"
    assert _names(tmp_path) == ["a.txt"]


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_a_failed_write_leaves_the_old_file_and_no_temp_file(tmp_path, error):
    path = tmp_path / "a.bin"
    path.write_bytes(b"old contents")
    with pytest.raises(error):
        with atomic_write(path) as f:
            f.write(b"x" * 10000)
            raise error("mid-way")
    assert path.read_bytes() == b"old contents"
    assert _names(tmp_path) == ["a.bin"]


def test_a_failed_first_write_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError):
        with atomic_write(tmp_path / "new.bin") as f:
            f.write(b"x")
            raise RuntimeError
    assert _names(tmp_path) == []


def test_permissions_of_the_old_file_and_a_link_are_kept(tmp_path):
    target = tmp_path / "target.txt"
    target.write_text("old")
    os.chmod(target, 0o640)
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
    assert stat.S_IMODE(target.stat().st_mode) == 0o640


def test_a_new_file_has_the_default_permissions(tmp_path):
    umask = os.umask(0o022)
    os.umask(umask)
    path = write_text(tmp_path / "new.txt", "x")
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


def test_only_binary_or_text_mode(tmp_path):
    with pytest.raises(ValueError, match="mode"):
        with atomic_write(tmp_path / "a", "a"):
            pass


def test_a_figure_is_saved_in_the_suffix_format(tmp_path):
    from matplotlib.figure import Figure

    assert save_figure(Figure(), tmp_path / "f.svg").read_text().lstrip().startswith("<?xml")


@pytest.fixture(scope="module")
def model():
    X, y = make_quantisation_demo(300, random_state=0)
    return StochasticAutomatonClassifier().fit(np.digitize(X, [-1, 0, 1]), y)


def test_a_model_file_write_that_fails_mid_way_keeps_the_old_file(model, tmp_path,
                                                                  monkeypatch):
    path = save_model(model, tmp_path / "model.npz")
    before = path.read_bytes()

    def broken(handle, **arrays):
        handle.write(b"PK\x03\x04 half a zip file")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(model_file_module.np, "savez_compressed", broken)
    with pytest.raises(OSError, match="No space"):
        save_model(model, path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert _names(tmp_path) == ["model.npz"]
    load_model(path)


def test_a_model_file_over_the_file_size_limit_keeps_the_old_file(model, tmp_path):
    path = save_model(model, tmp_path / "model.npz")
    before = path.read_bytes()
    big = tmp_path / "big.npz"
    save_model(StochasticAutomatonClassifier().fit(
        np.arange(4000).reshape(-1, 1) % 997, np.arange(4000) % 7), big)
    assert big.stat().st_size > 4096
    script = textwrap.dedent(f"""
        import resource, shutil, sys
        from skautomata.inference import load_model, save_model
        model = load_model({str(big)!r}).automaton
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
        try:
            save_model(model, {str(path)!r})
        except OSError as exc:
            print("refused", exc.errno)
            sys.exit(0)
        sys.exit(1)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("refused")
    assert path.read_bytes() == before
    assert _names(tmp_path) == ["big.npz", "model.npz"]


def test_a_report_figure_that_fails_keeps_the_old_figure(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    X, y = make_quantisation_demo(200, random_state=0)
    result = run_benchmark(X, y, methods=["adaboost"], n_repeats=2, protocol="paper",
                           verbose=False)
    write_report(result, tmp_path)
    before = {name: (tmp_path / name).read_bytes() for name in _names(tmp_path)}
    real = Figure.savefig

    def broken(self, fname, **kwargs):
        real(self, fname, **kwargs)
        raise OSError(27, "File too large")

    monkeypatch.setattr(Figure, "savefig", broken)
    with pytest.raises(OSError, match="too large"):
        write_report(result, tmp_path)
    assert _names(tmp_path) == sorted(before)
    assert (tmp_path / "accuracy.png").read_bytes() == before["accuracy.png"]

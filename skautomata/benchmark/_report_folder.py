"""The report folder of the main job: checked before any work, its earlier report cleared.

A run writes its report into one folder (sub-folders per data set in the
default run) and lists what it wrote in a manifest, so that the next run
into the same folder removes exactly those files and nothing of the user's.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from ._data import UserDataError

#: Folder of the finished tasks of a run in progress (a :class:`joblib.Memory`), in the
#: report folder; removed once the report is written.
CHECKPOINT_NAME = "partial-results"

#: List of the files a run wrote into the report folder, so that the next run removes them.
MANIFEST_NAME = ".skautomata-report"

#: Files that :func:`write_report` writes (removed from a report folder without a manifest).
_REPORT_FILES = ("summary.md", "results.csv", "results.json", "scaling.csv", "accuracy.png",
                 "confusion_paper.png", "confusion_sequence.png", "timings.png", "scaling.png")

#: Sub-folders of the default run: the orchard table and the shared real sequences.
DATASET_FOLDERS = ("orchard", "wall_following", "occupancy")


def check_out_dir(path):
    """Create the report folder and make sure a file can be written in it.

    Raises
    ------
    UserDataError
        If ``path`` is an existing file, cannot be created or is not writable.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UserDataError(f"--out {str(path)!r} is an existing file, not a folder; "
                            "give a folder for the report")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise UserDataError(f"--out {str(path)!r}: cannot write the report there "
                            f"({exc.strerror or type(exc).__name__})") from None
    return out


def clear_report(out, protect=()):
    """Remove the files an earlier run of this tool wrote into ``out`` (not checkpoints).

    Only the files listed in the folder's manifest (:data:`MANIFEST_NAME`),
    which a finished run writes, are removed, in ``out`` and its data-set
    sub-folders; the ``partial-results`` folders of finished tasks are kept,
    so that an interrupted run resumes. A file named like a report file that
    no manifest lists was not written by this tool (a user's ``results.csv``,
    say): the folder is refused, and nothing is touched, rather than risk it.

    Parameters
    ----------
    out : Path
        The report folder.
    protect : iterable of Path, default=()
        Files that must never be removed (the run's input tables): refused if
        the manifest lists one.

    Returns
    -------
    removed : list of Path
        The files removed.

    Raises
    ------
    UserDataError
        A report-like file that no manifest lists, or a protected file listed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from skautomata.benchmark import MANIFEST_NAME, clear_report
    >>> out = Path(tempfile.mkdtemp())
    >>> _ = (out / "scaling.csv").write_text("old"), (out / "notes.txt").write_text("mine")
    >>> _ = (out / MANIFEST_NAME).write_text("scaling.csv\\n")
    >>> [p.name for p in clear_report(out)], sorted(p.name for p in out.iterdir())
    (['scaling.csv', '.skautomata-report'], ['notes.txt'])
    """
    out = Path(out)
    manifest = out / MANIFEST_NAME
    listed = []
    if manifest.is_file():
        for line in manifest.read_text().splitlines():
            rel = Path(line.strip())
            if line.strip() and not rel.is_absolute() and ".." not in rel.parts:
                listed.append(out / rel)
    known = {p.resolve() for p in listed}
    protected = {Path(p).resolve() for p in protect}
    foreign = [folder / f for folder in [out] + [out / d for d in DATASET_FOLDERS]
               for f in _REPORT_FILES
               if (folder / f).is_file() and (folder / f).resolve() not in known]
    clash = [p for p in listed if p.resolve() in protected]
    if foreign or clash:
        names = ", ".join(str(p.relative_to(out)) for p in (foreign or clash))
        raise UserDataError(
            f"--out {str(out)!r} holds {names}, which this tool did not write (or which is the "
            "input table): nothing was removed; choose another --out folder or move them")
    removed = []
    for path in dict.fromkeys(listed + ([manifest] if manifest.is_file() else [])):
        if path.is_file() and path.name != CHECKPOINT_NAME:
            path.unlink()
            removed.append(path)
    for d in DATASET_FOLDERS:
        with_files = out / d
        if with_files.is_dir() and not any(with_files.iterdir()):
            with_files.rmdir()
    return removed

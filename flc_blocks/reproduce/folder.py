"""The output folder: checked before anything runs (`check_out`), written
all at once (`staged`); a reproduction never loses a file it did not write.
"""

import os
import signal
import shutil
import warnings
from contextlib import contextmanager
from pathlib import Path

from ..validation import FlcBlocksWarning
from .manifest import MANIFEST, read_manifest, sha256

__all__ = ["check_out", "foreign_files", "staged"]


def foreign_files(out):
    """The entries of ``out`` no earlier reproduction wrote, or changed
    since (folders with a trailing ``/``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "notes.txt").write_text("mine")
    >>> _ = (d / "REPORT.md").write_text("# a report")
    >>> foreign_files(d)
    ['REPORT.md', 'notes.txt']
    """
    out = Path(out)
    manifest = read_manifest(out)
    listed = {} if manifest is None else manifest["files"]
    bad = []
    for p in sorted(out.iterdir()):
        if manifest is not None and p.name == MANIFEST:
            continue
        if p.is_symlink() or not p.is_file():
            bad.append(p.name + ("/" if p.is_dir() else ""))
        elif p.name not in listed:
            bad.append(p.name)
        elif sha256(p) != listed[p.name]:
            bad.append(f"{p.name} (changed since)")
    return bad


def _refusal(out, bad, during=False):
    shown = ", ".join(bad[:6]) + (f" and {len(bad) - 6} more"
                                  if len(bad) > 6 else "")
    return (f"--out: {out} {'came to hold' if during else 'holds'} files no "
            f"earlier reproduction wrote (not in its {MANIFEST}, or changed "
            f"since){' during the run' if during else ''}: {shown}; "
            f"choose another folder, or move them")


def check_out(out):
    """``out`` if it can become the output folder (missing under a
    writable folder, or without `foreign_files`), else ValueError.

    Examples
    --------
    >>> check_out("/proc/nope")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: --out: cannot create /proc/nope: /proc is not writable (...)
    """
    out = Path(out)
    if str(out) in ("", "."):
        raise ValueError("--out: give a folder to write, not the current "
                         "one")
    if out.exists() or out.is_symlink():
        if out.is_symlink() or not out.is_dir():
            raise ValueError(f"--out: {out} exists and is not a folder")
        bad = foreign_files(out)
        if bad:
            raise ValueError(_refusal(out, bad))
        parent = out.resolve().parent
    else:
        parent = out.absolute().parent
        while not parent.exists():
            parent = parent.parent
        if not parent.is_dir():
            raise ValueError(f"--out: cannot create {out}: {parent} is a "
                             "file")
    probe = parent / f".flc-blocks-probe-{os.getpid()}"
    try:                        # root passes os.access even on /proc
        probe.mkdir()
        probe.rmdir()
    except OSError as err:
        raise ValueError(f"--out: cannot create {out}: {parent} is not "
                         f"writable ({err.strerror})") from None
    return out


def _fresh(out, kind):
    """A new empty hidden folder beside ``out``, made here (so ours)."""
    for n in range(1000):
        path = out.with_name(f".{out.name}.{kind}-{os.getpid()}-{n}")
        try:
            path.mkdir()
        except FileExistsError:
            continue
        return path
    raise OSError(f"cannot make a {kind} folder beside {out}")


def _make_parents(folder):
    """Make ``folder`` and its missing ancestors: those made, innermost
    first."""
    missing = []
    while not folder.exists():
        missing.append(folder)
        folder = folder.parent
    for path in reversed(missing):
        path.mkdir()
    return missing


@contextmanager
def _signals_wait():
    """SIGINT and SIGTERM held until the block ends (POSIX, any thread)."""
    held = {signal.SIGINT, signal.SIGTERM}
    mask = getattr(signal, "pthread_sigmask", None)
    before = mask(signal.SIG_BLOCK, held) if mask else None
    try:
        yield
    finally:
        if mask:
            mask(signal.SIG_SETMASK, before)


def _discard(old, listed):
    """Remove an earlier reproduction's listed files and its folder;
    anything else is left there, with a warning."""
    for name in set(listed) | {MANIFEST}:
        (old / name).unlink(missing_ok=True)
    try:
        old.rmdir()
    except OSError:
        warnings.warn(f"left {old}: it holds files no reproduction wrote "
                      f"({', '.join(sorted(p.name for p in old.iterdir()))})",
                      FlcBlocksWarning, stacklevel=3)


def _commit(tmp, out):
    with _signals_wait():
        if not out.exists():
            tmp.rename(out)
            return
        bad = foreign_files(out)
        if bad:
            raise OSError(_refusal(out, bad, during=True))
        listed = (read_manifest(out) or {"files": {}})["files"]
        old = _fresh(out, "old")
        out.rename(old)                 # onto the empty folder just made
        try:
            tmp.rename(out)
        except BaseException:
            old.rename(out)
            raise
    _discard(old, listed)


@contextmanager
def staged(out):
    """A fresh hidden folder to write the run into, put in place as ``out``
    by two renames when the block ends without an exception, else removed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "results"
    >>> with staged(out) as tmp:
    ...     _ = (tmp / "a.md").write_text("a")
    >>> [p.name for p in out.iterdir()]
    ['a.md']
    """
    out = Path(out)
    made = _make_parents(out.parent)
    tmp = _fresh(out, "tmp")
    try:
        yield tmp
        _commit(tmp, out)
    except BaseException:
        with _signals_wait():
            shutil.rmtree(tmp, ignore_errors=True)     # all written here
            for path in made:
                try:
                    path.rmdir()
                except OSError:
                    break
        raise

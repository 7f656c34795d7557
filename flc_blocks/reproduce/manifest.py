"""The manifest of a reproduction, ``manifest.json``, written last: what
made its files (`provenance`) and each file's SHA-256.
"""

import dataclasses
import hashlib
import json
import platform
import subprocess
from importlib import metadata
from pathlib import Path

__all__ = ["MANIFEST", "provenance", "write_manifest", "read_manifest",
           "sha256"]

#: The manifest's file name in the output folder.
MANIFEST = "manifest.json"

#: Libraries whose versions can change the numbers.
_LIBRARIES = ("control", "numpy", "scipy", "numba", "matplotlib")


def sha256(path):
    """The SHA-256 of a file's bytes, as hex."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _git(root, *args):
    try:
        done = subprocess.run(["git", "-C", str(root), *args],
                              capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def _checkout():
    """``{"commit", "dirty"}`` when the package runs from a git checkout,
    else None."""
    root = Path(__file__).resolve().parents[2]
    top = _git(root, "rev-parse", "--show-toplevel")
    if top is None or Path(top).resolve() != root:
        return None
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    return {"commit": _git(root, "rev-parse", "HEAD"),
            "dirty": None if status is None else status != ""}


def _installed():
    """The installed distribution's version, folder and origin."""
    try:
        dist = metadata.distribution("flc_blocks")
    except metadata.PackageNotFoundError:
        return None
    url = dist.read_text("direct_url.json")
    return {"version": dist.version,
            "location": str(Path(__file__).resolve().parents[1]),
            "from": json.loads(url) if url else None}


def _version(name):
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _plain(value):
    """A value as JSON holds it (tuples as lists)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


def provenance(study, command=None):
    """What a reproduction of ``study``, run by ``command``, records about
    itself: its package, ``git`` or ``installed``, settings, libraries."""
    from .. import __version__
    from .study import PAPER_PARAMETERS
    git = _checkout()
    return _plain({
        "package": "flc_blocks", "version": __version__, "git": git}
        | ({} if git else {"installed": _installed()}) | {
        "command": None if command is None else list(command),
        "configuration": dataclasses.asdict(study),
        "parameters": {k: study.value(k) for k in PAPER_PARAMETERS},
        "seeds": {"base": study.seed, "table1": study.seeds,
                  "studies": study.study_seeds,
                  "rule": "a cell of n seeds runs i = 0 .. n-1; run i's "
                          "noise: the standard normals of numpy.random."
                          "default_rng(numpy.random.SeedSequence([base, "
                          "i]))"},
        "python": platform.python_version(),
        "libraries": {n: _version(n) for n in _LIBRARIES}})


def write_manifest(folder, info):
    """Write ``manifest.json`` into ``folder``: ``info`` (`provenance`) and
    every file's SHA-256; the manifest written."""
    folder = Path(folder)
    files = {p.name: sha256(p) for p in sorted(folder.iterdir())
             if p.name != MANIFEST}
    manifest = info | {"files": files}
    (folder / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest


def read_manifest(folder):
    """The manifest of an earlier reproduction in ``folder``, or None."""
    path = Path(folder) / MANIFEST
    try:
        manifest = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    files = manifest.get("files") if isinstance(manifest, dict) else None
    if not isinstance(files, dict) or not all(
            isinstance(k, str) and isinstance(v, str)
            for k, v in files.items()):
        return None
    return manifest

"""Compiling the exported C: finding a compiler, building a shared library.

The compiler is, in this order: the ``CC`` environment variable, ``cc``,
``gcc``, ``clang`` on the ``PATH``, and Zig's C compiler from the
``ziglang`` package (``pip install flc_blocks[cc]``), so that a machine
without a system compiler can still build.  Without any, `compiler` raises
`CompilerNotFound` with one line naming what to install.
"""

import hashlib
import importlib.util
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["CompilerNotFound", "CompileError", "compiler", "compile_shared",
           "compile_program", "STRICT_FLAGS"]

#: The flags the export is checked with: C99, every warning an error.
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic",
                "-O2")


class CompilerNotFound(RuntimeError):
    """No C compiler on this machine."""


class CompileError(RuntimeError):
    """The compiler refused the code (its messages are in the text)."""


def compiler():
    """The command that runs the C compiler, as a list.

    Returns
    -------
    list of str
        E.g. ``["cc"]`` or ``[sys.executable, "-m", "ziglang", "cc"]``.

    Raises
    ------
    CompilerNotFound
        With what to install.
    """
    given = os.environ.get("CC")
    if given:
        return shlex.split(given)
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return [path]
    if importlib.util.find_spec("ziglang") is not None:
        return [sys.executable, "-m", "ziglang", "cc"]
    raise CompilerNotFound(
        "no C compiler found (CC, cc, gcc, clang or the ziglang package): "
        "install one, e.g. `apt-get install gcc` or `pip install "
        "'flc_blocks[cc]'`")


def _run(command, what):
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise CompileError(f"{what} failed ({' '.join(command)}):\n"
                           f"{done.stderr.strip()}")
    return done


def compile_shared(sources, folder=None, name="flc", flags=STRICT_FLAGS):
    """Compile C files into a shared library.

    Parameters
    ----------
    sources : list of path
        The .c files.
    folder : path, optional
        Where the library goes; a new temporary folder by default.
    name : str
        The library's base name (a digest of the sources is appended, so a
        changed source never loads an old library of the same name).
    flags : sequence of str
        Compiler flags, `STRICT_FLAGS` by default.

    Returns
    -------
    pathlib.Path
        The library.
    """
    sources = [Path(s) for s in sources]
    digest = hashlib.sha256(b"".join(s.read_bytes() for s in sources)
                            + " ".join(flags).encode()).hexdigest()[:12]
    folder = Path(tempfile.mkdtemp(prefix="flc_c_") if folder is None
                  else folder)
    out = folder / f"lib{name}_{digest}{'.dll' if os.name == 'nt' else '.so'}"
    if not out.exists():
        cmd = compiler() + list(flags) + ["-fPIC", "-shared", "-o", str(out)]
        _run(cmd + [str(s) for s in sources] + ["-lm"], "compiling")
    return out


def compile_program(sources, out, flags=STRICT_FLAGS):
    """Compile C files into an executable ``out``; return its path."""
    cmd = compiler() + list(flags) + ["-o", str(out)]
    _run(cmd + [str(s) for s in sources] + ["-lm"], "compiling")
    return Path(out)

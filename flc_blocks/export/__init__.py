"""From design to deployment: a loop's controller side as C99.

`export_c` writes what runs on the target (observers, the SLDO with its
learner, the law, anti-windup; not the plant) as C for a fixed sample rate,
discretized exactly as the sampled loop ``sample(closed_loop(...), h, rate=)`` runs
it; `c_in_the_loop` compiles it and puts it back in the simulated loop.
The C comes from the blocks' own kernels (`flc_blocks.export.translate`),
never from a second copy of the equations.  docs/export.md tells the
whole story: the files, the API, the precision and the cost.
"""

from pathlib import Path

from .build import CompileError, CompilerNotFound, compile_shared, compiler
from .emit import Generated, generate
from .inloop import c_in_the_loop
from .side import ControllerSide, from_loop
from .translate import CProgram, ExportError

__all__ = ["export_c", "c_in_the_loop", "ExportError", "CompilerNotFound",
           "CompileError", "ControllerSide", "Generated", "CProgram",
           "compiler", "from_loop", "generate", "build_library", "write"]


def _name(loop):
    from .translate import c_identifier
    return c_identifier(str(loop.name).replace("-", "_")).lower()


def write(generated, folder):
    """Write the files of ``generated`` into ``folder``; return their
    paths by role (``header``, ``source``, ``main``, ``binding``)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    n = generated.name
    files = {"header": folder / f"{n}.h", "source": folder / f"{n}.c",
             "main": folder / "main.c", "binding": folder / f"{n}_loop.c"}
    for role, path in files.items():
        path.write_text(getattr(generated, role))
    return files


def export_c(loop, folder, *, rate, precision="double", name=None):
    """Write a loop's controller side as C99 files.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A loop of `flc_blocks.closed_loop`: continuous (the controller's
        blocks then take one RK4 step of h = 1/rate per sample) or sampled
        (``sample(closed_loop(kind), h, rate=rate)``: 1/(rate h) steps of h per
        sample, as it runs them).
    folder : path
        Where the files go (made if missing): ``NAME.h``, ``NAME.c``,
        ``main.c`` and ``NAME_loop.c`` (module `flc_blocks.export.emit`).
    rate : float
        The sample rate in Hz.
    precision : {"double", "single"}
        The C's floating-point type.
    name : str, optional
        The prefix of the C names; the loop's name by default
        (``flc-sldo`` -> ``flc_sldo``).

    Returns
    -------
    Generated
        The files' text, the state labels, the parameters with their
        design values, the measured and fed inputs, the outputs, the error
        messages; ``files`` holds their paths.

    Raises
    ------
    ExportError
        A block whose equations cannot be translated, with where.

    Examples
    --------
    >>> import tempfile, flc_blocks as fb
    >>> from flc_blocks.export import export_c
    >>> loop = fb.sample(fb.closed_loop("flc-bndo"), 0.001, rate=1000)
    >>> g = export_c(loop, tempfile.mkdtemp(), rate=1000)
    >>> g.name, g.measured, g.fed, g.outputs
    ('flc_bndo', ['x1', 'x2'], ['u'], ['u', 'dhat'])
    >>> g.params
    {'l1': 5.0, 'l2': 0.0, 'k1': 3.0, 'k2': 5.0}
    """
    side = from_loop(loop, rate)
    generated = generate(side, name or _name(loop), precision)
    generated.files = write(generated, folder)
    return generated


def build_library(side, precision="double", folder=None, name=None):
    """Generate, write and compile a controller side into a shared
    library; return (`Generated`, the library's path)."""
    import tempfile
    folder = Path(tempfile.mkdtemp(prefix="flc_c_") if folder is None
                  else folder)
    generated = generate(side, name or _name(side.diagram), precision)
    generated.files = write(generated, folder)
    library = compile_shared([generated.files["source"],
                              generated.files["binding"]], folder,
                             name=generated.name)
    return generated, library

"""flc_blocks: Kayacan & Fossen (2019) feedback linearization control with
disturbance observers, as python-control blocks.

Blocks (each returns a `control.NonlinearIOSystem` with named signals,
its parameters declared once in `flc_blocks.parameters`): `plant`,
`measurement_noise`, `bndo`, `t2nfs`, `sldo` (with `differentiator`,
`conventional_law`, `scaled_learner`), `flc`, `flc_i`, `flc_bndo`,
`flc_sldo`, and the paper's cited peer `smc_do`; learners beyond the
paper's (`sign_integrator`, `adaptive_integrator`, `consequent_learner`)
and derivative realizations for the SLDO (`levant_differentiator`,
`hodo`); the real loop's actuator limit, delay, hold, quantizer and model
error (`actuator`, `transport_delay`, `sample_hold`, `quantizer`,
`model_error`, `perturbed_plant`).
Designs and loops, three verbs: `controller` (the paper's `KINDS`, the
designs beyond it `DESIGN_KINDS`, the peer's `PEER_KINDS`), `closed_loop`
and `sample`; `initial_state`.
Scenario: `paper_time`, `paper_disturbance`, `step`, `multisine`.  Real
plants from the literature in the chain form: `supply_vessel`, `dc_motor`
(`RealPlant`).  Analysis: `linearize`, `poles`, `disturbance_tf`, ...
Fast simulation: `simulate`, `simulate_batch`.  The designed controller
as C: `export_c`, `c_in_the_loop`.
The paper's study: `Study`, `reproduce`.

The names are imported on first use, so ``import flc_blocks`` (and the
command line's argument checks) stay fast; ``flc_blocks.__version__`` is
the installed version.
"""

import importlib
import importlib.util
import sys
import types

__all__ = [
    "Model", "paper_model", "Kernel", "block", "discretize",
    "plant", "measurement_noise", "sensor", "bndo", "flc", "flc_i",
    "flc_bndo", "flc_sldo", "pole_placement", "smc_do",
    "t2nfs", "sgn", "sldo", "differentiator", "conventional_law",
    "scaled_learner",
    "sign_integrator", "adaptive_integrator", "consequent_learner",
    "levant_differentiator", "hodo",
    "actuator", "transport_delay", "sample_hold", "quantizer", "model_error",
    "perturbed_plant",
    "paper_time", "step", "multisine", "paper_disturbance",
    "RealPlant", "supply_vessel", "dc_motor",
    "KINDS", "DESIGN_KINDS", "PEER_KINDS", "Controller", "ClosedLoop",
    "controller", "closed_loop", "sample", "learner_loop", "initial_state",
    "Block", "export_c", "c_in_the_loop",
    "simulate", "simulate_batch", "program_info", "Study", "reproduce",
    "held_states", "operating_point", "linearize", "poles",
    "disturbance_tf",
    "ClosedLoopEquation", "closed_loop_equation", "paper_equation",
    "routh_array", "is_hurwitz", "stability_region", "FlcBlocksWarning",
]

#: Public name -> the module that defines it.
_WHERE = {
    "Model": "model", "paper_model": "model",
    "Kernel": "realization", "block": "realization", "Block": "realization",
    "discretize": "realization",
    "plant": "plant", "sensor": "plant", "bndo": "bndo",
    "flc": "controllers", "flc_i": "controllers", "flc_bndo": "controllers",
    "flc_sldo": "controllers", "pole_placement": "controllers",
    "smc_do": "smc", "t2nfs": "t2nfs", "sgn": "t2nfs",
    "sldo": "sldo", "differentiator": "sldo", "conventional_law": "sldo",
    "sign_integrator": "learners", "adaptive_integrator": "learners",
    "consequent_learner": "learners",
    "levant_differentiator": "derivatives", "hodo": "derivatives",
    "actuator": "actuators", "transport_delay": "actuators",
    "sample_hold": "actuators", "quantizer": "actuators",
    "model_error": "actuators",
    "paper_time": "signals", "step": "signals", "multisine": "signals",
    "paper_disturbance": "signals",
    "RealPlant": "plants", "supply_vessel": "plants", "dc_motor": "plants",
    "KINDS": "loops", "DESIGN_KINDS": "loops", "PEER_KINDS": "loops",
    "closed_loop": "loops", "learner_loop": "loops",
    "initial_state": "realization",
    "controller": "loops", "sample": "loops", "Controller": "loops",
    "ClosedLoop": "loops", "measurement_noise": "plant",
    "perturbed_plant": "actuators", "scaled_learner": "sldo",
    "export_c": "export", "c_in_the_loop": "export",
    "simulate": "simulate", "simulate_batch": "simulate",
    "program_info": "simulate",
    "Study": "reproduce.study", "reproduce": "reproduce.pipeline",
    "FlcBlocksWarning": "validation",
} | {name: "analysis" for name in (
    "held_states", "operating_point", "linearize", "poles", "disturbance_tf",
    "ClosedLoopEquation", "closed_loop_equation", "paper_equation",
    "routh_array", "is_hurwitz", "stability_region")}


def _version():
    """The installed distribution's version, else pyproject.toml's."""
    from importlib import metadata
    try:
        return metadata.version("flc_blocks")
    except metadata.PackageNotFoundError:
        from pathlib import Path
        import re
        toml = Path(__file__).resolve().parent.parent / "pyproject.toml"
        try:
            found = re.search(r'^version\s*=\s*"([^"]+)"', toml.read_text(),
                              re.M)
        except OSError:
            found = None
        return found.group(1) if found else "0+unknown"


__version__ = _version()



class _Package(types.ModuleType):
    """This package's module type: importing a submodule named like a
    public function (``flc_blocks.sldo``, ``.simulate``, ``.reproduce``,
    ...) does not replace the function, as an eager ``from .sldo import
    sldo`` would not.  The submodule stays importable by its full name
    (``from flc_blocks.reproduce import claims``).  It pickles by name,
    as pickle and cloudpickle pickle a plain module: an unpickled reference
    is the package imported again."""

    def __setattr__(self, name, value):
        if name in _WHERE and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)

    def __reduce__(self):
        return importlib.import_module, (self.__name__,)


sys.modules[__name__].__class__ = _Package


def __getattr__(name):
    if name in _WHERE:
        value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__),
                        name)
        globals()[name] = value
        return value
    if not name.startswith("_") and \
            importlib.util.find_spec(f"{__name__}.{name}") is not None:
        return importlib.import_module(f".{name}", __name__)   # a submodule
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))

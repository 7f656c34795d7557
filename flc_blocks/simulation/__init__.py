"""Fast simulation: a diagram of blocks run as one compiled loop.

`simulate` takes the same arguments as `control.input_output_response` and
returns the same `control.TimeResponseData`; `simulate_batch` runs many
inputs, initial states or parameter sets, optionally reduced to a table of
per-run summaries; `program_info` tells which program runs a system and
shows its source.  The parts, in layers (each uses only those below it;
docs/simulation.md describes the whole):

* `flc_blocks.simulation.flatten`: a nested interconnect as a flat list of
  elementary blocks (leaves) and two linear connection maps; parameter
  packing; which outputs depend on which inputs;
* `flc_blocks.simulation.loop`: the run loop, written once, around
  `flc_blocks.realization.rk4_step`, the RK4 step, written once;
* `flc_blocks.simulation.codegen`: the fused program, generated as Python
  source from the flat description, with the run loop;
* `flc_blocks.simulation.tables`: the same evaluation as tables, run by
  one interpreter compiled once for every diagram of kernels and
  state-space blocks, with the run loop;
* `flc_blocks.simulation.compat` and `flc_blocks.simulation.cache`:
  numba, as the simulator compiles with it, the fingerprints and the disk
  cache;
* `flc_blocks.simulation.programs`: a system's program, its tier, its runs
  in chunks (Ctrl-C);
* `flc_blocks.simulation.step`: the step rule of a continuous run;
  `flc_blocks.simulation.ivp`: scipy's solvers on the compiled program;
* `flc_blocks.simulation.run`: `simulate`; `flc_blocks.simulation.batch`:
  `simulate_batch`; `flc_blocks.simulation.warmup`: programs compiled ahead
  into the disk cache (``flc-blocks warmup``).
"""

from .compat import warn_if_too_old
from .programs import program_info
from .run import simulate
from .batch import simulate_batch, SUMMARIES

__all__ = ["simulate", "simulate_batch", "program_info", "SUMMARIES"]

warn_if_too_old()

"""Linear analysis of the closed loops: equilibria, linearization, poles,
disturbance transfer functions and stability in the gains.

Every function takes a closed loop built by `closed_loop` or any
python-control system with named signals: the disturbance is the input
``d``, or the one named by ``input=`` (every other input, such as the noise
``n1``, ``n2``, is held at zero; a loop without ``d`` is analysed with all
inputs at zero).  Operating points are given as python-control gives them: an
`OperatingPoint` (``control.OperatingPoint``), an array of states (inputs
zero) or a pair ``(x, u)``.

Discrete loops (``sample(closed_loop(kind), h)``, sampled-data or not, or
any discrete diagram of blocks) are analysed in z: `linearize` returns the discrete
linearization (``dt = h``) of the step map, `poles` its eigenvalues z (stable
iff ``|z| < 1``), `disturbance_tf` a transfer function in z, and
`operating_point` solves :math:`x = F(x, u)`.  At an equilibrium of the
continuous dynamics the step's Jacobians are the RK4 polynomials of the
continuous ones, :math:`\\Phi = \\sum_{k=0}^{4} (hA)^k / k!`,
:math:`\\Gamma = h \\sum_{k=0}^{3} (hA)^k / (k+1)!\\, B`, computed so.
For the s-plane, analyse ``loop.continuous`` (the loop a whole-loop
discretization keeps).

Everything is computed from the blocks' equations: `operating_point` solves
:math:`f(x, u) = 0` with `control.find_operating_point`, `linearize` differentiates each block at its
own operating point and connects the linear blocks as the diagram connects
them (signal names kept), and the rest reads the linear model.

`paper_equation` gives the paper's closed-loop equations, with which the
toolbox's, `closed_loop_equation`, can be set side by side:

==============  ============================================================
kind            paper's closed loop, :math:`x_1` driven by :math:`d`
==============  ============================================================
``"flc"``       `eq_tflc_error` (3):
                :math:`\\ddot x_1 + k_2 \\dot x_1 + k_1 x_1 = k_2 d + \\dot d`
``"flc-i"``     `eq_flci_error` (5), typo corrected (docs/deviations.md,
                'The FLC-I closed loop'):
                :math:`\\dddot x_1 + k_2 \\ddot x_1 + k_1 \\dot x_1
                + k_i x_1 = k_2 \\dot d + \\ddot d`
``"flc-bndo"``  `eq_flcdo_error` (13) with `eq_do_error` (10),
                :math:`\\dot e_d + l_1 e_d = \\dot d`, combined (15):
                :math:`(D + l_1)(D^2 + k_2 D + k_1)\\, x_1 =
                D (D + l_1 + k_2)\\, d`, :math:`D = d/dt`
==============  ============================================================

Modules, one per concept: `flc_blocks.analysis.operating` (operating
points), `flc_blocks.analysis.linearization` (linearization, poles),
`flc_blocks.analysis.transfer` (disturbance transfer functions),
`flc_blocks.analysis.equations` (closed-loop equations) and
`flc_blocks.analysis.stability` (Routh-Hurwitz, stability regions); their
public names are this package's.
"""

from .operating import OperatingPoint, operating_point, held_states
from .linearization import linearize, poles
from .transfer import disturbance_tf
from .equations import ClosedLoopEquation, closed_loop_equation, \
    paper_equation, chain_equation
from .stability import routh_array, is_hurwitz, stability_region

__all__ = ["OperatingPoint", "operating_point", "held_states", "linearize",
           "poles",
           "disturbance_tf",
           "ClosedLoopEquation", "closed_loop_equation", "paper_equation",
           "chain_equation", "routh_array", "is_hurwitz", "stability_region"]

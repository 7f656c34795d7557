"""Real plants in the chain form, with their parameters from the literature.

Each plant is written in the class of issue 29,

.. math::
    \\dot x_i = x_{i+1} + d_i \\quad (i < n), \\qquad
    \\dot x_n = a(x) + b(x)\\,u + d_n, \\qquad y = x_1,

with ``u`` the physical actuator input (thrust in N, voltage in V), so that
the actuator limit ``u_max`` applies to the controllers' ``u`` directly.
A `RealPlant` is a `flc_blocks.Model` whose a(x), b(x) take the physical
parameters as run-time parameters (``a(x1, ..., xn, p1, ..., pk)``), each
with its value, unit and source (`RealPlant.parameters`): every block and
loop built from the plant takes them as python-control parameters, so a
heavier vessel is ``params={"M11": ...}`` at run time, or
``supply_vessel(params={"M11": ...})``, and the fast simulator compiles
nothing anew.  It also holds the map between its physical states and the
chain-form states, which channel each physical disturbance enters (factors
that follow the parameters), the actuator and the sensors' resolution, all
as data with their units and sources.  The parameters' names carry the
plant (``J_m`` the motor's inertia, ``M11`` the vessel's surge mass), since
python-control's parameters share one name space with the blocks'.

Supply vessel, surge (order 2, `supply_vessel`)
    The dynamic-positioning model of a 76.2 m, 6000 t supply vessel
    identified from full-scale trials: T. I. Fossen, S. I. Sagatun and
    A. J. Sorensen, "Identification of dynamically positioned ships",
    Control Engineering Practice 4(3), 369-376, 1996; its surge entries in
    the bis system, :math:`M''_{11} = 1.1274`, :math:`D''_{11} = 0.0358`,
    :math:`L = 76.2` m, :math:`m = 6.0\\cdot 10^6` kg, :math:`g = 9.81`
    m/s^2, as the MSS toolbox (T. I. Fossen and T. Perez, Marine Systems
    Simulator, github.com/cybergalactic/MSS, ``CRAFT/SHIP/models/supply.m``,
    formerly ``VESSELS/supply.m``, lines 43-58) gives them, with the bis
    scaling :math:`M_{11} = m M''_{11}`,
    :math:`D_{11} = m \\sqrt{g/L}\\,D''_{11}` (T. I. Fossen, Handbook of
    Marine Craft Hydrodynamics and Motion Control, Wiley, 2011; 2nd ed.
    2021, App. D).  The current enters the kinematics: with the velocity
    through the water :math:`u_r = u - V_c` the kinetics of an irrotational
    current are written in :math:`u_r` alone (T. I. Fossen, "How to
    incorporate wind, waves and ocean currents in the marine craft
    equations of motion", IFAC MCMC 2012, Genova), so

    .. math::
        \\dot x_N = u_r + V_c, \\qquad
        M_{11} \\dot u_r = -D_{11} u_r + \\tau

    and :math:`x_1 = x_N`, :math:`x_2 = u_r`, :math:`d_1 = V_c`,
    :math:`a = -(D_{11}/M_{11}) x_2`, :math:`b = 1/M_{11}`: the paper's
    form (1) exactly.  Neglected: for a *varying* current the surge
    equation gains :math:`-m \\dot V_c` (the rigid-body mass sees the
    ground acceleration), a matched term of the size ``m * dVc/dt``;
    `supply_vessel_neglected_force` gives it for a current profile.
    The thrust: the same vessel's simulation in the MSS toolbox
    (``CRAFT/SHIP/SIMsupply.m``, lines 46-53) and in PythonVehicleSimulator
    (github.com/cybergalactic/PythonVehicleSimulator,
    ``src/python_vehicle_simulator/vehicles/supply.py``, lines 105-129)
    gives each of its two main propellers the thrust :math:`K |n| n`,
    :math:`K = 31.2` N/rpm^2, at most :math:`n_{max} = 160` rpm, so
    :math:`2 \\cdot 31.2 \\cdot 160^2 = 1.597` MN in surge (its tunnel
    thrusters push sideways), and a propeller-speed time constant
    :math:`T_n = 1` s, :math:`\\dot n = (n_c - n)/T_n`.  Here the thrust
    itself lags, :math:`\\dot\\tau_a = (\\mathrm{sat}(\\tau) - \\tau_a)/T_n`
    (`RealPlant.actuator`): the source's lag for small changes about a
    running propeller (:math:`\\tau` is static in n there); from rest the
    source's thrust rises as :math:`(1 - e^{-t/T_n})^2`, later.

DC-motor position servo (order 3, `dc_motor`)
    The motor of the Control Tutorials for MATLAB and Simulink (University
    of Michigan, Carnegie Mellon University, University of Detroit Mercy),
    "DC Motor Position: System Modeling", identified on a motor of Carnegie
    Mellon's undergraduate controls laboratory: :math:`J = 3.2284\\cdot
    10^{-6}` kg m^2, :math:`b = 3.5077\\cdot 10^{-6}` N m s,
    :math:`K = K_t = K_e = 0.0274` N m/A, :math:`R = 4` Ohm,
    :math:`L = 2.75\\cdot 10^{-6}` H (parameters ``J_m``, ``B_m``,
    ``K_m``, ``R_m``, ``L_m``), with a load torque :math:`T_L`:

    .. math::
        \\dot\\theta = \\omega, \\qquad
        J\\dot\\omega = -b\\omega + K i - T_L, \\qquad
        L\\,\\dot i = -R i - K\\omega + V

    Chain form: :math:`x_1 = \\theta`, :math:`x_2 = \\omega`,
    :math:`x_3 = (K i - b\\omega)/J` (the acceleration without the load),
    so :math:`\\dot x_2 = x_3 + d_2` with :math:`d_2 = -T_L/J`, and

    .. math::
        \\dot x_3 = \\frac{K \\dot i - b\\dot\\omega}{J}
        = -\\Big(\\frac{b}{J} + \\frac{R}{L}\\Big) x_3
          - \\frac{R b + K^2}{J L} x_2 + \\frac{K}{J L} V
          + \\underbrace{\\frac{b}{J^2} T_L}_{d_3}

    (:math:`\\dot\\omega = x_3 + d_2` and :math:`i = (J x_3 + b x_2)/K`):
    the load torque enters the second channel and, through the viscous
    friction, the third, :math:`d_3 = -(b/J)\\,d_2`; the voltage enters
    the third.  :math:`\\Theta/V = K / (s((Js + b)(Ls + R) + K^2))`, the
    tutorial's transfer function.  The electrical pole sits at
    :math:`-R/L \\approx -1.45\\cdot 10^6` rad/s: open loop, this plant
    needs a stiff solver or RK4 steps below :math:`2.785 L/R = 1.9` us
    (the tests run 1 us); closed by a linearizing law with the true model
    the pole is cancelled (the loop's poles are the designed ones), and the
    study steps at 10 us.

The motor's source gives no actuator limit, neither source a sensor
resolution; the values here are stated assumptions (``assumed`` in
`RealPlant.sources`), typical of the equipment: a 12 V supply for the small
motor, a differential GNSS and a speed log, an encoder with 2000 lines
(8000 counts a revolution) and a current sensor of 1 mA.
"""

from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

from .actuators import actuator as _actuator_block
from .model import Model
from .validation import deprecated

__all__ = ["RealPlant", "PhysicalParameter", "supply_vessel", "dc_motor",
           "supply_vessel_neglected_force", "PLANTS"]


class PhysicalParameter(NamedTuple):
    """A physical parameter's value, its unit and where the value comes
    from."""
    value: float
    unit: str
    source: str


@dataclass(frozen=True, kw_only=True)
class RealPlant(Model):
    """A physical plant in the chain form: a `flc_blocks.Model` whose
    physical parameters are run-time parameters, its data and their
    sources.

    The model's ``a``, ``b`` (and the maps below) take the parameters after
    the states, in the order of ``defaults``; ``params`` gives values over
    the defaults (the others keep theirs).  The disturbance inputs
    (`Model.disturbances`) follow from the channels the physical
    disturbance enters: ``d`` where channel 1 alone is (the paper's form
    and name), ``d<i>`` for channel i otherwise.

    Parameters
    ----------
    a, b : callable
        The chain form's a(x), b(x) (`flc_blocks.Model`).
    name : str
        A label for reports and file names.
    n : int
        The order.
    params : dict
        Parameter values over the defaults, by name.
    defaults : dict
        The physical parameters by name, each a `PhysicalParameter` (the
        source's value, its unit, the source).
    state_doc : tuple of str
        What each chain-form state is, with its unit.
    u : str
        What the input is, with its unit.
    u_max : float
        The actuator limit, :math:`|u| \\le u_{max}`.
    lag : float or None
        The actuator's time constant [s] (`actuator`); None for none.
    disturbance : str
        The physical disturbance w, with its unit.
    factors : callable
        ``factors(**params) -> {i: c_i}``: the chain-form channels the
        disturbance enters, :math:`d_i = c_i w`.
    sensor_noise : callable
        ``sensor_noise(**params)``: the standard deviation of the
        measurement of each chain-form state.
    chain_map, physical_map : callable
        ``chain_map(x, **params)``: physical states to chain-form states,
        and back (arrays with the states along the first axis).
    sources : dict
        Where each value comes from (the module docstring cites them).

    Examples
    --------
    >>> p = supply_vessel()
    >>> p.order, p.u, p.chain_disturbances([0.5, 0.2])[1].tolist()
    (2, 'surge thrust tau [N]', [0.5, 0.2])
    >>> isinstance(p, Model), p.params == {"M11": p.parameters["M11"].value,
    ...                                    "D11": p.parameters["D11"].value}
    (True, True)
    """
    disturbances: dict = field(default=None, init=False)
    defaults: dict
    state_doc: tuple
    u: str
    u_max: float
    lag: float | None = None
    disturbance: str
    factors: Callable
    sensor_noise: Callable
    chain_map: Callable
    physical_map: Callable
    sources: dict = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.params, dict):
            raise TypeError(f"params: expected a dict {{name: value}}, got "
                            f"{self.params!r}")
        unknown = sorted(set(self.params) - set(self.defaults))
        if unknown:
            raise ValueError(f"params: {self.name} has no parameter "
                             f"{unknown[0]!r}; its parameters are "
                             f"{list(self.defaults)}")
        object.__setattr__(self, "params", {
            k: self.params.get(k, d.value) for k, d in self.defaults.items()})
        channels = self.factors(**self.params)
        object.__setattr__(self, "disturbances", {"d": 1} if set(channels)
                           == {1} else {f"d{i}": i for i in channels})
        super().__post_init__()

    __hash__ = Model.__hash__

    @property
    def order(self):
        """n, the number of chain-form states."""
        return self.n

    @property
    def parameters(self):
        """The physical parameters by name: `PhysicalParameter` (value,
        unit, source), the value the plant's (``params``)."""
        out = {}
        for k, d in self.defaults.items():
            value = self.params[k]
            out[k] = d if value == d.value else PhysicalParameter(
                value, d.unit, f"given (the source's {d.value:.6g} "
                f"{d.unit}: {d.source})")
        return out

    @property
    def channel_factors(self):
        """Chain-form channel i -> factor c_i, :math:`d_i = c_i w`, at the
        plant's parameters (`channels` are the channels, as a `Model`'s)."""
        return self.factors(**self.params)

    @property
    def noise(self):
        """Standard deviation of the measurement of each chain-form
        state."""
        return tuple(self.sensor_noise(**self.params))

    def _values(self, params):
        """The plant's parameters with run-time values over them."""
        if params is None:
            return self.params
        unknown = sorted(set(params) - set(self.defaults))
        if unknown:
            raise ValueError(f"params: {self.name} has no parameter "
                             f"{unknown[0]!r}; its parameters are "
                             f"{list(self.defaults)}")
        return self.params | {k: float(v) for k, v in params.items()}

    def to_chain(self, x, params=None):
        """Physical states to chain-form states.

        Parameters
        ----------
        x : array_like
            The physical states along the first axis.
        params : dict, optional
            Parameter values over the plant's.

        Returns
        -------
        ndarray
        """
        return self.chain_map(x, **self._values(params))

    def to_physical(self, x, params=None):
        """Chain-form states to physical states (`to_chain`'s inverse).

        Parameters
        ----------
        x : array_like
            The chain-form states along the first axis.
        params : dict, optional
            Parameter values over the plant's.

        Returns
        -------
        ndarray
        """
        return self.physical_map(x, **self._values(params))

    def model(self):
        """The chain form's a(x), b(x) as a `flc_blocks.Model` without
        run-time parameters, at the sources' values (flc_blocks 0.1).

        Deprecated: the plant is a `flc_blocks.Model` itself, with its
        physical parameters as run-time parameters.

        Returns
        -------
        Model
            a, b called with the states alone, their parameters at their
            defaults (the sources' values).

        Raises
        ------
        ValueError
            For a plant built with other values than the sources'.
        """
        deprecated(f"{self.name}().model()", f"{self.name}() itself: the "
                   "plant is a flc_blocks.Model, its physical parameters "
                   "run-time parameters")
        if any(self.params[k] != d.value for k, d in self.defaults.items()):
            raise ValueError(f"model(): {self.name} has parameters other "
                             "than its sources'; pass the plant itself")
        return Model(a=self.a, b=self.b, name=self.name, n=self.n,
                     disturbances=self.disturbances)

    def actuator(self, name="act"):
        """The actuator block: the limit ``u_max`` and, with ``lag``, a
        first-order lag of time constant T,

        .. math:: \\dot u_a = (\\mathrm{sat}(u) - u_a) / T

        (`flc_blocks.actuators.actuator` with ``w_act`` = 1/T and a rate
        limit 2 ``u_max`` / T that it cannot reach), else the static
        limit.

        Parameters
        ----------
        name : str
            The block's name.

        Returns
        -------
        control.NonlinearIOSystem
            Input ``u``, output ``ua``; for `flc_blocks.closed_loop`'s
            ``actuator=``.

        Examples
        --------
        >>> act = supply_vessel().actuator()
        >>> act.params["w_act"], act.dynamics(0, [0.0], [2e6]).tolist()
        (1.0, [1597440.0])
        """
        if self.lag is None:
            return _actuator_block(self.u_max, name=name)
        return _actuator_block(self.u_max, rate_max=2.0 * self.u_max
                               / self.lag, params={"w_act": 1.0 / self.lag},
                               name=name)

    def inputs(self, w, noise=None, params=None):
        """A closed loop's input signals by name, for the disturbance w.

        Parameters
        ----------
        w : array_like
            The physical disturbance over time.
        noise : array_like, optional
            Measurement noise, one row per chain-form state (inputs ``n1``,
            ``n2``, ...).
        params : dict, optional
            Parameter values over the plant's (those of the run).

        Returns
        -------
        dict
            Signal name -> samples.
        """
        d = self.chain_disturbances(w, params)
        out = {name: d[i] for name, i in self.disturbances.items()}
        if noise is not None:
            out |= {f"n{k + 1}": np.asarray(row, dtype=float)
                    for k, row in enumerate(noise)}
        return out

    def chain_disturbances(self, w, params=None):
        """The chain-form disturbances d_i = c_i w of a physical one.

        Parameters
        ----------
        w : array_like
            The physical disturbance (current in m/s, load torque in N m).
        params : dict, optional
            Parameter values over the plant's (those of the run): the
            factors c_i follow them.

        Returns
        -------
        dict
            Channel i -> d_i, for the disturbed channels.
        """
        w = np.asarray(w, dtype=float)
        factors = self.factors(**self._values(params))
        return {i: c * w for i, c in factors.items()}

    def linear(self, params=None):
        """The chain form's (A, B, E) when a(x), b(x) are linear.

        ``x' = A x + B u + E w``, E from the channels; a(x)'s coefficients
        are read off the functions at the unit vectors (so that they test
        the code of a, b themselves).

        Parameters
        ----------
        params : dict, optional
            Parameter values over the plant's.

        Returns
        -------
        (ndarray, ndarray, ndarray)
            A (n x n), B (n x 1), E (n x 1).
        """
        values = self._values(params)
        p = tuple(values.values())
        n = self.n
        A = np.diag(np.ones(n - 1), 1)
        zero = np.zeros(n)
        base = float(self.a(*zero, *p))
        for j in range(n):
            e = zero.copy()
            e[j] = 1.0
            A[n - 1, j] = float(self.a(*e, *p)) - base
            if float(self.b(*e, *p)) != float(self.b(*zero, *p)):
                raise ValueError(f"{self.name}: b(x) is not constant; the "
                                 f"plant is not linear")
        if base != 0.0:
            raise ValueError(f"{self.name}: a(0) = {base}; not linear")
        B = np.zeros((n, 1))
        B[n - 1, 0] = float(self.b(*zero, *p))
        E = np.zeros((n, 1))
        for i, c in self.factors(**values).items():
            E[i - 1, 0] = c
        return A, B, E


# -- supply vessel, surge -----------------------------------------------------

#: The source's data (MSS supply.m): length [m], gravity [m/s^2], mass
#: [kg], the bis system's surge mass and damping.
_VESSEL_L, _VESSEL_G, _VESSEL_MASS = 76.2, 9.81, 6000e3
_VESSEL_M11_BIS, _VESSEL_D11_BIS = 1.1274, 0.0358
_VESSEL_SOURCE = (f"Fossen, Sagatun, Sorensen (1996), bis-system values, "
                  f"m = {_VESSEL_MASS / 1e3:g} t, L = {_VESSEL_L} m, "
                  f"g = {_VESSEL_G} m/s^2 as in MSS CRAFT/SHIP/models/"
                  f"supply.m")
_VESSEL = {
    "M11": PhysicalParameter(_VESSEL_MASS * _VESSEL_M11_BIS, "kg",
                             "m M''11, M''11 = 1.1274: " + _VESSEL_SOURCE),
    "D11": PhysicalParameter(float(_VESSEL_MASS * np.sqrt(_VESSEL_G
                                                          / _VESSEL_L)
                                   * _VESSEL_D11_BIS), "kg/s",
                             "m sqrt(g/L) D''11, D''11 = 0.0358: "
                             + _VESSEL_SOURCE)}
#: Main propellers (MSS SIMsupply.m, PythonVehicleSimulator supply.py):
#: thrust coefficient [N/rpm^2], largest speed [rpm], speed time constant.
_PROPELLER_K, _PROPELLER_N_MAX, _PROPELLER_T = 31.2, 160.0, 1.0


def _vessel_a(x1, x2, M11=_VESSEL["M11"].value, D11=_VESSEL["D11"].value):
    return -(D11 / M11) * x2


def _vessel_b(x1, x2, M11=_VESSEL["M11"].value, D11=_VESSEL["D11"].value):
    return 1.0 / M11


def _vessel_factors(M11, D11):
    return {1: 1.0}


def _vessel_noise(M11, D11):
    return (0.2, 0.01)


def _identity(x, **params):
    return np.asarray(x, dtype=float)


def supply_vessel(params=None):
    """The supply vessel's surge with an ocean current (order 2).

    .. math:: \\dot x_1 = x_2 + V_c, \\qquad
              \\dot x_2 = -\\frac{D_{11}}{M_{11}} x_2 + \\frac{1}{M_{11}}\\tau

    x1 the north position [m], x2 the surge velocity through the water
    [m/s], u the surge thrust tau [N], the current V_c [m/s] in channel 1
    (module docstring: sources, the map and what it neglects).
    Parameters ``M11`` = :math:`6.764\\cdot 10^6` kg and ``D11`` =
    :math:`7.71\\cdot 10^4` kg/s, a surge time constant of 88 s; the
    thrust of the two main propellers, at most 1.597 MN, lags by their
    speed's time constant of 1 s (`RealPlant.actuator`).

    Parameters
    ----------
    params : dict, optional
        Values of ``M11``, ``D11`` over the sources' (a heavier vessel of
        the same hull: both times the mass ratio, the bis scaling).

    Returns
    -------
    RealPlant
        The plant, a `flc_blocks.Model`.

    Examples
    --------
    >>> p = supply_vessel()
    >>> round(p.params["M11"]), round(p.params["D11"])
    (6764400, 77071)
    >>> p.channel_factors, p.u_max, p.lag
    ({1: 1.0}, 1597440.0, 1.0)
    >>> supply_vessel(params={"M11": 7e6}).parameters["M11"].value
    7000000.0
    """
    return RealPlant(
        name="supply_vessel", n=2, a=_vessel_a, b=_vessel_b,
        params={} if params is None else params, defaults=_VESSEL,
        state_doc=("x1: north position x_N [m]",
                   "x2: surge velocity through the water u_r [m/s]"),
        u="surge thrust tau [N]",
        u_max=2 * _PROPELLER_K * _PROPELLER_N_MAX ** 2, lag=_PROPELLER_T,
        disturbance="ocean current V_c [m/s]", factors=_vessel_factors,
        sensor_noise=_vessel_noise, chain_map=_identity,
        physical_map=_identity,
        sources={
            "M11, D11": _VESSEL_SOURCE,
            "current in the kinematics": "Fossen (2012), IFAC MCMC",
            "u_max": "MSS CRAFT/SHIP/SIMsupply.m lines 49-53, "
                     "PythonVehicleSimulator vehicles/supply.py lines "
                     "106-129: two main propellers, thrust 31.2 |n| n N "
                     "(n in rpm) up to 160 rpm, 2 x 31.2 x 160^2 N in "
                     "surge; the tunnel thrusters push sideways",
            "lag": "MSS SIMsupply.m line 46, PythonVehicleSimulator "
                   "supply.py line 105: propeller-speed time constant "
                   "T_n = 1 s; assumed: the thrust lags by it (first "
                   "order, exact for small changes about a running "
                   "propeller)",
            "noise": "assumed: differential GNSS 0.2 m, speed log "
                     "0.01 m/s (standard deviations)"})


def supply_vessel_neglected_force(T, current):
    """The surge force the model neglects for a varying current, m dVc/dt.

    Parameters
    ----------
    T : array_like
        Times [s].
    current : array_like
        The current V_c at the times [m/s].

    Returns
    -------
    ndarray
        :math:`m \\dot V_c` [N] (numerical derivative), m the source's
        rigid-body mass.

    Examples
    --------
    >>> T = np.linspace(0.0, 100.0, 101)
    >>> round(float(supply_vessel_neglected_force(T, 0.001 * T).max()), 6)
    6000.0
    """
    return _VESSEL_MASS * np.gradient(np.asarray(current, dtype=float),
                                      np.asarray(T, dtype=float))


# -- DC-motor position servo ---------------------------------------------------

_MOTOR_SOURCE = ("Control Tutorials for MATLAB and Simulink, DC Motor "
                 "Position: System Modeling")
_MOTOR = {
    "J_m": PhysicalParameter(3.2284e-6, "kg m^2", "rotor inertia J: "
                             + _MOTOR_SOURCE),
    "B_m": PhysicalParameter(3.5077e-6, "N m s", "viscous friction b: "
                             + _MOTOR_SOURCE),
    "K_m": PhysicalParameter(0.0274, "N m/A", "torque and back-emf "
                             "constant K = K_t = K_e: " + _MOTOR_SOURCE),
    "R_m": PhysicalParameter(4.0, "Ohm", "armature resistance R: "
                             + _MOTOR_SOURCE),
    "L_m": PhysicalParameter(2.75e-6, "H", "armature inductance L: "
                             + _MOTOR_SOURCE)}
_J, _BV, _K, _R, _L = (_MOTOR[k].value for k in _MOTOR)


def _motor_a(x1, x2, x3, J_m=_J, B_m=_BV, K_m=_K, R_m=_R, L_m=_L):
    return -(B_m / J_m + R_m / L_m) * x3 \
        - (R_m * B_m + K_m * K_m) / (J_m * L_m) * x2


def _motor_b(x1, x2, x3, J_m=_J, B_m=_BV, K_m=_K, R_m=_R, L_m=_L):
    return K_m / (J_m * L_m)


def _motor_factors(J_m, B_m, K_m, R_m, L_m):
    """d2 = -T_L / J, d3 = (b / J^2) T_L."""
    return {2: -1.0 / J_m, 3: B_m / J_m ** 2}


def _motor_noise(J_m, B_m, K_m, R_m, L_m):
    """Encoder quantization q/sqrt(12), rate, current sensor K 1 mA / J."""
    return (float(2 * np.pi / 8000 / np.sqrt(12)), 0.05, K_m * 1e-3 / J_m)


def _motor_to_chain(x, J_m, B_m, K_m, R_m, L_m):
    """(theta, omega, i) -> (x1, x2, x3)."""
    theta, omega, i = np.asarray(x, dtype=float)
    return np.array([theta, omega, (K_m * i - B_m * omega) / J_m])


def _motor_to_physical(x, J_m, B_m, K_m, R_m, L_m):
    """(x1, x2, x3) -> (theta, omega, i)."""
    x1, x2, x3 = np.asarray(x, dtype=float)
    return np.array([x1, x2, (J_m * x3 + B_m * x2) / K_m])


def dc_motor(params=None):
    """The DC-motor position servo with a load torque (order 3).

    .. math:: \\dot x_1 = x_2, \\quad \\dot x_2 = x_3 - \\frac{T_L}{J},
              \\quad \\dot x_3 = a(x) + \\frac{K}{JL} V + \\frac{b}{J^2} T_L

    x1 the shaft angle [rad], x2 its rate [rad/s], x3 = (K i - b omega)/J
    [rad/s^2], u the armature voltage V [V], the load torque T_L [N m] in
    channels 2 and 3 (module docstring: sources and the derivation).
    Parameters ``J_m``, ``B_m``, ``K_m``, ``R_m``, ``L_m`` (J, b, K, R, L
    there).

    Parameters
    ----------
    params : dict, optional
        Parameter values over the source's.

    Returns
    -------
    RealPlant
        The plant, a `flc_blocks.Model`; ``u_max`` = 12 V (assumed).

    Examples
    --------
    >>> p = dc_motor()
    >>> p.to_chain([0.0, 0.0, 1.0]).round(1).tolist()     # 1 A, at rest
    [0.0, 0.0, 8487.2]
    >>> {i: float(f"{c:.4g}") for i, c in p.channel_factors.items()}
    {2: -309800.0, 3: 336500.0}
    >>> heavy = dc_motor(params={"J_m": 2 * 3.2284e-6})
    >>> {i: float(f"{c:.4g}") for i, c in heavy.channel_factors.items()}
    {2: -154900.0, 3: 84140.0}
    """
    return RealPlant(
        name="dc_motor", n=3, a=_motor_a, b=_motor_b,
        params={} if params is None else params, defaults=_MOTOR,
        state_doc=("x1: shaft angle theta [rad]",
                   "x2: shaft rate omega [rad/s]",
                   "x3: (K i - b omega)/J, acceleration without load "
                   "[rad/s^2]"),
        u="armature voltage V [V]", u_max=12.0,
        disturbance="load torque T_L [N m]", factors=_motor_factors,
        sensor_noise=_motor_noise, chain_map=_motor_to_chain,
        physical_map=_motor_to_physical,
        sources={
            "J_m, B_m, K_m, R_m, L_m": _MOTOR_SOURCE,
            "u_max": "assumed: a 12 V supply",
            "noise": "assumed: 8000-count encoder (quantization "
                     "q/sqrt(12)), 0.05 rad/s rate, 1 mA current sensor "
                     "(K 1 mA / J in x3)"})


#: The plants by name.
PLANTS = {"supply_vessel": supply_vessel, "dc_motor": dc_motor}

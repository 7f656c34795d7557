"""API guards, as python-control has them: every public function documents
its arguments and takes at most 10 of them; every factory takes tuning
through ``params=`` (checked by the parameter schema) and python-control's
naming keywords through ``**kwargs``, and rejects unknown ones by name; every
0.1 spelling of docs/migration.md still builds the same system, with a
DeprecationWarning naming the new call."""

import importlib
import inspect
import math
import pkgutil
import warnings
from pathlib import Path

import control as ct
import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks.derivatives import higher_order_observer, hodo
from flc_blocks.learners import adaptive_integrator, consequent_learner, \
    sign_integrator
from flc_blocks.parameters import check, lookup
from flc_blocks.sldo import learner_scaling, scaled_learner

M = fb.paper_model()

#: The verbs and blocks of 0.2 that a user calls as ``fb.<name>``.
NEW = ("controller", "sample", "measurement_noise", "perturbed_plant",
       "scaled_learner", "Controller", "ClosedLoop")

#: Public functions kept for 0.1's code only: each warns when called
#: (test_deprecated_functions_warn), its docstring names the new call.
DEPRECATED = {"sensor": lambda: fb.sensor(),
              "learner_loop": lambda: fb.learner_loop(sign_integrator())}

PUBLIC = [getattr(fb, name) for name in dict.fromkeys(fb.__all__ + list(NEW))
          if inspect.isfunction(getattr(fb, name))]
CURRENT = [fn for fn in PUBLIC if fn.__name__ not in DEPRECATED]


def test_new_verbs_are_exported():
    """``from flc_blocks import *`` gives the 0.2 verbs (fb.<name> does,
    through the lazy import)."""
    for name in NEW:
        assert getattr(fb, name) is not None
    missing = [name for name in NEW if name not in fb.__all__]
    assert not missing, f"not in flc_blocks.__all__: {missing}"


@pytest.mark.parametrize("fn", CURRENT, ids=lambda f: f.__name__)
def test_arguments_are_documented(fn):
    doc = inspect.getdoc(fn) or ""
    assert doc, f"{fn.__name__} has no docstring"
    for name, par in inspect.signature(fn).parameters.items():
        if par.kind in (par.VAR_POSITIONAL, par.VAR_KEYWORD):
            continue
        assert name in doc, f"{fn.__name__}: argument '{name}' undocumented"


@pytest.mark.parametrize("name", DEPRECATED)
def test_deprecated_functions_warn(name):
    """A deprecated function says so in its docstring and warns, naming the
    call to write instead."""
    doc = inspect.getdoc(getattr(fb, name))
    assert "deprecated" in doc
    with pytest.warns(DeprecationWarning, match="goes in flc_blocks 0.3; "
                                                "write "):
        DEPRECATED[name]()


# -- how many parameters a callable takes ------------------------------------

#: python-control's signatures, kept (control.input_output_response's).
_OWN_SIGNATURE = ("simulate", "simulate_batch")


def _callables():
    """Every public callable: flc_blocks.__all__ (functions and classes, not
    its warning) and the new verbs, and the functions in the __all__ of
    each of its modules."""
    found = {}
    for name in dict.fromkeys(fb.__all__ + list(NEW)):
        obj = getattr(fb, name)
        if callable(obj) and not (isinstance(obj, type) and
                                  issubclass(obj, Warning)):
            found[f"flc_blocks.{name}"] = obj
    for info in pkgutil.walk_packages(fb.__path__, "flc_blocks."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name, None)
            if inspect.isfunction(obj) and obj.__name__ == name and \
                    obj not in found.values():
                found[f"{module.__name__}.{name}"] = obj
    return found


CALLABLES = _callables()


def n_parameters(fn):
    """Positional and keyword parameters, not *args or **kwargs (a class:
    its constructor's, without self)."""
    return sum(p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
               for p in inspect.signature(fn).parameters.values())


#: Records, not verbs: their fields are their data, given by the
#: toolbox's factories (the real plants, `fb.dc_motor()`, ...) and by the
#: command line (a study's settings), not keywords that capabilities add.
_RECORDS = ("flc_blocks.RealPlant", "flc_blocks.Study")


def test_records_are_frozen_data():
    """The records exempt from the count are frozen dataclasses."""
    import dataclasses
    for name in _RECORDS:
        cls = CALLABLES[name]
        assert dataclasses.is_dataclass(cls)
        assert cls.__dataclass_params__.frozen, name


@pytest.mark.parametrize("name", [
    name for name in CALLABLES if name.rsplit(".", 1)[1] not in
    _OWN_SIGNATURE and name not in _RECORDS])
def test_at_most_ten_parameters(name):
    """No public callable takes more than 10 parameters (issue 33; simulate
    and simulate_batch keep python-control's signature)."""
    assert n_parameters(CALLABLES[name]) <= 10, \
        f"{name}{inspect.signature(CALLABLES[name])}"


def test_the_loop_call_takes_at_most_eight():
    assert n_parameters(fb.closed_loop) <= 8
    assert n_parameters(fb.controller) <= 8
    assert n_parameters(fb.sample) <= 4
    # the count is of what a signature declares, not of *args, **kwargs
    assert n_parameters(lambda a, b=1, *c, d, **e: None) == 3


# -- factories ---------------------------------------------------------------

def _passthrough(t, x, u, p, y):
    y[0] = u[0]


#: Every factory taking **kwargs, with the arguments it needs.
FACTORIES = {
    fb.plant: (M,), fb.bndo: (M,), fb.flc: (M,), fb.flc_i: (M,),
    fb.flc_bndo: (M,), fb.flc_sldo: (M,), fb.smc_do: (M,),
    fb.measurement_noise: (), fb.t2nfs: (), fb.differentiator: (),
    fb.conventional_law: (), fb.sldo: (M,),
    fb.sign_integrator: (), fb.adaptive_integrator: (),
    fb.consequent_learner: (), fb.levant_differentiator: (),
    fb.hodo: (M,), higher_order_observer: (M,),
    fb.actuator: (1.0,), fb.transport_delay: (0.1,), fb.sample_hold: (),
    fb.quantizer: (0.1,), fb.model_error: (M,),
    fb.closed_loop: ("flc",),
}
#: The blocks' own keywords each needs (sample_hold's step, always given).
FACTORY_KW = {fb.sample_hold: {"dt": 0.001}}
#: The arguments of a system with parameters, where FACTORIES' has none,
#: and the design verb (no **kwargs, but params=).
WITH_PARAMS = {fb.closed_loop: ("flc-bndo",), fb.controller: ("flc-sldo",)}
TUNED = list(FACTORIES) + [fb.controller]


def make(fn, **kw):
    return fn(*FACTORIES[fn], **(FACTORY_KW.get(fn, {}) | kw))


@pytest.mark.parametrize("fn", list(FACTORIES) + [fb.block],
                         ids=lambda f: f.__name__)
def test_unknown_keywords_rejected(fn):
    """A misspelt keyword raises TypeError naming the factory and the
    keyword (not python-control's raw tuple)."""
    if fn is fb.block:
        call = lambda: fb.block(fb.Kernel(lambda jit: (None, _passthrough)),
                                inputs=["a"], outputs=["b"], name="b",
                                not_a_keyword=1)
    else:
        call = lambda: make(fn, not_a_keyword=1)
    with pytest.raises(TypeError, match=rf"{fn.__name__}.*not_a_keyword"):
        call()


@pytest.mark.parametrize("fn", list(FACTORIES), ids=lambda f: f.__name__)
def test_factories_take_python_control_keywords(fn):
    """name and params in every factory's signature; python-control's
    naming keywords through **kwargs, never as named parameters; the time
    base dt through them too (a discrete block), but for closed_loop, whose
    discretization is the verb `flc_blocks.sample`."""
    pars = inspect.signature(fn).parameters
    assert {"name", "params"} <= set(pars)
    assert any(p.kind == p.VAR_KEYWORD for p in pars.values())
    assert not {"inputs", "outputs", "states", "dt"} & set(pars)
    plain = make(fn)
    names = {"inputs": [f"i{k}" for k in range(plain.ninputs)],
             "outputs": [f"o{k}" for k in range(plain.noutputs)]}
    if plain.nstates:
        names["states"] = [f"s{k}" for k in range(plain.nstates)]
    renamed = make(fn, name="renamed", **names)
    assert renamed.name == "renamed"
    assert (renamed.input_labels, renamed.output_labels) == \
        (names["inputs"], names["outputs"])
    if plain.nstates:
        assert renamed.state_labels == names["states"]
    if fn is not fb.closed_loop:     # its dt= is 0.1's (MIGRATION)
        assert make(fn, dt=0.01).dt == 0.01


def _params_of(fn):
    sys = fn(*WITH_PARAMS[fn]) if fn in WITH_PARAMS else make(fn)
    return sys.params, (lambda **kw: fn(*WITH_PARAMS[fn], **kw)) \
        if fn in WITH_PARAMS else (lambda **kw: make(fn, **kw))


@pytest.mark.parametrize("fn", TUNED, ids=lambda f: f.__name__)
def test_every_parameter_is_in_the_schema(fn):
    """Each parameter a factory's block has is in the schema
    (`flc_blocks.parameters`), with its default there where the schema
    gives one and the block has no reason to differ (the plant's, the
    hardware's own values are given to their factories)."""
    params, _ = _params_of(fn)
    for name, value in params.items():
        declared = lookup(name)
        assert declared is not None, f"{fn.__name__}: {name} undeclared"
        if declared.name == name and declared.default is not None:
            assert value == declared.default, (fn.__name__, name, value)


@pytest.mark.parametrize("fn", TUNED, ids=lambda f: f.__name__)
def test_params_keyword_checked(fn):
    """params= takes a dict (else TypeError naming params) of the block's
    own parameters (else ValueError naming the unknown one)."""
    params, build = _params_of(fn)
    with pytest.raises(ValueError, match="not_a_param"):
        build(params={"not_a_param": 1.0})
    with pytest.raises(TypeError, match="params"):
        build(params=[1.0])
    if params:
        name = next(iter(params))
        assert build(params={name: params[name]}).params[name] == \
            params[name]


def _bad_value(name):
    """A value the schema's rule for ``name`` refuses, or NaN for a rule
    that every real number keeps."""
    for value in (-1.0, 0.0, 0.5):
        try:
            check(name, value)
        except ValueError:
            return value
    return math.nan


@pytest.mark.parametrize("fn", TUNED, ids=lambda f: f.__name__)
def test_bad_parameter_values_and_types_named(fn):
    """Every parameter of every factory: a value breaking its rule (or not
    finite) is a ValueError naming it, a string a TypeError naming it."""
    params, build = _params_of(fn)
    for name in params:
        for value in (_bad_value(name), math.nan, math.inf):
            with pytest.raises(ValueError, match=rf"\b{name}\b"):
                build(params={name: value})
        with pytest.raises(TypeError, match=rf"\b{name}\b"):
            build(params={name: "1"})


#: Public functions with their own keyword tests (tests/test_simulate.py,
#: tests/test_reproduce.py, tests/test_learners.py, tests/test_own_plant.py,
#: tests/test_analysis.py); initial_state takes the plant's state by name
#: (tests/test_validation.py).
_OWN_TESTS = ("simulate", "simulate_batch", "program_info", "reproduce",
              "learner_loop", "initial_state", "sensor", "paper_equation")


@pytest.mark.parametrize("fn", PUBLIC, ids=lambda f: f.__name__)
def test_every_kwargs_is_tested(fn):
    """A public function taking **kwargs is in FACTORIES (so it is tested
    above) or has its own tests."""
    takes = any(p.kind == p.VAR_KEYWORD
                for p in inspect.signature(fn).parameters.values())
    if takes:
        assert fn in FACTORIES or fn.__name__ in _OWN_TESTS, \
            f"add {fn.__name__} to FACTORIES"


def test_submodules_are_attributes_of_a_fresh_import():
    """``fb.analysis.held_states`` works right after ``import flc_blocks``
    (the package imports lazily; a submodule is imported when named)."""
    import subprocess
    import sys
    code = ("import flc_blocks as fb; print(fb.analysis.held_states.__name__,"
            " fb.metrics.__name__)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["held_states", "flc_blocks.metrics"]


@pytest.mark.parametrize("fn", list(FACTORIES), ids=lambda f: f.__name__)
def test_singular_naming_keywords(fn):
    """python-control's ``input=``, ``output=`` (and ``state=``) rename a
    block as ``inputs=``, ``outputs=``, ``states=`` do (control.nlsys
    takes both spellings); both at once is refused, as control does."""
    plain = make(fn)
    first_in, first_out = plain.input_labels[0], plain.output_labels[0]
    renamed = make(fn, input={first_in: "w_in"}, output={first_out: "w_out"})
    assert renamed.input_labels == ["w_in"] + plain.input_labels[1:]
    assert renamed.output_labels == ["w_out"] + plain.output_labels[1:]
    if plain.nstates:
        first_state = plain.state_labels[0]
        assert make(fn, state={first_state: "w_x"}).state_labels[0] == "w_x"
    with pytest.raises(TypeError, match="conflicting keywords 'input' and "
                                        "'inputs'"):
        make(fn, input={first_in: "a"}, inputs={first_in: "b"})
    assert ct.nlsys(None, lambda t, x, u, p: u, input="a",
                    output="b").input_labels == ["a"]


# -- the 0.1 spellings (docs/migration.md) -----------------------------------

OWN = fb.Model(a=lambda x1, x2: -x1 - 2.0 * x2, b=lambda x1, x2: 2.0,
               name="own")
TRUE = fb.Model(a=lambda x1, x2: -x1 - x2 + 0.3 * np.cos(x1),
                b=lambda x1, x2: 1.2, name="true")
_C = ([-1.0, 1.0], [-1.0, 1.0])
_F = [[0.1, 0.2], [0.3, 0.4]]
_SLDO_PARAMS = {"l1": 6.0, "eta": 8.0, "l2": 1.0, "wf": 40.0, "zeta": 0.8}
_LEVANT = {"L": 30.0, "h": 0.02, "lam0": 1.2, "lam1": 1.6, "lam2": 2.1}
_SCALES = {"xi1_scale": 2.0, "xi2_scale": 3.0, "tau_scale": 4.0}


def _scaling_blocks(old):
    """learner_scaling's two blocks, against scaled_learner's outer two."""
    if old:
        return learner_scaling(2.0, 3.0, 4.0)
    parts = scaled_learner(params=_SCALES).parts
    return parts[0], parts[-1]



#: docs/migration.md's first column -> (old call, new call, what the
#: warning names of the new call), each old spelling of the row.
MIGRATION = {
    '`closed_loop("flc-bndo", l1=6.0)`': [
        (lambda: fb.closed_loop("flc-bndo", l1=6.0),
         lambda: fb.closed_loop("flc-bndo", params={"l1": 6.0}),
         "params={'l1': 6.0}")],
    '`closed_loop(kind, model=m)`': [
        (lambda: fb.closed_loop("flc-bndo", model=OWN),
         lambda: fb.closed_loop("flc-bndo", OWN), "controller('flc-bndo', "
                                                  "model)")],
    '`closed_loop(kind, model=m, plant_model=p)`': [
        (lambda: fb.closed_loop("flc-bndo", model=OWN, plant_model=TRUE),
         lambda: fb.closed_loop(fb.controller("flc-bndo", OWN), TRUE),
         "closed_loop(controller('flc-bndo', model), plant)")],
    '`closed_loop(kind, noise=True)`': [
        (lambda: fb.closed_loop("flc-sldo", noise=True),
         lambda: fb.closed_loop("flc-sldo", sensor=fb.measurement_noise(2)),
         "sensor=[measurement_noise(2)")],
    '`closed_loop(kind, sensor=0.01)`': [
        (lambda: fb.closed_loop("flc-bndo", sensor=0.01),
         lambda: fb.closed_loop("flc-bndo", sensor=fb.quantizer(0.01)),
         "quantizer(0.01)")],
    '`closed_loop(kind, noise=True, sensor=0.01)`': [
        (lambda: fb.closed_loop("flc-bndo", noise=True, sensor=0.01),
         lambda: fb.closed_loop("flc-bndo", sensor=[
             fb.measurement_noise(2), fb.quantizer(0.01)]),
         "sensor=[measurement_noise(2)")],
    '`closed_loop(kind, dt=0.001)`': [
        (lambda: fb.closed_loop("flc-sldo", dt=0.001),
         lambda: fb.sample(fb.closed_loop("flc-sldo"), 0.001),
         "sample(closed_loop('flc-sldo'), 0.001)")],
    '`closed_loop(kind, dt=h, rate=r)`': [
        (lambda: fb.closed_loop("flc-bndo", dt=0.001, rate=100, delay=0.01,
                                actuator=4.0),
         lambda: fb.sample(fb.closed_loop("flc-bndo", actuator=4.0,
                                          delay=0.01), 0.001, rate=100),
         "0.001, rate=100)")],
    '`closed_loop(kind, dt=h, sampled=True)`': [
        (lambda: fb.closed_loop("flc-bndo", dt=0.001, sampled=True),
         lambda: fb.sample(fb.closed_loop("flc-bndo"), 0.001,
                           per_block=True),
         "sample(closed_loop('flc-bndo'), 0.001, per_block=True)")],
    '`closed_loop(kind, applied_u=True, ...)`': [
        (lambda: fb.closed_loop("flc-i", applied_u=True, actuator=2.0),
         lambda: fb.closed_loop(fb.controller("flc-i", applied_u=True),
                                actuator=2.0),
         "controller('flc-i', applied_u=True)")],
    '`closed_loop(kind, plant_error=(ea, eb))`': [
        (lambda: fb.closed_loop("flc-bndo", plant_error=(0.3, -0.2)),
         lambda: fb.closed_loop("flc-bndo", fb.perturbed_plant(
             M, params={"eps_a": 0.3, "eps_b": -0.2})),
         "perturbed_plant(model, params={'eps_a'")],
    '`closed_loop("flc-sldo", learner=L)`, `learner_loop(L)`': [
        (lambda: fb.closed_loop("flc-sldo", learner=sign_integrator()),
         lambda: fb.closed_loop(fb.controller("flc-sldo",
                                              learner=sign_integrator())),
         "controller('flc-sldo', learner="),
        (lambda: fb.learner_loop(sign_integrator()),
         lambda: fb.closed_loop(fb.controller("flc-sldo",
                                              learner=sign_integrator())),
         "controller('flc-sldo', model, learner=learner")],
    '`closed_loop("flc-sldo", derivative="levant", L=30)`': [
        (lambda: fb.closed_loop("flc-sldo", derivative="levant", L=30.0),
         lambda: fb.closed_loop(fb.controller(
             "flc-sldo", front=fb.levant_differentiator(
                 params={"L": 30.0}))),
         "front=")],
    '`closed_loop("flc-sldo", derivative="hodo", wo=20)`': [
        (lambda: fb.closed_loop("flc-sldo", derivative="hodo", wo=20.0),
         lambda: fb.closed_loop(fb.controller("flc-sldo",
                                              front=hodo(M, 20.0))),
         "front="),
        (lambda: fb.closed_loop("flc-sldo", derivative="hodo", wo=20.0),
         lambda: fb.closed_loop(fb.controller("flc-sldo-hodo",
                                              params={"wo": 20.0})),
         "front="),
        (lambda: fb.closed_loop("flc-sldo", derivative="hodo", wo=20.0),
         lambda: fb.closed_loop("flc-sldo-hodo", params={"wo": 20.0}),
         "front=")],
    '`closed_loop("flc-sldo", type2=False)`': [
        (lambda: fb.closed_loop("flc-sldo", type2=False),
         lambda: fb.closed_loop(fb.controller(
             "flc-sldo", learner=fb.t2nfs(type2=False))),
         "controller('flc-sldo', learner=")],
    '`closed_loop(kind, scaled_learner=True, params={"xi1_scale": S})`': [
        (lambda: fb.closed_loop("flc-sldo", scaled_learner=True,
                                params={"xi1_scale": 2.0}),
         lambda: fb.closed_loop(fb.controller(
             "flc-sldo", learner=scaled_learner(params={"xi1_scale": 2.0}))),
         "params={'xi1_scale': 2.0}")],
    '`closed_loop(kind, l=(l1, l2))`': [
        (lambda: fb.closed_loop("flc-bndo", l=(6.0, 1.0)),
         lambda: fb.closed_loop("flc-bndo", params={"l1": 6.0, "l2": 1.0}),
         "params={'l1': 6.0, 'l2': 1.0}")],
    '`initial_state(loop)`': [
        (lambda: fb.initial_state(fb.closed_loop("flc-sldo")),
         lambda: fb.initial_state(fb.closed_loop("flc-sldo"), 1.0, 1.0),
         "initial_state(loop, 1.0, 1.0)")],
    '`sensor(n=2)` (the noise adder)': [
        (lambda: fb.sensor(n=2), lambda: fb.measurement_noise(2),
         "measurement_noise(n)")],
    '`flc(model, 4.0, 6.0)`, `flc(model, k1=4.0)`, `flc(model, gains=[...])`':
        [(lambda: fb.flc(M, 4.0, 6.0),
          lambda: fb.flc(M, params={"k1": 4.0, "k2": 6.0}),
          "params={'k1': 4.0, 'k2': 6.0}"),
         (lambda: fb.flc(M, k1=4.0), lambda: fb.flc(M, params={"k1": 4.0}),
          "params={'k1': 4.0}"),
         (lambda: fb.flc(M, gains=[4.0, 6.0]),
          lambda: fb.flc(M, params={"k1": 4.0, "k2": 6.0}),
          "params={'k1': 4.0, 'k2': 6.0}")],
    '`flc_i(model, k1, k2, ki, t_aw=0.5)`': [
        (lambda: fb.flc_i(M, 4.0, 6.0, 2.0, anti_windup=True, t_aw=0.5),
         lambda: fb.flc_i(M, anti_windup=True, params={
             "k1": 4.0, "k2": 6.0, "ki": 2.0, "t_aw": 0.5}),
         "params={'k1': 4.0, 'k2': 6.0, 'ki': 2.0}")],
    '`bndo(model, 6.0, 1.0)`, `bndo(model, gains=row)`, '
    '`bndo(model, l=(6, 1))`': [
        (lambda: fb.bndo(M, 6.0, 1.0),
         lambda: fb.bndo(M, params={"l1": 6.0, "l2": 1.0}),
         "params={'l1': 6.0, 'l2': 1.0}"),
        (lambda: fb.bndo(M, gains=[6.0, 1.0]),
         lambda: fb.bndo(M, params={"l1": 6.0, "l2": 1.0}),
         "params={'l1': 6.0, 'l2': 1.0}"),
        (lambda: fb.bndo(M, l=(6.0, 1.0)),
         lambda: fb.bndo(M, params={"l1": 6.0, "l2": 1.0}),
         "params={'l1': 6.0, 'l2': 1.0}")],
    '`sldo(model, l1, eta, l2=..., wf=..., zeta=...)`': [
        (lambda: fb.sldo(M, 6.0, 8.0, l2=1.0, wf=40.0, zeta=0.8),
         lambda: fb.sldo(M, params=_SLDO_PARAMS), "params={'l1'"),
        (lambda: fb.sldo(M, l1=6.0, eta=8.0, l2=1.0, wf=40.0, zeta=0.8),
         lambda: fb.sldo(M, params=_SLDO_PARAMS),
         "params={'l1': 6.0, 'eta': 8.0, 'l2': 1.0, 'wf': 40.0, "
         "'zeta': 0.8}")],
    '`sldo(model, derivative="hodo", wo=20)`': [
        (lambda: fb.sldo(M, derivative="hodo", wo=20.0),
         lambda: fb.sldo(M, front=hodo(M, 20.0)),
         "front=hodo(model, wo=20.0)")],
    '`sldo(model, derivative="levant", L=30)`': [
        (lambda: fb.sldo(M, derivative="levant", L=30.0),
         lambda: fb.sldo(M, front=fb.levant_differentiator(),
                         params={"L": 30.0}),
         "front=levant_differentiator()")],
    '`sldo(model, derivative=block)`': [
        (lambda: fb.sldo(M, derivative=fb.levant_differentiator()),
         lambda: fb.sldo(M, front=fb.levant_differentiator()),
         "front=block")],
    '`sldo(model, scaled_learner=True, params={...})`': [
        (lambda: fb.sldo(M, scaled_learner=True, params={"tau_scale": 2.0}),
         lambda: fb.sldo(M, learner=scaled_learner(
             params={"tau_scale": 2.0})),
         "learner=scaled_learner(")],
    '`learner_scaling(S1, S2, St)`': [
        (lambda: _scaling_blocks(True), lambda: _scaling_blocks(False),
         "scaled_learner(learner, params=")],
    '`differentiator(wf, zeta)`': [
        (lambda: fb.differentiator(40.0, 0.8),
         lambda: fb.differentiator(params={"wf": 40.0, "zeta": 0.8}),
         "params={'wf': 40.0, 'zeta': 0.8}")],
    '`conventional_law(eta, l1)`': [
        (lambda: fb.conventional_law(8.0, 6.0),
         lambda: fb.conventional_law(params={"eta": 8.0, "l1": 6.0}),
         "params={'eta': 8.0, 'l1': 6.0}")],
    '`t2nfs(alpha, n_mf, q0=..., centres=..., sigma_bounds=...)`': [
        (lambda: fb.t2nfs(0.1, (2, 2), q0=0.4, centres=_C,
                          sigma_bounds=(0.01, 5.0)),
         lambda: fb.t2nfs(n_mf=(2, 2), initial={"q0": 0.4, "centres": _C},
                          guards={"sigma_bounds": (0.01, 5.0)},
                          params={"alpha": 0.1}),
         "params={'alpha': 0.1}")],
    '`sign_integrator(alpha)`': [
        (lambda: sign_integrator(0.1),
         lambda: sign_integrator(params={"alpha": 0.1}),
         "params={'alpha': 0.1}")],
    '`adaptive_integrator(alpha0, gamma)`': [
        (lambda: adaptive_integrator(0.1, 0.5),
         lambda: adaptive_integrator(0.1, params={"gamma": 0.5}),
         "params={'gamma': 0.5}")],
    '`consequent_learner(alpha, n_mf, q0=..., consequents=...)`': [
        (lambda: consequent_learner(0.1, (2, 2), q0=0.4, consequents=_F),
         lambda: consequent_learner(n_mf=(2, 2), initial={
             "q0": 0.4, "consequents": _F}, params={"alpha": 0.1}),
         "params={'alpha': 0.1}")],
    '`levant_differentiator(L, h=..., lambdas=...)`': [
        (lambda: fb.levant_differentiator(30.0, h=0.02,
                                          lambdas=(1.2, 1.6, 2.1)),
         lambda: fb.levant_differentiator(params=_LEVANT),
         "'lam0': 1.2, 'lam1': 1.6, 'lam2': 2.1}")],
    '`hodo(model, wo, l1=..., gains=..., tau_lag=...)`': [
        (lambda: hodo(M, 20.0, l1=6.0, gains=(60.0, 1200.0, 7000.0),
                      tau_lag=0.02),
         lambda: hodo(M, 20.0, params={"l1": 6.0, "a0": 60.0, "a1": 1200.0,
                                       "a2": 7000.0, "tau_lag": 0.02}),
         "'a0': 60.0")],
    '`higher_order_observer(model, gains=...)`': [
        (lambda: higher_order_observer(M, gains=[30.0, 300.0, 1000.0]),
         lambda: higher_order_observer(M, params={
             "a0": 30.0, "a1": 300.0, "a2": 1000.0}),
         "params={'a0': 30.0, 'a1': 300.0, 'a2': 1000.0}")],
    '`smc_do(model, c, k, boundary=phi)`': [
        (lambda: fb.smc_do(M, 2.0, 3.0, boundary=0.2),
         lambda: fb.smc_do(M, params={"c_s": 2.0, "k_s": 3.0, "phi_s": 0.2}),
         "params={'c_s': 2.0, 'k_s': 3.0, 'phi_s': 0.2}")],
    '`actuator(u_max, w_act=...)`': [
        (lambda: fb.actuator(2.0, rate_max=10.0, w_act=100.0),
         lambda: fb.actuator(2.0, rate_max=10.0, params={"w_act": 100.0}),
         "params={'w_act': 100.0}")],
    '`sample_hold(n, delay=k)`': [
        (lambda: fb.sample_hold(4, delay=2, dt=0.001),
         lambda: fb.sample_hold(4, n_delay=2, dt=0.001), "n_delay=k"),
        (lambda: fb.sample_hold(4, delay=2),
         lambda: fb.sample_hold(4, n_delay=2, dt=True), "n_delay=k")],
    '`model_error(model, ea, eb)`': [
        (lambda: fb.model_error(M, 0.3, -0.2),
         lambda: fb.model_error(M, params={"eps_a": 0.3, "eps_b": -0.2}),
         "params={'eps_a': 0.3, 'eps_b': -0.2}")],
}


def test_every_row_of_the_migration_table_is_checked():
    text = (Path(__file__).parents[1] / "docs" / "migration.md").read_text()
    rows = [line.split(" | ")[0].removeprefix("| ")
            for line in text.splitlines() if line.startswith("| `")]
    assert len(rows) == len(set(rows))
    assert set(rows) == set(MIGRATION)


def _same_system(old, new):
    """The same signals, states, parameters and time base, and the same
    derivative (or update) and output at a point, bit for bit."""
    if isinstance(new, np.ndarray):
        np.testing.assert_array_equal(old, new)
        return
    if isinstance(new, tuple):
        for a, b in zip(old, new, strict=True):
            _same_system(a, b)
        return
    for attr in ("input_labels", "output_labels", "state_labels", "dt"):
        assert getattr(old, attr) == getattr(new, attr), attr
    assert dict(old.params) == dict(new.params)
    x = np.linspace(-0.3, 0.4, old.nstates)
    u = np.linspace(0.2, -0.1, old.ninputs)
    if old.nstates:
        np.testing.assert_array_equal(old.dynamics(0.1, x, u),
                                      new.dynamics(0.1, x, u))
    np.testing.assert_array_equal(old.output(0.1, x, u),
                                  new.output(0.1, x, u))


@pytest.mark.parametrize("old, new, named", [
    case for row in MIGRATION.values() for case in row],
    ids=[f"{row}-{i}" for row, cases in MIGRATION.items()
         for i in range(len(cases))])
def test_old_spelling_warns_and_builds_the_same_system(old, new, named):
    """Each 0.1 spelling: a DeprecationWarning that names the new call, and
    the system the new spelling builds (which warns nothing)."""
    with pytest.warns(DeprecationWarning) as record:
        built = old()
    messages = [str(w.message) for w in record
                if issubclass(w.category, DeprecationWarning)]
    assert all("goes in flc_blocks 0.3; write " in m for m in messages)
    assert any(named in m for m in messages), messages
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        want = new()
    _same_system(built, want)


def test_sampled_true_is_per_block():
    """0.1's closed_loop(kind, dt=h, sampled=True): every block on its own
    at h, no holds (its states the continuous loop's)."""
    with pytest.warns(DeprecationWarning, match="per_block=True"):
        old = fb.closed_loop("flc-bndo", dt=0.001, sampled=True)
    new = fb.sample(fb.closed_loop("flc-bndo"), 0.001, per_block=True)
    _same_system(old, new)
    assert new.state_labels == fb.closed_loop("flc-bndo").state_labels


def test_the_same_system_is_a_strict_comparison():
    """_same_system tells systems apart that differ in one parameter, in a
    state's name, or in their numbers alone."""
    base = fb.flc_i(M)
    for other in (fb.flc_i(M, params={"k1": 6.0}),
                  fb.flc_i(M, states=["q"]), fb.flc_i(TRUE)):
        with pytest.raises(AssertionError):
            _same_system(base, other)
    with pytest.raises(AssertionError):
        _same_system(fb.initial_state(fb.closed_loop("flc-bndo"), 1.0, 1.0),
                     fb.initial_state(fb.closed_loop("flc-bndo"), 1.0, 0.0))

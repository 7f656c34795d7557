"""API guards, as python-control has them: every public function documents
its arguments, every factory takes python-control's naming and parameter
keywords and rejects unknown ones by name."""

import inspect

import control as ct
import pytest

import flc_blocks as fb

PUBLIC = [getattr(fb, name) for name in fb.__all__
          if inspect.isfunction(getattr(fb, name))]


@pytest.mark.parametrize("fn", PUBLIC, ids=lambda f: f.__name__)
def test_arguments_are_documented(fn):
    doc = inspect.getdoc(fn) or ""
    assert doc, f"{fn.__name__} has no docstring"
    for name, par in inspect.signature(fn).parameters.items():
        if par.kind in (par.VAR_POSITIONAL, par.VAR_KEYWORD):
            continue
        assert name in doc, f"{fn.__name__}: argument '{name}' undocumented"


def _passthrough(t, x, u, p, y):
    y[0] = u[0]


#: Every factory, with the arguments it needs.
FACTORIES = {
    fb.plant: (fb.paper_model(),), fb.bndo: (fb.paper_model(),),
    fb.flc: (fb.paper_model(),), fb.flc_i: (fb.paper_model(),),
    fb.flc_bndo: (fb.paper_model(),), fb.flc_sldo: (fb.paper_model(),),
    fb.smc_do: (fb.paper_model(),),
    fb.sensor: (), fb.t2nfs: (), fb.differentiator: (),
    fb.conventional_law: (), fb.sldo: (fb.paper_model(),),
    fb.sign_integrator: (), fb.adaptive_integrator: (),
    fb.consequent_learner: (), fb.levant_differentiator: (),
    fb.hodo: (fb.paper_model(),),
    fb.actuator: (1.0,), fb.transport_delay: (0.1,), fb.sample_hold: (),
    fb.quantizer: (0.1,), fb.model_error: (fb.paper_model(),),
    fb.closed_loop: ("flc",),
    fb.block: (fb.Kernel(lambda jit: (None, _passthrough)),),
}
FACTORY_KW = {fb.block: {"inputs": ["a"], "outputs": ["b"], "name": "b"}}


@pytest.mark.parametrize("fn", list(FACTORIES), ids=lambda f: f.__name__)
def test_unknown_keywords_rejected(fn):
    """A misspelt keyword raises TypeError naming it (not python-control's
    raw tuple)."""
    with pytest.raises(TypeError, match="not_a_keyword"):
        fn(*FACTORIES[fn], **FACTORY_KW.get(fn, {}), not_a_keyword=1)


@pytest.mark.parametrize("fn", list(FACTORIES), ids=lambda f: f.__name__)
def test_factories_take_python_control_keywords(fn):
    """inputs, outputs, name, params, dt in every factory (states in those
    with states), as python-control's factories take them."""
    names = set(inspect.signature(fn).parameters)
    assert {"inputs", "outputs", "name", "params", "dt"} <= names
    if fn not in (fb.sensor, fb.flc, fb.flc_bndo, fb.flc_sldo,
                  fb.conventional_law, fb.smc_do, fb.quantizer,
                  fb.model_error):    # static: no states
        assert "states" in names


#: Public functions with their own keyword tests (tests/test_simulate.py,
#: tests/test_reproduce.py, tests/test_learners.py, tests/test_own_plant.py).
_OWN_TESTS = ("simulate", "simulate_batch", "program_info", "reproduce",
              "learner_loop", "initial_state")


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



@pytest.mark.parametrize("fn", [f for f in FACTORIES if f is not fb.block],
                         ids=lambda f: f.__name__)
def test_singular_naming_keywords(fn):
    """python-control's ``input=``, ``output=`` (and ``state=``) rename a
    block as ``inputs=``, ``outputs=``, ``states=`` do (control.nlsys
    takes both spellings); both at once is refused, as control does."""
    factory, args = fn, FACTORIES[fn]
    plain = factory(*args)
    first_in, first_out = plain.input_labels[0], plain.output_labels[0]
    renamed = factory(*args, input={first_in: "w_in"},
                      output={first_out: "w_out"})
    assert renamed.input_labels == ["w_in"] + plain.input_labels[1:]
    assert renamed.output_labels == ["w_out"] + plain.output_labels[1:]
    if plain.nstates:
        first_state = plain.state_labels[0]
        assert factory(*args, state={first_state: "w_x"}).state_labels[0] \
            == "w_x"
    with pytest.raises(TypeError, match="conflicting keywords 'input' and "
                                        "'inputs'"):
        factory(*args, input={first_in: "a"}, inputs={first_in: "b"})
    assert ct.nlsys(None, lambda t, x, u, p: u, input="a",
                    output="b").input_labels == ["a"]


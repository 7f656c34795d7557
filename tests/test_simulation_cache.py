"""Programs: fingerprints (what changes them and what does not), the
in-memory and disk caches, the generated source."""

import contextlib
import functools
import os
import subprocess
import sys
import threading

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.simulation import simulate, program_info
from flc_blocks.simulation import cache, programs
from flc_blocks.simulation.codegen import generate
from conftest import DT, T, D, assert_discrete_equal

def test_params_merged_as_ct_and_not_compiled_in():
    loop = fb.sample(fb.closed_loop("flc-bndo"), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    simulate(loop, T, D, X0)
    known = len(programs.PROGRAMS)
    params = {"k1": 4.0, "k2": 6.0, "l1": 8.0}
    # against ct on the first 2.5 s (the step at 2 s included)
    Ts, Ds = T[:2501], D[:2501]
    ref = ct.input_output_response(loop, Ts, Ds, X0, params=params)
    r = simulate(loop, Ts, Ds, X0, params=params, return_x=True)
    assert_discrete_equal(r, ref)
    assert r.params == params
    # a rebuilt loop with the same structure reuses the program
    again = fb.sample(fb.closed_loop("flc-bndo", params={"k1": 2.0}), DT)
    simulate(again, T, D, X0)
    assert len(programs.PROGRAMS) == known
    assert program_info(again)["fingerprint"] == \
        program_info(loop)["fingerprint"]




def test_disk_cache_loads_instead_of_compiling(tmp_path, monkeypatch):
    """The fused program; the table tier's kernels and interpreter are
    shared by every program (test_simulation_tables)."""
    monkeypatch.setenv("FLC_BLOCKS_CACHE", str(tmp_path))
    loop = fb.sample(fb.closed_loop("flc"), DT)
    monkeypatch.setattr(programs, "PROGRAMS", {}); programs.forget(loop)
    first = program_info(loop, compile="fused")
    assert first["origin"] == "compiled"
    assert list(tmp_path.glob("fused_*.py"))
    monkeypatch.setattr(programs, "PROGRAMS", {}); programs.forget(loop)           # a "new process"
    assert program_info(loop)["origin"] == "disk cache"
    assert program_info(loop)["tier"] == "fused"
    assert program_info(loop, compile=False)["origin"] == "python"


def test_cache_files_written_side_by_side_by_threads(tmp_path):
    """The threads of a batch write a program's source and its run-time
    file (same stem) at once: each write goes through a temporary file of
    its own, so each file ends whole and nothing is left over."""
    texts = {tmp_path / "fused_x.py": "source\n" * 500,
             tmp_path / "fused_x.ready": "2.5"}

    errors = []

    def write(path):
        try:
            for _ in range(1000):
                cache._replace_text(path, texts[path])
        except OSError as err:                  # a temporary file taken
            errors.append(err)
    threads = [threading.Thread(target=write, args=(path,))
               for path in texts for _ in range(3)]
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)             # switch threads often
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert not errors
    assert {path: path.read_text() for path in texts} == texts
    assert sorted(tmp_path.iterdir()) == sorted(texts)


def test_a_damaged_source_in_the_cache_is_replaced(tmp_path, monkeypatch):
    """A program's source file that is not the source its name digests
    (cut short, overwritten) is written again before it is imported."""
    monkeypatch.setenv("FLC_BLOCKS_CACHE", str(tmp_path))
    monkeypatch.setattr(programs, "PROGRAMS", {})
    loop = fb.sample(fb.closed_loop("flc"), DT)
    programs.forget(loop)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    first = simulate(loop, T, D, X0, compile="fused").outputs
    path, = tmp_path.glob("fused_*.py")
    source = path.read_text()
    path.write_text("2.5" + source[3:])             # a broken first line
    monkeypatch.setattr(programs, "PROGRAMS", {})
    programs.forget(loop)                               # a "new process"
    np.testing.assert_array_equal(
        simulate(loop, T, D, X0, compile="fused").outputs, first)
    assert path.read_text() == source


def test_unwritable_cache_compiles_in_memory(tmp_path, monkeypatch):
    """Where the cache folder cannot be made (here under a file), the
    helpers, kernels and program are compiled in memory, nothing is
    written, and the numbers are those of the program kept on disk."""
    loop = fb.sample(fb.closed_loop("flc-bndo"), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    kept = simulate(loop, T, D, X0, compile="fused").outputs
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("FLC_BLOCKS_CACHE", str(tmp_path / "file" / "cache"))
    for name in ("_HELPERS", "_KERNELS"):
        monkeypatch.setattr(cache, name, {})
    monkeypatch.setattr(programs, "PROGRAMS", {})
    programs.forget(loop)
    info = program_info(loop, compile="fused")
    assert info["origin"] == "compiled"
    assert list(tmp_path.iterdir()) == [tmp_path / "file"]
    np.testing.assert_array_equal(
        simulate(loop, T, D, X0, compile="fused").outputs, kept)


def test_programs_share_compiled_kernels(tmp_path, monkeypatch):
    """FLC-BNDO and its noisy loop (another program: other wiring, one
    more kernel) call the same compiled functions of the plant's, BNDO's
    and law's kernels, each with one signature (offsets are run-time
    arguments), each kept on disk in its own file."""
    monkeypatch.setenv("FLC_BLOCKS_CACHE", str(tmp_path))
    monkeypatch.setattr(cache, "_KERNELS", {})
    monkeypatch.setattr(programs, "PROGRAMS", {})
    clean = fb.sample(fb.closed_loop("flc-bndo"), DT)
    noisy = fb.sample(fb.closed_loop("flc-bndo", sensor=fb.measurement_noise(2)), DT)
    for loop in (clean, noisy):
        programs.forget(loop)
        program_info(loop)
    assert program_info(clean)["fingerprint"] != \
        program_info(noisy)["fingerprint"]
    shared = list(cache._KERNELS.values())
    kernels = []
    for loop in (clean, noisy):
        _, b, _, _ = generate(loop)
        kernels.append({cache.digest([b.python.get(k + "_upd"),
                                      b.python[k + "_out"],
                                      b.python.get(k + "_both")])
                        for k, _ in b.kernels})
    # the noisy loop's kernels: the clean loop's and the noise's
    assert kernels[0] < kernels[1]
    assert len(shared) == len(kernels[1])
    for functions in shared:
        for fn in functions:
            if fn is not None and fn.signatures:
                assert len(fn.signatures) == 1
    assert len(list(tmp_path.glob("kernel_*.py"))) == len(shared)


@pytest.mark.parametrize("tier", ["tables", "fused"])
def test_kernel_raising_run_time_values_is_inlined(tier, tmp_path,
                                                   monkeypatch):
    """The FLC law's guard raises with run-time values (x1, x2, b(x)),
    which numba before 0.67 inlines only with the backport of
    flc_blocks.simulation.compat: the program is compiled with its kernels
    inlined (not the called fallback), and the fault, at x0 = (0.5, 0)
    where b = x1 - 0.5 vanishes, reports the time and those values."""
    monkeypatch.setenv("FLC_BLOCKS_CACHE", str(tmp_path))
    monkeypatch.setattr(cache, "_KERNELS", {})
    monkeypatch.setattr(programs, "PROGRAMS", {})
    model = fb.Model(a=lambda x1, x2: -x1, b=lambda x1, x2: x1 - 0.5)
    loop = fb.sample(fb.closed_loop("flc", model), DT)
    with pytest.raises(FloatingPointError, match=r"t = 0 s.*b\(x\) vanishes"
                       r".*x1, x2, b =', 0\.5, 0\.0, 0\.0\)"):
        simulate(loop, T[:10], 0.0, [0.5, 0.0], compile=tier)
    bound = programs.program(loop, tier)
    assert bound.program.tier_for(tier) == tier
    assert bound.program.inlined




def _clip_sum_caller():
    """A caller inlining a function of many blocks twice (numba)."""
    import numba

    @numba.njit(inline="always")
    def clip_sum(v, lo, hi):
        total = 0.0
        for i in range(v.size):
            if v[i] < lo:
                total += lo
            elif v[i] > hi:
                total += hi
            else:
                total += v[i]
        return total

    @numba.njit
    def caller(v):
        return clip_sum(v, -1.0, 1.0) + clip_sum(v, 0.0, 2.0)
    return caller


def test_inliner_copies_the_scope_once_and_compiles_the_same_code(
        monkeypatch):
    """flc_blocks.simulation.compat: numba's inliner with one memo per
    inlining (inside `compiling` only) copies each variable of the inlined
    function a few times, not once per block, and numba makes the same
    machine code of it (the assembly equal to numba's own inliner's,
    function names' version tags aside); the answer is the same."""
    import re
    from numba.core import ir
    from numba.core.inline_closurecall import InlineWorker
    from flc_blocks.simulation import compat
    own = InlineWorker.inline_ir
    copies = []
    var_copy = ir.Var.__deepcopy__

    def counted(self, memo):
        copies[-1] += 1
        return var_copy(self, memo)
    monkeypatch.setattr(ir.Var, "__deepcopy__", counted)
    v = np.linspace(-3.0, 3.0, 13)
    results, code = [], []
    for patched in (True, False):
        copies.append(0)
        caller = _clip_sum_caller()
        with compat.compiling() if patched else contextlib.nullcontext():
            assert (InlineWorker.inline_ir is not own) == patched
            results.append(caller(v))
        code.append(re.sub(r"B\d+v\d+", "",
                           caller.inspect_asm(caller.signatures[0])))
    assert InlineWorker.inline_ir is own
    assert code[0] == code[1]
    assert results[0] == results[1] == np.clip(v, -1, 1).sum() \
        + np.clip(v, 0, 2).sum()
    assert copies[0] * 5 < copies[1]


def test_numba_is_its_own_after_import_and_runs(tmp_path):
    """After ``import flc_blocks`` and compiled runs of both tiers (a fresh
    process, an empty cache: every kernel compiled), numba's inliner and
    its table of statement visitors are numba's own."""
    code = (
        "from numba.core.inline_closurecall import InlineWorker\n"
        "from numba.core import ir_utils\n"
        "own, table = InlineWorker.inline_ir, dict(ir_utils."
        "visit_vars_extensions)\n"
        "import flc_blocks as fb\n"
        "loop = fb.sample(fb.closed_loop('flc-bndo'), 0.001)\n"
        "T = fb.paper_time(0.1, 0.001)\n"
        "for tier in ('fused', 'tables'):\n"
        "    fb.simulate(loop, T, 0.0, fb.initial_state(loop, 1.0, 1.0),\n"
        "                compile=tier)\n"
        "assert InlineWorker.inline_ir is own, InlineWorker.inline_ir\n"
        "assert dict(ir_utils.visit_vars_extensions) == table\n"
        "print('own')\n")
    env = dict(os.environ, FLC_BLOCKS_CACHE=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "own"


def _scaled(x, y, k):
    y[0] = k * x[0]


class Scaled:
    """A callable instance: y = k x."""

    def __init__(self, k):
        self.k = k

    def __call__(self, x, y):
        y[0] = self.k * x[0]


def test_digest_of_partials_and_callable_instances():
    """Kernels made of functools.partial objects or callable instances are
    fingerprinted by their code and their bound arguments: equal when
    equal, different when a bound argument differs."""
    a, b = functools.partial(_scaled, k=2.0), functools.partial(_scaled,
                                                                k=2.0)
    assert cache.digest(a) == cache.digest(b)
    assert cache.digest(a) != cache.digest(functools.partial(_scaled, k=3.0))
    assert cache.digest(Scaled(2.0)) == cache.digest(Scaled(2.0))
    assert cache.digest(Scaled(2.0)) != cache.digest(Scaled(3.0))
    assert cache.digest(Scaled(2.0)) != cache.digest(a)


def _gain_output(k, t, x, u, p, y):
    y[0] = k * u[0]


def _make_gain(k, jit):
    return None, jit(functools.partial(_gain_output, k))


def test_kernels_differing_in_a_bound_argument_get_different_programs():
    """Two kernels whose make is functools.partial(module_function, k)
    with different k: different fingerprints, and each program computes
    its own k (2 and 3 times the input), also when compiled."""
    def gain_block(k):
        return fb.block(fb.Kernel(functools.partial(_make_gain, k)),
                        inputs=["u"], outputs=["y"], name="g")
    two, three = gain_block(2.0), gain_block(3.0)
    info2, info3 = (program_info(s, compile=False) for s in (two, three))
    assert info2["fingerprint"] != info3["fingerprint"]
    assert program_info(gain_block(2.0), compile=False)["fingerprint"] == \
        info2["fingerprint"]
    t = np.linspace(0, 1, 11)
    for s, k in ((two, 2.0), (three, 3.0)):
        np.testing.assert_array_equal(
            simulate(s, t, t, compile=False).outputs, k * t)


def test_run_time_params_checked_by_the_kernel():
    """Where a kernel has check(params) (added by the blocks), simulate
    calls it with the parameters a run actually uses."""
    calls = []

    class Checked(fb.Kernel):
        def check(self, params):
            calls.append(dict(params))
            if params["k"] <= 0:
                raise ValueError("k: must be > 0")

    def make(jit):
        @jit
        def output(t, x, u, p, y):
            y[0] = p[0] * u[0]
        return None, output

    g = fb.block(Checked(make, params={"k": 2.0}), inputs=["u"],
                 outputs=["y"], name="g")
    t = np.linspace(0, 1, 11)
    simulate(g, t, 1.0, params={"k": 5.0}, compile=False)
    assert calls[-1] == {"k": 5.0}
    with pytest.raises(ValueError, match="k: must be > 0"):
        simulate(g, t, 1.0, params={"k": -1.0}, compile=False)


def test_generated_loop_allocates_only_before_the_first_step():
    """Every array of the run is allocated in its entry, before the run
    loop; the passes, the loop and its steps allocate nothing (nested
    discretizations use scratch space), so no per-step allocation remains
    in the generated source."""
    for loop in (fb.sample(fb.closed_loop("flc-sldo"), DT),
                 fb.sample(fb.closed_loop("flc-sldo"), DT, per_block=True),
                 fb.closed_loop("flc-bndo")):
        source = program_info(loop, compile=False)["source"]
        glue, entry = source.split("def run(")
        assert "np.empty" not in glue and "np.zeros" not in glue
        loop_part = entry.split("def advance(")[1]
        assert "for i in range(i0, i1):" in loop_part
        assert "np." not in loop_part


@pytest.mark.slow
def test_cold_process_compiles_then_loads(tmp_path):
    """A fresh process with an empty cache compiles; the next loads."""
    code = ("import flc_blocks as fb; "
            "print(fb.program_info(fb.sample(fb.closed_loop('flc'), 0.001))"
            "['origin'])")
    env = dict(os.environ, FLC_BLOCKS_CACHE=str(tmp_path))
    out = [subprocess.run([sys.executable, "-c", code], env=env,
                          capture_output=True, text=True, check=True,
                          cwd=os.path.dirname(os.path.dirname(
                              fb.__file__))).stdout.strip()
           for _ in range(2)]
    assert out == ["compiled", "disk cache"]

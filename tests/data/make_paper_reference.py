"""Reference outputs of every loop on the paper's scenario, for
tests/test_paper_reference.py: the second-order code's numbers that the
n-th order code must reproduce bit for bit at n = 2.

The runs: `closed_loop(kind)` for each kind, `flc_blocks.simulate` on
`flc_blocks.reproduce.simulation.scenario` of the default `Study` (60 s at
1 ms, the paper's disturbance) from ``initial_state(loop, 1, 1)``, and
FLC-SLDO with measurement noise (``NOISE_SIGMA`` times a standard normal
sequence of seed ``NOISE_SEED`` on x1 and x2).  `CASES` names each case
as the current code spells it and as each old commit spelled it; the
second-order code is 76d5b94 (the parent of d4991a5, the n-th order
generalization).  Issue 24's kinds and default came on a second-order
branch of their own (b47d84b): the SLDO kinds' default
``derivative="filter"`` (76d5b94's default was "hodo", asked for there by
name), "flc-sldo-hodo" (76d5b94's default "flc-sldo", its ``dhat_bn`` now
``dhat0``) and "flc-hodo" (only in b47d84b).

Regenerate tests/data/paper_reference.json from the repository root
(each old tree with caches of its own; ``run`` prints where it imported
flc_blocks from)::

    for c in 76d5b94 b47d84b; do
      mkdir -p /tmp/ref/$c && git archive $c | tar -x -C /tmp/ref/$c
      PYTHONPATH=/tmp/ref/$c FLC_BLOCKS_CACHE=/tmp/ref/cache-$c \\
        NUMBA_CACHE_DIR=/tmp/ref/numba-$c \\
        python tests/data/make_paper_reference.py run $c /tmp/ref/$c.npz
    done
    python tests/data/make_paper_reference.py fixture \\
        tests/data/paper_reference.json /tmp/ref/76d5b94.npz \\
        /tmp/ref/b47d84b.npz

and compare the current code's full outputs with an old commit's::

    python tests/data/make_paper_reference.py run main /tmp/ref/main.npz
    python tests/data/make_paper_reference.py compare /tmp/ref/main.npz \\
        /tmp/ref/76d5b94.npz

``run`` takes ``--tiers`` (default ``fused,plain``): the compiled fused
program and the same program as plain Python (``compile=False``); the
table interpreter ("tables") as well.  The script uses only what every
code has (`closed_loop`, `simulate`, `initial_state`, `scenario`,
`Study`), so it runs on each.

Measured (2026-12-18, main at 0149cbb): every output of every case
``array_equal`` to 76d5b94's (140 arrays: 7 cases on two tiers; flc-hodo
is not in 76d5b94) and to b47d84b's (150 arrays; the two old commits agree
on all 140 they share); on main the table interpreter equals the fused
program everywhere.  Measured (2026-12-25): on main the plain-Python
tier equals the compiled one in every output of every case; in the old
code it differed in the SLDO cases by rounding (1e-28 to 5e-12: numpy's
scalar exp and ``** 2`` where the kernels now use `math.exp` and a
product, as numba's code does), so the fixture keeps the compiled
digest only.
"""

import argparse
import hashlib
import json
import sys

import numpy as np

#: Where the expected values come from, per old commit.
COMMITS = {
    "76d5b94": "the second-order code, d4991a5^ (before the n-th order "
               "generalization)",
    "b47d84b": "the second-order code of issue 24's branch (the filter "
               "default, flc-sldo-hodo, flc-hodo), before its merge with "
               "the n-th order code",
}
#: case -> {code: (kind, closed_loop keywords)}; "main" is the current
#: code; a code without the case has no entry.
CASES = {
    "flc": {"main": ("flc", {}), "76d5b94": ("flc", {}),
            "b47d84b": ("flc", {})},
    "flc-i": {"main": ("flc-i", {}), "76d5b94": ("flc-i", {}),
              "b47d84b": ("flc-i", {})},
    "flc-bndo": {"main": ("flc-bndo", {}), "76d5b94": ("flc-bndo", {}),
                 "b47d84b": ("flc-bndo", {})},
    "flc-sldo": {"main": ("flc-sldo", {}),
                 "76d5b94": ("flc-sldo", {"derivative": "filter"}),
                 "b47d84b": ("flc-sldo", {})},
    "flc-sldo-hodo": {"main": ("flc-sldo-hodo", {}),
                      "76d5b94": ("flc-sldo", {}),
                      "b47d84b": ("flc-sldo-hodo", {})},
    "flc-hodo": {"main": ("flc-hodo", {}), "b47d84b": ("flc-hodo", {})},
    "smc-do": {"main": ("smc-do", {}), "76d5b94": ("smc-do", {}),
               "b47d84b": ("smc-do", {})},
    "smc-sldo": {"main": ("smc-sldo", {}),
                 "76d5b94": ("smc-sldo", {"derivative": "filter"}),
                 "b47d84b": ("smc-sldo", {})},
    "flc-sldo-noise": {"main": ("flc-sldo", {"noise": True}),
                       "76d5b94": ("flc-sldo", {"derivative": "filter",
                                                "noise": True}),
                       "b47d84b": ("flc-sldo", {"noise": True})},
}
#: Outputs renamed since an old commit: {code: {case: {old: current}}}.
RENAMED = {"76d5b94": {"flc-sldo-hodo": {"dhat_bn": "dhat0"}}}
NOISE_SEED, NOISE_SIGMA = 2019, 1e-3
DECIMATE = 1000          # the fixture's sample: every 1000th point (1 s)
TIERS = {"default": None, "fused": "fused", "tables": "tables",
         "plain": False}


def inputs(T, d, noise):
    """The loop's inputs: d, and with noise n1, n2 of the fixed seed."""
    if not noise:
        return d
    n = NOISE_SIGMA * np.random.default_rng(NOISE_SEED).standard_normal(
        (2, T.size))
    return np.vstack([d, n])


def _loop(fb, kind, kw):
    """The case's loop in the spelling of the code at hand: 0.2's
    (measurement_noise as the sensor) where it has it, else 0.1's
    (closed_loop(kind, noise=True))."""
    if hasattr(fb, "measurement_noise") and kw.get("noise"):
        return fb.closed_loop(kind, sensor=fb.measurement_noise(2))
    return fb.closed_loop(kind, **kw)


def simulate_case(case, code, tier):
    """The case's outputs, {name (current spelling): array}, on ``code``."""
    import flc_blocks as fb
    from flc_blocks.reproduce import Study
    from flc_blocks.reproduce.simulation import scenario
    kind, kw = CASES[case][code]
    T, d = scenario(Study())
    loop = _loop(fb, kind, kw)
    resp = fb.simulate(loop, T, inputs(T, d, kw.get("noise", False)),
                       fb.initial_state(loop, 1.0, 1.0),
                       compile=TIERS[tier], squeeze=False)
    names = RENAMED.get(code, {}).get(case, {})
    return {names.get(k, k): np.array(v, dtype=np.float64)
            for k, v in zip(resp.output_labels, resp.outputs)}


def digest(a):
    """SHA-256 of the array's float64 bytes in C order."""
    return hashlib.sha256(np.ascontiguousarray(a, np.float64).tobytes()
                          ).hexdigest()


def run(code, out, tiers):
    """Every case the code has, on each tier, into one .npz."""
    import flc_blocks
    print(f"{code}: flc_blocks from {flc_blocks.__file__}")
    arrays = {}
    for case in CASES:
        if code not in CASES[case]:
            print(f"{case}: not in {code}, skipped")
            continue
        for tier in tiers:
            for name, a in simulate_case(case, code, tier).items():
                arrays[f"{case}/{tier}/{name}"] = a
            print(f"{case} {tier}: done", flush=True)
    np.savez_compressed(out, **arrays)


def compare(new, old):
    """array_equal of every array both files have; max |diff| otherwise."""
    new, old = np.load(new), np.load(old)
    unequal = 0
    for key in sorted(set(new.files) & set(old.files)):
        a, b = new[key], old[key]
        same = a.shape == b.shape and np.array_equal(a, b)
        unequal += not same
        diff = "" if same or a.shape != b.shape else \
            f"  max|diff| {np.max(np.abs(a - b)):.3g}"
        print(f"{key:40s} {'equal' if same else 'DIFFERENT'}{diff}")
    for key in sorted(set(new.files) ^ set(old.files)):
        print(f"{key:40s} only in {'new' if key in new.files else 'old'}")
    return unequal


def fixture(out, sources):
    """The JSON fixture: per case its commit, and per output the digest
    of the compiled run (fused) and its every DECIMATE-th value; the first
    source having a case gives it."""
    cases = {}
    for path in sources:
        code = path.rsplit("/", 1)[-1].split(".")[0]
        data = np.load(path)
        for key in data.files:
            case, tier, name = key.split("/")
            if tier != "fused" or cases.get(case, {}).get("commit",
                                                          code) != code:
                continue
            a = data[key]
            kind, kw = CASES[case][code]
            entry = cases.setdefault(case, {
                "commit": code, "closed_loop": f"closed_loop({kind!r}"
                + "".join(f", {k}={v!r}" for k, v in kw.items()) + ")",
                "outputs": {}} | ({"renamed": RENAMED[code][case]}
                                  if case in RENAMED.get(code, {}) else {}))
            entry["outputs"][name] = {
                "sha256": digest(a),
                "size": a.size, "sample": a[::DECIMATE].tolist()}
    doc = {"about": "outputs of closed_loop(kind) on the paper's scenario "
                    "(60 s at 1 ms, initial_state(loop, 1, 1)), from the "
                    "second-order code; tests/test_paper_reference.py",
           "commits": COMMITS,
           "command": "python tests/data/make_paper_reference.py fixture "
                      "tests/data/paper_reference.json "
                      "/tmp/ref/76d5b94.npz /tmp/ref/b47d84b.npz (the run "
                      "files: this script's docstring)",
           "decimate": DECIMATE, "noise_seed": NOISE_SEED,
           "noise_sigma": NOISE_SIGMA, "cases": cases}
    samples = []                        # each sample on one line
    for entry in cases.values():
        for o in entry["outputs"].values():
            samples.append(json.dumps(o["sample"]))
            o["sample"] = f"@{len(samples) - 1}@"
    text = json.dumps(doc, indent=1)
    for i, sample in enumerate(samples):
        text = text.replace(f'"@{i}@"', sample)
    with open(out, "w") as f:
        f.write(text + "\n")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="simulate every case on the code found")
    r.add_argument("code", choices=["main", *COMMITS])
    r.add_argument("out", help="an .npz of every case's outputs")
    r.add_argument("--tiers", default="fused,plain")
    c = sub.add_parser("compare", help="array_equal of two run files")
    c.add_argument("new")
    c.add_argument("old")
    f = sub.add_parser("fixture", help="the JSON fixture from run files")
    f.add_argument("out")
    f.add_argument("sources", nargs="+")
    a = p.parse_args(argv)
    if a.cmd == "run":
        run(a.code, a.out, a.tiers.split(","))
    elif a.cmd == "compare":
        sys.exit(1 if compare(a.new, a.old) else 0)
    else:
        fixture(a.out, a.sources)


if __name__ == "__main__":
    main()

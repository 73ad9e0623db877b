"""The Python module against the command line: the same inputs give the same bits (issue 19).

Run by ctest (Python.Module) with PYTHONPATH at the built module and XMRSIM at the binary.
"""
import json
import pickle
import os
import re
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

import xmrsim

XMRSIM = os.environ["XMRSIM"]
SCENARIO = "name: py\nfilm:\n  edge_nodes: 48\nmotion:\n  validation:\n    moves: 8\n"


def cli(*args, cwd):
    return subprocess.run([XMRSIM, *args], cwd=cwd, capture_output=True, text=True)


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    d = tmp_path_factory.mktemp("py")
    (d / "s.yaml").write_text(SCENARIO)
    r = cli("simulate", "s.yaml", "-o", "d.h5", cwd=d)
    assert r.returncode == 0, r.stderr
    return d


@pytest.fixture(scope="module")
def sim(work):
    return xmrsim.simulate(xmrsim.load_scenario(str(work / "s.yaml")))


def test_simulate_matches_the_hdf5_dataset(work, sim):
    with h5py.File(work / "d.h5") as f:
        for seg in ("calibration", "validation"):
            for name, arr in sim[seg].items():
                if name == "units":
                    continue
                ds = f[seg][name]
                assert arr.shape == ds.shape, (seg, name)
                assert sim[seg]["units"][name] == ds.attrs["units"], (seg, name)
                assert np.array_equal(arr, ds[...]), (seg, name)  # bit for bit
            # and every per-sample dataset of the file is there (the label axes are not data)
            labels = {"component", "channel", "film"}
            assert set(f[seg].keys()) - labels <= set(sim[seg].keys()), seg


def test_calibrate_gives_the_clis_parameter_file(work, sim):
    r = cli("calibrate", "d.h5", "--domains", "4", "-o", "p.json", cwd=work)
    assert r.returncode == 0, r.stderr
    cal = sim["calibration"]
    p = xmrsim.calibrate(cal["x"], cal["y"], domains=4, source="d.h5")
    assert p.to_json() == (work / "p.json").read_text()
    assert p.domains == 4 and p.length > 0 and p.compensable
    assert np.all(p.w >= 0) and p.phi.shape == (4,)
    assert p.summary["self_check"]["gain"] > 0.15
    q = xmrsim.Params.from_json(p.to_json())
    assert np.array_equal(q.phi, p.phi) and np.array_equal(q.w, p.w)


def test_position_model_selection_matches_the_cli(work, sim):
    r = cli("calibrate", "d.h5", "--domains", "4", "--model", "position", "--holdout", "d.h5",
            "-o", "pp.json", cwd=work)
    assert r.returncode == 0, r.stderr
    cal, val = sim["calibration"], sim["validation"]
    p = xmrsim.calibrate(cal["x"], cal["y"], domains=4, model="position",
                         holdout=(val["x"], val["y"]), source="d.h5")
    mine, theirs = json.loads(p.to_json()), json.loads((work / "pp.json").read_text())
    for key in ("model_selection", "verification"):  # the held-out log's name: a file vs arrays
        mine[key].pop("holdout")
        theirs[key].pop("holdout")
    assert not theirs["verification"]["vetoed"]
    assert mine == theirs


def test_compensate_and_hme_match_the_cli(work, sim):
    assert cli("calibrate", "d.h5", "--domains", "4", "-o", "c.json", cwd=work).returncode == 0
    r = cli("compensate", "d.h5", "--params", "c.json", "-o", "out.h5", cwd=work)
    assert r.returncode == 0, r.stderr
    p = xmrsim.Params.from_json((work / "c.json").read_text())
    val = sim["validation"]
    # The command line infers the start from the log's x (--initial-state auto): so does x=.
    y_comp, e_hat = xmrsim.compensate(p, val["y"], x=val["x"])
    with h5py.File(work / "out.h5") as f:
        assert np.array_equal(y_comp, f["validation/y_comp"][...])
        assert np.array_equal(e_hat, f["validation/e_hat"][...])
    r = cli("hme", "out.h5", "--json", cwd=work)
    assert r.returncode == 0, r.stderr
    j = json.loads(r.stdout)
    # hme() is shaped as `hme --json`: the same keys, the same values.
    assert xmrsim.hme(val["x"], val["y"], y_comp) == j
    assert xmrsim.hme(val["x"], val["y"])["gain"] is None
    # Long arrays take the batch path: the same bits as the per-sample path.
    y = np.tile(val["y"], 40)
    assert np.array_equal(xmrsim.compensate(p, y, threads=2)[0],
                          xmrsim.compensate(p, y, threads=1)[0])


def test_suitability_and_run_match_the_cli(work, sim):
    r = cli("suitability", "d.h5", "--json", cwd=work)
    cal = sim["calibration"]
    assert xmrsim.suitability(cal["x"], cal["y"]) == json.loads(r.stdout)
    r = cli("run", "s.yaml", "--json", "-o", "run", cwd=work)
    assert r.returncode == 0, r.stderr
    report = xmrsim.run(xmrsim.load_scenario(str(work / "s.yaml")))
    assert report == json.loads(r.stdout)


def test_load_scenario_text_and_sets():
    s = xmrsim.load_scenario(SCENARIO, {"scale.distance_mm": 1.1})
    assert s.name == "py" and "distance_mm: 1.1" in s.to_yaml()
    assert "distance_mm: 1.3" in xmrsim.load_scenario("").to_yaml()  # the built-in default


def test_streaming_encoder_steps():
    s = xmrsim.load_scenario(SCENARIO)
    e = xmrsim.Encoder(s, 0.0, 0.0)
    ys = [e.step(k * 2.0, k * 1e-3) for k in range(1, 50)]
    assert all(0 <= y < 360 for y in ys)
    assert abs(((ys[-1] - 98.0 + 180) % 360) - 180) < 5  # follows the reference
    # The same bits as the simulator's own run of the same trajectory start: a fresh encoder.
    again = xmrsim.Encoder(s, 0.0, 0.0)
    assert [again.step(k * 2.0, k * 1e-3) for k in range(1, 50)] == ys


@pytest.mark.parametrize("bad, error, message", [
    (np.zeros((3, 3)), ValueError, "y: expected a 1-D array, got 2 dimensions"),
    (np.zeros(4, dtype=complex), TypeError, "y: dtype complex128 (complex); expected real numbers"),
    (np.array(["a", "b"]), TypeError, "y: dtype <U1; expected real numbers"),
    ([1.0, "x"], TypeError, "y: dtype <U32; expected real numbers"),
    (np.array([True, False]), TypeError, "y: dtype bool; expected real numbers"),
])
def test_bad_arrays_raise_clear_errors_naming_the_argument(bad, error, message):
    p = xmrsim.Params.from_json(json.dumps({
        "format": "xmrsim-lagging-domain", "version": "0.2.0", "unit": "deg", "period": 360.0,
        "domains": 1, "phi": [1.0], "w": [0.1], "length": 2.0, "mode": "feed_output",
        "model_input": "output"}))
    with pytest.raises(error, match=re.escape(message)):
        xmrsim.compensate(p, bad)


def test_a_log_in_radians_calibrates_with_the_units_period(sim):
    cal = sim["calibration"]
    p = xmrsim.calibrate(np.deg2rad(cal["x"]), np.deg2rad(cal["y"]), unit="rad")
    q = xmrsim.calibrate(cal["x"], cal["y"])
    assert p.period == pytest.approx(2 * np.pi)
    assert p.summary["self_check"]["gain"] == pytest.approx(q.summary["self_check"]["gain"],
                                                            abs=1e-9)


def test_a_message_about_the_whole_log_names_it_not_an_index():
    x = np.linspace(0.0, 700.0, 300)
    with pytest.raises(ValueError) as e:
        xmrsim.calibrate(x, x + 0.1)
    assert str(e.value).startswith("calibrate(x, y): calibration failed: no turning point"), e.value
    assert "[18446744073709551615]" not in str(e.value)


def test_lists_series_float32_and_ints_give_the_float64_results():
    p = xmrsim.Params.from_json(json.dumps({
        "format": "xmrsim-lagging-domain", "version": "0.2.0", "unit": "deg", "period": 360.0,
        "domains": 1, "phi": [1.0], "w": [0.1], "length": 2.0, "mode": "feed_output",
        "model_input": "output"}))
    y = np.concatenate([np.arange(0, 200, 2), np.arange(200, 0, -2)]).astype(float)
    x = y + 0.5
    want_c = xmrsim.compensate(p, y)[0]
    want_h = xmrsim.hme(x, y)
    forms = [list(y), y.astype(np.float32), y.astype(np.int64), y.astype(np.int32)]
    try:
        import pandas
        forms.append(pandas.Series(y))
    except ImportError:
        pass
    for form in forms:
        assert np.array_equal(xmrsim.compensate(p, form)[0], want_c), type(form)
        assert xmrsim.hme(list(x), form) == want_h, type(form)


def test_a_strided_column_is_taken_as_its_values():
    p = xmrsim.Params.from_json(json.dumps({
        "format": "xmrsim-lagging-domain", "version": "0.2.0", "unit": "deg", "period": 360.0,
        "domains": 1, "phi": [1.0], "w": [0.1], "length": 2.0, "mode": "feed_output",
        "model_input": "output"}))
    table = np.column_stack([np.linspace(0, 50, 30), np.linspace(10, 60, 30)])
    a = xmrsim.compensate(p, table[:, 1])[0]
    b = xmrsim.compensate(p, np.ascontiguousarray(table[:, 1]))[0]
    assert np.array_equal(a, b)


def test_errors_carry_the_clis_messages(work):
    with pytest.raises(ValueError, match="x and y: 5 and 4 values"):
        xmrsim.hme(np.zeros(5), np.zeros(4))
    with pytest.raises(OSError, match="cannot open"):
        xmrsim.load_scenario(str(work / "missing.yaml"))
    with pytest.raises(ValueError, match="scale.distance_mm"):
        xmrsim.load_scenario("", {"scale.distance_mm": -1})
    with pytest.raises(ValueError, match="calibration failed"):
        xmrsim.calibrate(np.linspace(0, 100, 50), np.linspace(0, 100, 50))


def test_hme_of_a_sparse_set_point_log_compares_every_covered_position(work):
    """A 21-set-point loop whose passes end at other x: the module, the command line and a
    brute-force comparison of the two passes at every sample position agree."""
    up_x = 16.5 * np.arange(11) + np.r_[0.0002, 0.0011, -0.0007, 0.0004, 0.0013, -0.0012,
                                        0.0009, -0.0003, 0.0006, -0.0010, 0.0]
    dn_x = (16.5 * np.arange(10) + np.r_[0.0015, -0.0011, 0.0007, -0.0004, -0.0013, 0.0012,
                                         -0.0009, 0.0003, -0.0006, 0.0010])[::-1]
    up_y = up_x - 0.25 * np.sin(np.pi * up_x / 165)
    dn_y = dn_x + 0.24 * np.sin(np.pi * dn_x / 165) + 0.47 * (dn_x < 1)
    x, y = np.r_[up_x, dn_x], np.r_[up_y, dn_y]
    pos = np.union1d(up_x, dn_x)
    pos = pos[(pos >= max(up_x.min(), dn_x.min())) & (pos <= min(up_x.max(), dn_x.max()))]
    e_up = np.interp(pos, up_x, up_y - up_x)
    e_dn = np.interp(pos, dn_x[::-1], (dn_y - dn_x)[::-1])
    brute = np.max(np.abs(e_up - e_dn))
    r = xmrsim.hme(x, y, period=0)["y"]
    assert abs(r["hme"] - brute) < 1e-9
    assert brute > 0.48
    (work / "sparse.csv").write_text("x,y\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(x, y)))
    c = cli("hme", "sparse.csv", "--json", "--unit", "mm", "--period", "0", cwd=work)
    assert c.returncode == 0, c.stderr
    assert json.loads(c.stdout)["y"]["hme"] == r["hme"]


def test_the_new_options_of_calibrate_compensate_and_suitability(work, sim):
    """domains='auto' (the default) and modulation_order='auto'; compensate's initial_state;
    suitability's model-family limit; bad values name the argument."""
    cal, val = sim["calibration"], sim["validation"]
    p = xmrsim.calibrate(cal["x"], cal["y"])
    assert p.summary["domains_auto"]["chosen"] == p.domains
    assert xmrsim.calibrate(cal["x"], cal["y"], domains=3).domains == 3
    for bad in (0, -1, "many", 2.5, True):
        with pytest.raises(ValueError, match="domains"):
            xmrsim.calibrate(cal["x"], cal["y"], domains=bad)
    starts = {s: xmrsim.compensate(p, val["y"], initial_state=s)[0]
              for s in ("neutral", "up", "down")}
    assert not np.array_equal(starts["up"], starts["down"])
    assert np.array_equal(xmrsim.compensate(p, val["y"])[0], starts["neutral"])  # no x: neutral
    inferred = xmrsim.compensate(p, val["y"], x=val["x"])[0]
    assert any(np.array_equal(inferred, v) for v in starts.values())
    with pytest.raises(ValueError, match="initial-state 'sideways'"):
        xmrsim.compensate(p, val["y"], initial_state="sideways")
    s = xmrsim.suitability(cal["x"], cal["y"])
    assert s["model_family_limit"]["gain"] == pytest.approx(p.summary["self_check"]["gain"])


@pytest.mark.parametrize("kwargs, message", [
    ({"max_domains": 1000, "refine": True}, "--max-domains 1000; expected 1 to 64"),
    ({"domains": 5000}, "--domains 5000; expected 1 to 4096"),
    ({"modulation_order": 1000}, "--modulation-order 1000; expected 1 to 16"),
    ({"filter": 10**6}, "--filter 1000000; expected 1 to 100000"),
    ({"period": -360.0}, "--period -360; expected a finite period >= 0"),
])
def test_calibrate_applies_the_command_lines_limits(kwargs, message):
    x = np.linspace(0.0, 10.0, 50)
    with pytest.raises(ValueError, match=re.escape(message)):
        xmrsim.calibrate(x, x, **kwargs)


@pytest.mark.parametrize("kwargs, message", [
    ({"unit": "parsec"}, "--unit 'parsec'; expected deg, rad, mm, um, m or none"),
    ({"settle_length": float("nan")}, "--settle nan; expected a finite travel of 0 to 1e12"),
    ({"settle_length": -1.0}, "--settle -1; expected a finite travel of 0 to 1e12"),
    ({"max_relative_spread": 0.0}, "--max-spread 0; expected a finite ratio of 1e-9 to 1e6"),
    ({"period": -360.0}, "--period -360; expected a finite period >= 0"),
])
def test_suitability_checks_its_options_as_the_command_line_does(kwargs, message):
    x = np.linspace(0.0, 10.0, 50)
    with pytest.raises(ValueError, match=re.escape(message)):
        xmrsim.suitability(x, x, **kwargs)


def test_threads_are_bounded_as_on_the_command_line():
    p = xmrsim.Params.from_json(json.dumps({
        "format": "xmrsim-lagging-domain", "version": "0.2.0", "unit": "deg", "period": 360.0,
        "domains": 1, "phi": [1.0], "w": [0.1], "length": 2.0, "mode": "feed_output",
        "model_input": "output"}))
    y = np.linspace(0.0, 50.0, 100)
    for bad in (-1, 1000000):
        with pytest.raises(ValueError, match="threads="):
            xmrsim.compensate(p, y, threads=bad)
    assert np.array_equal(xmrsim.compensate(p, y, threads=0)[0],
                          xmrsim.compensate(p, y, threads=1)[0])


def test_version_is_the_command_lines(work):
    r = cli("--version", cwd=work)
    assert r.stdout.split()[1] == xmrsim.__version__


def test_params_pickle_compare_and_read_from_a_path_or_a_file(work, sim):
    cal, val = sim["calibration"], sim["validation"]
    plain = xmrsim.calibrate(cal["x"], cal["y"], domains=4)
    position = xmrsim.calibrate(cal["x"], cal["y"], domains=4, model="position",
                                holdout=(val["x"], val["y"]))
    for p in (plain, position):
        assert pickle.loads(pickle.dumps(p)) == p
    assert plain != position and plain != "plain"
    path = work / "pickled.json"
    path.write_text(plain.to_json())
    assert xmrsim.Params.from_json(path) == plain
    assert xmrsim.Params.from_json(str(path)) == plain
    with open(path) as f:
        assert xmrsim.Params.from_json(f) == plain
    assert xmrsim.Params.from_json(plain.to_json()) == plain
    made = xmrsim.Params([1.0, 2.5], [0.05, 0.04], period=360.0)
    assert made.domains == 2 and list(made.w) == [0.05, 0.04]
    assert repr(made) == "xmrsim.Params(phi=[1, 2.5], w=[0.05, 0.04], period=360, unit='deg', length=0)"
    with pytest.raises(ValueError, match="phi and w: 2 and 1 values"):
        xmrsim.Params([1.0, 2.5], [0.05])


def test_hme_in_radians_takes_the_units_period(sim):
    """unit='rad' wraps at 2 pi as `hme --unit rad` does: the same log in radians rates as the
    degrees' value times pi/180; bad lengths and steps name the argument."""
    val = sim["validation"]
    deg = xmrsim.hme(val["x"], val["y"])
    rad = xmrsim.hme(np.radians(val["x"]), np.radians(val["y"]), unit="rad")
    assert rad["unit"] == "rad"
    assert abs(rad["y"]["hme"] - np.radians(deg["y"]["hme"])) < 1e-9
    with pytest.raises(ValueError, match="unit"):
        xmrsim.hme(val["x"], val["y"], unit="parsec")
    with pytest.raises(ValueError, match="period_length_mm"):
        xmrsim.hme(val["x"], val["y"], period_length_mm=-2)
    with pytest.raises(ValueError, match="grid_step"):
        xmrsim.hme(val["x"], val["y"], grid_step=float("nan"))
    um = xmrsim.hme(val["x"], val["y"], period_length_mm=2.0)["y"]
    assert abs(um["hme_um"] - deg["y"]["hme"] * 2000 / 360) < 1e-9


def test_every_public_name_has_a_signature_a_numpy_docstring_and_a_stub_entry():
    """The package's functions have real signatures (inspect.signature works) and numpy-style
    docstrings with units and an example; the .pyi stub names the same functions, classes and
    parameters as the module."""
    import ast
    import inspect
    stub = ast.parse((Path(xmrsim.__file__).parent / "__init__.pyi").read_text())
    stub_funcs = {n.name: n for n in stub.body if isinstance(n, ast.FunctionDef)}
    stub_classes = {n.name: n for n in stub.body if isinstance(n, ast.ClassDef)}
    public = [n for n in xmrsim.__all__ if n != "__version__"]
    assert set(public) == set(stub_funcs) | set(stub_classes)
    for name in public:
        obj = getattr(xmrsim, name)
        doc = inspect.getdoc(obj) or ""
        if name in stub_funcs:
            sig = inspect.signature(obj)
            a = stub_funcs[name].args
            stub_params = [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs]
            assert list(sig.parameters) == stub_params, name
            for section in ("Parameters", "Returns", "Examples"):
                assert f"\n{section}\n---" in doc, (name, section)
        elif name != "FileError":
            assert "Examples\n---" in doc, name
            methods = {n.name for n in stub_classes[name].body if isinstance(n, ast.FunctionDef)}
            for m in methods - {"__init__", "__eq__", "__hash__"}:
                assert hasattr(obj, m), (name, m)
    assert "[deg]" in inspect.getdoc(xmrsim.Encoder) and "[unit]" in inspect.getdoc(xmrsim.calibrate)


def test_the_docstrings_examples_run(sim):
    """Every example in the package's docstrings, run as doctests on a small scenario."""
    import doctest
    cal, val = sim["calibration"], sim["validation"]
    params = xmrsim.calibrate(cal["x"], cal["y"])
    y_comp, _ = xmrsim.compensate(params, val["y"], x=val["x"])
    globs = {"xmrsim": xmrsim, "np": np, "cal": cal, "val": val, "params": params,
             "y_comp": y_comp}
    finder, runner = doctest.DocTestFinder(), doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    objs = [xmrsim] + [getattr(xmrsim, n) for n in xmrsim.__all__ if n != "__version__"]
    ran = 0
    for obj in objs:
        for t in finder.find(obj, obj.__name__ if hasattr(obj, "__name__") else "xmrsim",
                             globs=dict(globs)):
            ran += len(t.examples)
            runner.run(t)
    assert runner.failures == 0 and ran >= 15, (runner.failures, ran)


def test_compensate_into_preallocated_buffers(sim):
    """out=(y_comp, e_hat): the same bits into the caller's arrays, which are returned; arrays of
    another dtype, length or layout, or sharing y's memory, are refused naming the argument."""
    val = sim["validation"]
    p = xmrsim.calibrate(sim["calibration"]["x"], sim["calibration"]["y"])
    want = xmrsim.compensate(p, val["y"], x=val["x"])
    n = len(val["y"])
    buf = (np.full(n, np.nan), np.full(n, np.nan))
    got = xmrsim.compensate(p, val["y"], x=val["x"], out=buf)
    assert got[0] is buf[0] and got[1] is buf[1]
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    y = np.array(val["y"])
    for out, error, message in [
            ((np.zeros(n, np.float32), np.zeros(n)), TypeError, "out\\[0\\].*float64"),
            ((np.zeros(n), np.zeros(n - 1)), ValueError, "out\\[1\\].*values"),
            ((np.zeros(2 * n)[::2], np.zeros(n)), ValueError, "contiguous"),
            ((y, np.zeros(n)), ValueError, "shares memory with y"),
            ((buf[0], buf[0]), ValueError, "the same array"),
            (np.zeros(n), TypeError, "out: expected a tuple")]:
        with pytest.raises(error, match=message):
            xmrsim.compensate(p, y, out=out)


def test_a_scheduled_model_pickles_and_compensates_as_the_cli(work):
    """A schedule from `xmrsim calibrate --schedule` reads into Params, pickles, and compensates
    with schedule= a fixed value or a per-sample array, as --schedule-value and
    --schedule-column do, bit for bit; without schedule= it is refused."""
    for d in ("0.6", "1.2"):
        r = cli("simulate", "s.yaml", "--set", f"scale.distance_mm={d}", "-o", f"{d}.h5",
                "--force", cwd=work)
        assert r.returncode == 0, r.stderr
    r = cli("calibrate", "--schedule", "distance", "0.6.h5", "1.2.h5", "-N", "3", "-L", "60",
            "--min-self-check-gain", "-1", "-o", "sched.json", cwd=work)
    assert r.returncode == 0, r.stderr
    p = xmrsim.Params.from_json(work / "sched.json")
    assert p.schedule["variable"] == "distance" and len(p.schedule["values"]) == 2
    assert pickle.loads(pickle.dumps(p)) == p
    assert "schedule of 2 sets" in repr(p)
    mid = float(np.mean(p.schedule["values"]))
    r = cli("compensate", "1.2.h5", "--params", "sched.json", "--schedule-value", repr(mid),
            "-o", "sched_fixed.h5", cwd=work)
    assert r.returncode == 0, r.stderr
    r = cli("compensate", "1.2.h5", "--params", "sched.json", "--schedule-column", "distance",
            "-o", "sched_col.h5", cwd=work)
    assert r.returncode == 0, r.stderr
    with h5py.File(work / "1.2.h5") as f:
        y, dist = f["validation/y"][...], f["validation/distance"][...]
    for out, s in (("sched_fixed.h5", mid), ("sched_col.h5", dist)):
        y_comp, e_hat = xmrsim.compensate(p, y, schedule=s)
        with h5py.File(work / out) as f:
            assert np.array_equal(y_comp, f["validation/y_comp"][...]), out
            assert np.array_equal(e_hat, f["validation/e_hat"][...]), out
    with pytest.raises(ValueError, match="scheduled model"):
        xmrsim.compensate(p, y)
    with pytest.raises(ValueError, match="schedule: 3 values"):
        xmrsim.compensate(p, y, schedule=[1.0, 2.0, 3.0])
    with pytest.warns(RuntimeWarning, match="outside the calibrated range"):
        xmrsim.compensate(p, y, schedule=1.0)  # 1 m: far beyond the sets
    plain = xmrsim.Params([5.0], [0.01])
    with pytest.raises(ValueError, match="not a schedule"):
        xmrsim.compensate(plain, y, schedule=mid)


def test_every_function_takes_lists_series_float32_and_ints(sim):
    """calibrate, compensate, hme and suitability give the float64 results for the same values
    as a list, a pandas Series (when pandas is present) and an array of another real dtype that
    holds them exactly; a 2-D array raises ValueError naming the argument."""
    cal, val = sim["calibration"], sim["validation"]
    x = np.round(cal["x"] * 1024) / 1024  # multiples of 2^-10 deg below 360: exact in float32
    y = np.round(cal["y"] * 1024) / 1024
    forms = [lambda a: list(a), lambda a: a.astype(np.float32)]
    try:
        import pandas
        forms.append(lambda a: pandas.Series(a))
    except ImportError:
        pass
    want_p = xmrsim.calibrate(x, y, domains=3)
    want_s = xmrsim.suitability(x, y)
    want_c = xmrsim.compensate(want_p, y)
    for form in forms:
        assert xmrsim.calibrate(form(x), form(y), domains=3) == want_p
        assert xmrsim.suitability(form(x), form(y)) == want_s
        assert np.array_equal(xmrsim.compensate(want_p, form(y))[0], want_c[0])
        assert xmrsim.hme(form(x), form(y), want_c[0]) == xmrsim.hme(x, y, want_c[0])
    ints = (np.round(y * 4)).astype(np.int64)
    assert np.array_equal(xmrsim.compensate(want_p, ints)[0],
                          xmrsim.compensate(want_p, ints.astype(float))[0])
    for fn, args in ((xmrsim.calibrate, (x, np.column_stack([y, y]))),
                     (xmrsim.suitability, (x, np.column_stack([y, y]))),
                     (xmrsim.hme, (x, np.column_stack([y, y])))):
        with pytest.raises(ValueError, match="y: expected a 1-D array"):
            fn(*args)

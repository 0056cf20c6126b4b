"""The Python module `segflow` against the data of tests/data and against closed forms.

Run from the repository root after installing the wheel (docs/python.md):
    python -m pytest python/tests
"""

import pathlib

import numpy as np
import pytest

import segflow

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
ASYM = DATA / "shared-asymmetric"
DUMPS = DATA / "liggghts_dump"


def read_csv(path):
    """The CSV as a dict of columns, read without segflow."""
    rows = np.genfromtxt(path, delimiter=",", names=True)
    return {name: rows[name] for name in rows.dtype.names}


def read_truth(path):
    """`truth.toml`: `key = value` lines (numbers, and the effects list)."""
    out = {}
    for line in path.read_text().splitlines():
        key, _, value = line.partition("=")
        key, value = key.strip(), value.strip()
        if value.startswith("["):
            out[key] = [v.strip().strip('"') for v in value.strip("[]").split(",")]
        elif value:
            out[key] = float(value)
    return out


def test_version_is_the_wheels_and_build_names_the_commit():
    assert segflow.__version__ == "0.1.0"
    assert segflow.build.startswith("segflow 0.1.0 (commit ")


def test_dataset_columns_are_the_csv_file():
    ds = segflow.load_dataset(ASYM)
    assert ds.name == "shared-asymmetric"
    assert ds.height == pytest.approx(0.03)
    assert (ds.d_small, ds.d_large, ds.c_mean) == (0.002, 0.004, 0.5)
    csv = read_csv(ASYM / "profiles.csv")
    cols = ds.columns()
    assert len(ds) == len(csv["t"])
    for name in ["t", "y", "c", "c_err", "gamma_dot"]:
        np.testing.assert_allclose(cols[name], csv[name], rtol=0, atol=1e-12)


def test_gridded_profiles_have_the_shape_of_the_data():
    ds = segflow.Dataset(str(ASYM))
    p = ds.profiles()
    csv = read_csv(ASYM / "profiles.csv")
    times = np.unique(csv["t"])
    ys = np.unique(csv["y"])
    np.testing.assert_allclose(p["t"], times)
    np.testing.assert_allclose(p["y"], ys)
    assert p["c"].shape == (len(times), len(ys))
    # c at (time i, bin k) is the row with that t and y.
    i, k = 3, 7
    row = (csv["t"] == times[i]) & (csv["y"] == ys[k])
    assert p["c"][i, k] == pytest.approx(csv["c"][row][0])


def test_fit_recovers_the_truth_and_returns_model_and_residuals():
    truth = read_truth(ASYM / "truth.toml")
    f = segflow.fit(ASYM, effects=truth["effects"])
    assert f["effects"] == ["asymmetric"]
    for name in ["beta", "alpha"]:
        p = f["params"][name]
        lo, hi = p["ci95"]
        assert lo < p["value"] < hi
        # the truth within 3 standard errors
        assert abs(p["value"] - truth[name]) < 3 * p["std_err"], (name, p, truth[name])
    assert 0.5 < f["chi2_red"] < 1.5
    pr = f["profiles"]
    assert pr["c_model"].shape == pr["c"].shape == (len(pr["t"]), len(pr["y"]))
    np.testing.assert_allclose(pr["residual"], (pr["c"] - pr["c_model"]) / pr["c_err"], atol=1e-9)
    # chi2 is the sum of squared residuals
    assert np.sum(pr["residual"] ** 2) == pytest.approx(f["chi2"], rel=1e-6)
    # the long table has one row per (time, bin)
    tab = pr["table"]
    assert len(tab["t"]) == pr["c"].size
    np.testing.assert_allclose(tab["c_model"], pr["c_model"].ravel())


def test_fit_takes_a_dataset_object_and_measurement_options():
    ds = segflow.load_dataset(ASYM)
    a = segflow.fit(ds)
    b = segflow.fit(str(ASYM), effects="linear", flow="measured", boundary="include")
    assert a["effects"] == b["effects"] == ["linear"]
    assert a["measurement"]["flow"] == "mean"
    assert b["measurement"]["flow"] == "measured"
    # the base model misfits these data badly
    assert a["chi2_red"] > 10


def test_diagnose_auto_finds_the_missing_effect(tmp_path):
    d = segflow.diagnose(ASYM, auto=True, plots=tmp_path / "plots")
    assert [s["effects"] for s in d["steps"]][-1] == ["asymmetric"]
    assert d["steps"][0]["chi2_red"] > d["steps"][-1]["chi2_red"]
    assert d["verdict"] == "adequate"
    assert d["final"]["effects"] == ["asymmetric"]
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "history.svg",
        "profiles.svg",
        "residuals.svg",
        "residuals_start.svg",
    ]
    # parameters in the one shape of every JSON file: by name, with name and unit
    beta = d["final"]["params"]["beta"]
    assert beta["name"] == "beta" and beta["unit"] == "1"
    one = segflow.diagnose(ASYM)
    assert one["verdict"] == "add"
    assert one["suggested"] == "asymmetric"
    assert one["regions"], "the linear model's misfit has systematic regions"
    assert one["profiles"]["residual"].shape == one["profiles"]["c"].shape


def test_predict_matches_the_closed_form():
    beta, alpha, c, dbar, g, h = 2.0, 0.5, 0.3, 0.5, 20.0, 0.03
    p = segflow.predict(beta=beta, alpha=alpha, c=c, size_ratio=dbar, shear_rate=g, height=h)
    pe = (beta + (1 - c) * alpha) * (1 - dbar)
    assert p["Pe"] == pytest.approx(pe)
    assert p["t_S"] == pytest.approx(100 / (pe * g))
    assert p["f_crit"] == pytest.approx(pe * g / 100)
    assert p["L_crit"] == pytest.approx(50 * h / pe)
    assert "L_crit" not in segflow.predict(beta=beta, c=c, size_ratio=dbar, shear_rate=g)


def test_solve_conserves_the_small_species(tmp_path):
    model = tmp_path / "m.toml"
    model.write_text(
        """version = 1
[mixture]
d_small = 0.002
d_large = 0.004
[flow]
height = 0.03
bins = 20
shear_rate = 20.0
[initial]
c_mean = 0.4
[model]
params = { beta = 3.0 }
[output]
times = [0, 5, 20, 200]
"""
    )
    s = segflow.solve(model)
    assert s["c"].shape == (4, 20)
    np.testing.assert_allclose(s["t"], [0, 5, 20, 200])
    np.testing.assert_allclose(s["c"][0], 0.4)
    # equal bins: the depth mean is the bin mean, conserved by the conservative scheme
    np.testing.assert_allclose(s["c"].mean(axis=1), 0.4, atol=1e-9)
    # small particles sink: more of them near the base at the end
    assert s["c"][-1, 0] > 0.9 and s["c"][-1, -1] < 0.1
    assert not list(tmp_path.glob("*.csv")), "solve() writes no file"


def test_coarse_grain_writes_a_dataset_that_fits(tmp_path):
    out = tmp_path / "chute"
    summary = segflow.coarse_grain(
        sorted(DUMPS.glob("flow_*.dump")),
        out,
        bins=10,
        small_type=[1],
        wall_types=[3],
        timestep_size=1.3e-5,
    )
    assert summary["snapshots"] == 3
    assert summary["bins"] == 10
    ds = segflow.load_dataset(out)
    assert len(ds) == summary["rows"]
    assert ds.d_small == pytest.approx(0.002) and ds.d_large == pytest.approx(0.004)
    assert summary["height"] == pytest.approx(ds.height)
    assert ds.profiles()["c"].shape[1] == 10


def test_errors_are_exceptions_with_the_rust_message(tmp_path):
    with pytest.raises(segflow.SegflowError, match="no-such-dataset"):
        segflow.load_dataset(tmp_path / "no-such-dataset")
    with pytest.raises(segflow.UsageError, match="bins"):
        segflow.coarse_grain([DUMPS / "flow_767308.dump"], tmp_path / "x", bins=0)
    with pytest.raises(segflow.UsageError, match="--no-such-option"):
        segflow.fit(ASYM, no_such_option=1)
    with pytest.raises(segflow.UsageError, match="nonsense"):
        segflow.fit(ASYM, effects=["nonsense"])
    with pytest.raises(segflow.UsageError, match="size-ratio|size_ratio|dbar"):
        segflow.predict(beta=1.0, c=0.5, size_ratio=1.5, shear_rate=10.0)
    assert issubclass(segflow.UsageError, segflow.SegflowError)

"""The polynomial model against NASA's own implementation: every row of the golden oracle."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from guamtune.vehicle.numbering import engine_to_paper
from guamtune.vehicle.polynomial.tables import FORCE_RESPONSES

FM_COLS = ["X", "Y", "Z", "L", "M", "N"]
# the oracle's static columns: "static_" + the response names of the hover and transition models
STATIC_COLS = ["static_" + name for name in FORCE_RESPONSES]


def golden_inputs(df: pd.DataFrame):
    X = df[["u_fps", "v_fps", "w_fps", "p_rps", "q_rps", "r_rps"]].to_numpy()
    S = df[["d_left_aileron", "d_right_aileron", "d_left_elevator", "d_right_elevator", "d_rudder"]].to_numpy()
    R = engine_to_paper(df[[f"n{k}_rad_s" for k in range(1, 10)]].to_numpy())
    return X, R, S, df["rho_slug_ft3"].to_numpy(), df["a_fps"].to_numpy()


@pytest.fixture(scope="module")
def golden(guam_data_dir) -> pd.DataFrame:
    return pd.read_csv(guam_data_dir / "golden" / "aero_public.csv")


def relative_error(got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return np.abs(got - ref) / (1.0 + np.abs(ref))


def test_every_golden_row(polynomial_vehicle, golden):
    assert len(golden) == 3070
    fm, static, invalid = polynomial_vehicle.evaluate_batch(*golden_inputs(golden))
    err = relative_error(fm, golden[FM_COLS].to_numpy())
    err_static = relative_error(static, golden[STATIC_COLS].to_numpy())
    worst = int(np.argmax(err.max(axis=1)))
    assert err.max() <= 1e-6, f"worst row {worst}: {err[worst]}"
    assert err_static.max() <= 1e-6
    assert np.array_equal(invalid, golden["invalid_speed"].to_numpy().astype(bool))
    assert np.array_equal(invalid, golden["invalid_prop_speed"].to_numpy().astype(bool))
    # every branch of MODEL.md is exercised, including the rows with no valid branch
    assert invalid.any() and (~invalid).any()


def test_guam_trim_points(polynomial_vehicle, guam_data_dir):
    """The 84 points of NASA's own trim table, evaluated by NASA's implementation."""
    df = pd.read_csv(guam_data_dir / "golden" / "aero_guam_trims.csv")
    fm, static, invalid = polynomial_vehicle.evaluate_batch(*golden_inputs(df))
    assert relative_error(fm, df[FM_COLS].to_numpy()).max() <= 1e-6
    assert relative_error(static, df[STATIC_COLS].to_numpy()).max() <= 1e-6


def test_single_call_equals_batch(polynomial_vehicle, golden):
    X, R, S, rho, a = golden_inputs(golden.iloc[::97])
    batch = polynomial_vehicle.forces_moments_batch(X, R, S, rho, a)
    for i in range(len(X)):
        np.testing.assert_array_equal(polynomial_vehicle.forces_moments(X[i], R[i], S[i], rho[i], a[i]), batch[i])


def test_compiled_kernels_agree_with_pure_python_reference(polynomial_vehicle, golden):
    """The specialised numba kernels against the table-driven kernels run as plain Python."""
    ref = polynomial_vehicle.reference_kernels()
    rows = golden.iloc[::23]
    X, R, S, rho, a = golden_inputs(rows)
    fast = polynomial_vehicle.forces_moments_batch(X, R, S, rho, a)
    out, st = np.empty(6), np.empty(6)
    for i in range(len(X)):
        ref.forces_moments_full(X[i], R[i], S[i], rho[i], a[i], polynomial_vehicle.params, out, st)
        np.testing.assert_allclose(fast[i], out, rtol=1e-12, atol=1e-9)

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


def _kernel_rows(vehicle, X, R, S, rho, a):
    """The plant's vehicle kernel (``vehicle.kernel``, tables built in) called from compiled code, row by row."""
    from numba import njit

    fm = vehicle.kernel.fm

    @njit
    def rows(X, R, S, rho, a, params, out, code):
        for i in range(X.shape[0]):
            code[i] = fm(X[i], R[i], S[i], rho[i], a[i], params, out[i])

    out, code = np.empty((len(X), 6)), np.empty(len(X), dtype=np.int64)
    rows(X, R, S, rho, a, vehicle.kernel.params, out, code)
    return out, code


@pytest.mark.parametrize("blended", [False, True])
def test_plant_kernel_equals_batch(polynomial_vehicle, blended_vehicle, golden, blended):
    """The plant's kernel, with the tables built in and only the switches passed, is the batch entry bit for bit, and
    honours the slow-rotor switch: the blended vehicle's kernel flies the points NASA's model leaves."""
    vehicle = blended_vehicle if blended else polynomial_vehicle
    X, R, S, rho, a = golden_inputs(golden)
    R = R.copy()
    R[::5, 6] = 40.0  # N7 at 382 RPM: outside NASA's model under 49 kt, inside the slow-rotor blending
    out, code = _kernel_rows(vehicle, X, R, S, rho, a)
    fm, _, invalid = vehicle.evaluate_batch(X, R, S, rho, a)
    np.testing.assert_array_equal(out, fm)
    np.testing.assert_array_equal(code != 0, invalid)
    other = polynomial_vehicle if blended else blended_vehicle
    assert (_kernel_rows(other, X, R, S, rho, a)[1] != code).sum() > 100


def test_isolated_propulsors_share_flow_angles_exactly(polynomial_vehicle):
    """Rotors mounted alike share their flow angles (and, at equal speeds, their coefficients) when the body does not
    rotate, and a flow buffer keeps results across calls at the same flow: the sum over all rotors equals, bit for bit,
    the sum of each rotor computed alone in a fresh buffer (where nothing is shared), also at signed zero velocities,
    and a buffer reused across speeds and flows gives what a fresh one gives."""
    kern = polynomial_vehicle.kernels
    T = kern.tables_of(polynomial_vehicle.params)
    iso = kern.isolated_propulsors
    groups = polynomial_vehicle.params[25]
    assert sorted(np.bincount(groups[:8])[np.unique(groups[:8])]) == [2, 2, 4] and groups[8] == 8
    distinct = np.r_[np.linspace(14.0, 17.0, 8), 12.0] * 60.0
    equal = np.r_[np.full(8, 15.0), 12.0] * 60.0
    kept = kern.flow_buffers(1)[0]
    for u, v, w, p, q, r in [(20.0, 0.0, 2.0, 0.0, 0.0, 0.0), (-3.0, -0.0, 0.0, 0.0, 0.0, 0.0),
                             (60.0, 1.5, -0.0, 0.0, 0.0, 0.0), (0.0, 0.0, -8.0, 0.0, 0.0, 0.0),
                             (30.0, 1.0, 2.0, 0.01, -0.02, 0.03)]:
        for rpm in (distinct, equal, distinct):
            together = np.array(iso(T, u, v, w, p, q, r, rpm, 0.0023769, 1116.45, kern.flow_buffers(1)[0]))
            alone = np.zeros(6)
            for k in range(9):
                only = np.zeros(9)
                only[k] = rpm[k]
                alone += iso(T, u, v, w, p, q, r, only, 0.0023769, 1116.45, kern.flow_buffers(1)[0])
            np.testing.assert_array_equal(together, alone)
            np.testing.assert_array_equal(iso(T, u, v, w, p, q, r, rpm, 0.0023769, 1116.45, kept), together)
    idle = iso(T, 20.0, 0.0, 2.0, 0.0, 0.0, 0.0, np.zeros(9), 0.0023769, 1116.45, kept)
    assert np.array_equal(idle, np.zeros(6))
    nan = iso(T, 20.0, 0.0, 2.0, 0.0, 0.0, 0.0, np.r_[np.zeros(8), np.nan], 0.0023769, 1116.45, kept)
    assert np.isnan(nan).all()  # a NaN speed is not "not turning"

"""Issue 2: the polynomial model's forces and moments (single call, batch of 1,000) and one plant derivative,
each against the pure-Python/numpy execution of the same code, measured side by side in one run."""

from __future__ import annotations

import numpy as np
import pandas as pd

from bench.common import guam_data_dir, time_per_call

POINTS = {
    "hover": (np.zeros(6), np.r_[np.full(8, 94.8), 0.0]),
    "transition 60 ft/s": (np.array([60.0, 0.5, 6.0, 0.01, 0.02, 0.01]), np.r_[np.full(8, 80.0), 75.0]),
    "transition-cruise blend 120 ft/s": (np.array([120.0, 0.0, 8.0, 0.0, 0.01, 0.0]), np.r_[np.full(8, 30.0), 110.0]),
    "cruise 180 ft/s": (np.array([180.0, 0.0, 12.0, 0.0, 0.0, 0.0]), np.r_[np.zeros(8), 115.0]),
}


def run() -> dict:
    from guamtune.simulation.plant import Plant
    from guamtune.simulation.plant_numpy import numpy_derivative
    from guamtune.vehicle import load_vehicle
    from guamtune.vehicle.numbering import engine_to_paper

    data = guam_data_dir()
    veh = load_vehicle("polynomial", guam_data=data)
    ref = veh.reference_kernels()
    params = veh.params
    surf = np.radians([1.0, -1.0, 0.5, 0.5, 0.2])
    rho, a = 0.0023769, 1116.45
    out = {"single_call": {}, "batch_1000": {}, "plant_derivative": {}}
    o6, s6 = np.empty(6), np.empty(6)
    for name, (x, rot) in POINTS.items():
        fast = time_per_call(lambda: veh.forces_moments(x, rot, surf, rho, a), 3000)
        slow = time_per_call(lambda: ref.forces_moments_full(x, rot, surf, rho, a, params, o6, s6), 20, repeat=5)
        out["single_call"][name] = {"compiled_us": fast["median_s"] * 1e6, "reference_us": slow["median_s"] * 1e6,
                                    "speedup": slow["median_s"] / fast["median_s"]}

    df = pd.read_csv(f"{data}/golden/aero_public.csv").iloc[:1000]
    X = df[["u_fps", "v_fps", "w_fps", "p_rps", "q_rps", "r_rps"]].to_numpy()
    S = df[["d_left_aileron", "d_right_aileron", "d_left_elevator", "d_right_elevator", "d_rudder"]].to_numpy()
    R = engine_to_paper(df[[f"n{k}_rad_s" for k in range(1, 10)]].to_numpy())
    rh, aa = df["rho_slug_ft3"].to_numpy(), df["a_fps"].to_numpy()
    fast = time_per_call(lambda: veh.forces_moments_batch(X, R, S, rh, aa), 20)

    def slow_batch():
        for i in range(0, 1000, 20):  # a twentieth of the rows, scaled below
            ref.forces_moments_full(X[i], R[i], S[i], rh[i], aa[i], params, o6, s6)

    slow = time_per_call(slow_batch, 1, repeat=3)
    out["batch_1000"] = {"compiled_ms": fast["median_s"] * 1e3, "per_point_us": fast["median_s"] * 1e3,
                         "reference_ms": slow["median_s"] * 20 * 1e3, "speedup": slow["median_s"] * 20 / fast["median_s"]}

    plant = Plant(veh)
    state = plant.initial_state(velocity_body_ft_s=(60.0, 0.0, 6.0), rates_rad_s=(0.01, 0.02, 0.0),
                                euler_rad=(0.01, 0.07, 0.3), effectors13=np.r_[np.full(8, 80.0), 75.0, -0.1, 0, 0, 0])
    cmd = np.r_[np.full(8, 81.0), 76.0, -0.1, 0.01, 0.0, 0.0]
    fast = time_per_call(lambda: plant.derivative(state, cmd), 3000)
    slow = time_per_call(lambda: numpy_derivative(plant, state, cmd), 300)
    np.testing.assert_allclose(plant.derivative(state, cmd), numpy_derivative(plant, state, cmd), rtol=1e-10, atol=1e-12)
    out["plant_derivative"] = {"compiled_us": fast["median_s"] * 1e6, "numpy_reference_us": slow["median_s"] * 1e6,
                               "speedup": slow["median_s"] / fast["median_s"],
                               "note": "reference: the plant's equations in numpy, calling the vehicle's forces_moments"}
    return out

"""The flight figures: the path-deviation figure is written, shows the deviation, and its labels come from the
metrics' label table."""

from __future__ import annotations

import numpy as np

from guamtune.metrics import FlightLog, compute_metrics, metric_label
from guamtune.plotting import flight_plots
from guamtune.scenario import Profile, Ramps, profile_trajectory
from guamtune.flight.closed_loop import FlightResult

DT = 0.01


def _flight(offset_east_ft: float) -> tuple[FlightResult, object]:
    """A flight along a straight 50 ft/s line, ``offset_east_ft`` beside it all the way."""
    traj = profile_trajectory(Profile(20.0, Ramps(50.0), Ramps(0.0), Ramps(0.0)), np.zeros(3), 0.0, "line", {})
    t = np.arange(0.0, 20.0 + DT / 2, DT)
    ref = traj.evaluate(t)
    n = len(t)
    log = FlightLog(time_s=t, position_ned_ft=ref.position_ned_ft + [0.0, offset_east_ft, 0.0],
                    velocity_ned_ft_s=ref.velocity_ned_ft_s, velocity_body_ft_s=ref.velocity_ned_ft_s,
                    euler_rad=np.zeros((n, 3)), rates_rad_s=np.zeros((n, 3)),
                    commands=np.tile(np.r_[[100.0] * 8, [50.0], [-0.1, 0, 0, 0]], (n, 1)),
                    effectors=np.tile(np.r_[[100.0] * 8, [50.0], [0.0] * 5], (n, 1)))
    flight = FlightResult(scenario="line", controller="fake", aero="none", log=log,
                          metrics=compute_metrics(log, traj), simulation=None)
    return flight, traj


def test_every_evaluation_gets_a_path_deviation_figure_labelled_from_the_table(tmp_path, monkeypatch):
    flight, traj = _flight(3.0)
    figures = {}

    def keep(fig, path):
        figures[path.name] = [(ax.get_xlabel(), ax.get_ylabel(), [line.get_ydata() for line in ax.get_lines()])
                              for ax in fig.axes]
        return save(fig, path)

    save = flight_plots.save_figure
    monkeypatch.setattr(flight_plots, "save_figure", keep)
    paths = flight_plots.plot_flights([flight], traj, tmp_path)
    assert tmp_path / "path_deviation.png" in paths and (tmp_path / "path_deviation.png").stat().st_size > 10_000
    (_, dev_label, dev_lines), (_, err_label, _) = figures["path_deviation.png"]
    assert dev_label == metric_label("path_deviation_ft") == "path deviation (ft)"
    assert err_label == metric_label("position_error_ft")
    np.testing.assert_allclose(dev_lines[0], 3.0, atol=1e-6)  # the flight's deviation, 3 ft all the way
    # the 3D trajectory is paired with the same deviation panel
    assert [a[1] for a in figures["trajectory_3d.png"]][-1] == metric_label("path_deviation_ft")
    np.testing.assert_allclose(figures["trajectory_3d.png"][-1][2][0], 3.0, atol=1e-6)


def test_search_figures_are_labelled_with_the_metrics_and_their_units(tmp_path, monkeypatch):
    from tuning_fakes import AnalyticEvaluator, write_bounds

    from guamtune.plotting import pareto
    from guamtune.tuning import RunOptions, load_bounds, optimize

    bounds = load_bounds(write_bounds(tmp_path))
    optimize(bounds, AnalyticEvaluator.for_bounds(bounds), RunOptions(tmp_path / "run"))
    labels = {}

    def keep(fig, path):
        labels[path.name] = [ax.get_xlabel() for ax in fig.axes] + [ax.get_ylabel() for ax in fig.axes]
        fig.canvas.draw()
        for ax in fig.axes:  # every axis label inside the figure (the hypervolume's was cut)
            for label in (ax.xaxis.label, ax.yaxis.label):
                box = label.get_window_extent()
                if label.get_text():
                    assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= fig.bbox.x1 and box.y1 <= fig.bbox.y1, \
                        (path.name, label.get_text())
        return save(fig, path)

    save = pareto.save_figure
    monkeypatch.setattr(pareto, "save_figure", keep)
    pareto.plot_pareto(tmp_path / "run")
    front = " | ".join(labels["front.png"])
    assert "max path deviation (ft)\nobjective tracking, on hover_to_60" in front
    assert "control effort, RMS (normalised)\nobjective effort, on hover_to_60" in front
    assert "max_path_deviation_ft" not in front and "control_effort_rms" not in front
    assert metric_label("max_path_deviation_ft") in " ".join(labels["variables.png"])  # the colour bar
    assert "hypervolume.png" in labels

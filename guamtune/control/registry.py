"""The controller kinds: for each, its parameters (declared once), its config reader and its controller factory.

A controller file has one mapping named by its kind (``rslqr:`` or ``mpc:``); its keys are the kind's
``parameters`` and the ``outer_loop`` mapping every kind shares (``OUTER_LOOP_PARAMETERS``).  A controller, of
any kind, is a ``Controller``: what the closed loop flies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterator, Mapping, Protocol, Sequence

from guamtune.control.mpc import MPC_PARAMETERS, EffectorFaultModel, MPCController, mpc_config_from_section
from guamtune.control.outer_loop import OUTER_LOOP_PARAMETERS, Reference
from guamtune.control.parameters import Parameter
from guamtune.control.rslqr import RSLQR_PARAMETERS, RSLQRDesign, rslqr_controller
from guamtune.io.strict_yaml import Document, Section
from guamtune.simulation.simulate import Controller as SampledController
from guamtune.trim.lpv import LPVModel


class Controller(SampledController, Protocol):
    """What a flight flies: a sampled controller (``sample_time_s``, ``reset`` at the start, ``update`` every
    sample) with ``stats()`` at the end (solver statistics, reported as ``solver_*`` metrics; may be empty)."""

    def stats(self) -> dict[str, float]: ...


@dataclass(frozen=True)
class ControllerKind:
    """A kind of controller: its key in a controller file, its parameters, its reader and its factory.

    ``build(config, lpv, reference, faults)`` makes a controller of a config ``read`` returned; ``faults`` are
    the scenario's rotor faults, used when the config's ``fault_knowledge`` (every kind has that parameter,
    ``guamtune.control.knowledge``) is ``declared``.
    """

    name: str
    doc: str
    parameters: Mapping[str, Parameter]
    read: Callable[[Section], Any]
    build: Callable[[Any, LPVModel, Reference, Sequence[EffectorFaultModel]], Controller]

    def config_from_mapping(self, data: Mapping[str, Any], source: str) -> Any:
        """The config of a mapping that is no file (a search's candidate), checked as a file's; errors name
        ``source``."""
        return self.read(Document.in_memory(dict(data), source).root())

    def all_parameters(self) -> Iterator[tuple[str, Parameter]]:
        """Every parameter by its key path: the kind's, then the shared outer loop's (``outer_loop.kx``)."""
        yield from self.parameters.items()
        for name, p in OUTER_LOOP_PARAMETERS.items():
            yield f"outer_loop.{name}", p


def _mpc(config, lpv, reference, faults) -> MPCController:
    return MPCController(lpv, config, reference, faults=faults)


CONTROLLER_KINDS: dict[str, ControllerKind] = {
    "rslqr": ControllerKind("rslqr", "gain-scheduled robust servomechanism LQR (the baseline)", RSLQR_PARAMETERS,
                            RSLQRDesign.from_section, rslqr_controller),
    "mpc": ControllerKind("mpc", "adaptive LPV model predictive control (kx, kp, ki also at the top)",
                          MPC_PARAMETERS, mpc_config_from_section, _mpc),
}


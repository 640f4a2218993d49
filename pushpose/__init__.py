"""pushpose: a validation harness for planar pushing physics.

The analytic contact-motion model of Jia & Erdmann, *Pose from Pushing* (ICRA 1996), and
physics-engine backends behind one :class:`PushSimulator` interface. Importing this
package imports no engine and no compiler; backends load when asked for by name.
"""

from pushpose.fingerprint import configure_numba_cache

configure_numba_cache()  # before any module imports numba: machine code is cached per source hash

from pushpose.errors import BackendError, BackendUnavailable, PushposeError, ScenarioError  # noqa: E402
from pushpose.registry import get_backend, list_backends, make_backend, register_backend  # noqa: E402
from pushpose.scenario import Scenario, load_scenario, parse_scenario  # noqa: E402
from pushpose.simulator import PushSimulator, Setting  # noqa: E402
from pushpose.trajectory import Event, Trajectory  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "BackendError",
    "BackendUnavailable",
    "Event",
    "PushSimulator",
    "PushposeError",
    "Scenario",
    "ScenarioError",
    "Setting",
    "Trajectory",
    "__version__",
    "get_backend",
    "list_backends",
    "load_scenario",
    "make_backend",
    "parse_scenario",
    "register_backend",
    "simulate",
]


def simulate(scenario: Scenario, backend: str = "analytic", **settings) -> Trajectory:
    """Run one push of ``scenario`` on the backend named ``backend``."""
    return make_backend(backend, **settings).run(scenario)

"""The vehicle's heading planning and control package.

Standard library only (Python >= 3.8): this is the code that runs on the
vehicle, and the code the replay engine re-runs. Nothing here reads a clock,
a file or the network, except the ROS adapter ``ros1_node``, which is not
imported here.
"""

from .allocator import THRUSTER_SIGNS, ThrustAllocator, allocate_thrust, b_matrix, pseudo_inverse, wrench
from .angles import wrap180, wrap360
from .config import AllocatorConfig, ControllerConfig, PidConfig, PlannerConfig
from .controller import HeadingController, SonarFrameAssembler
from .errors import ConfigError, EventError, UuvlabError
from .messages import PROBES, HeadingPlan, PidTerms, PlanStatus, SonarFrame, ThrusterCommand, YawControl
from .pid import HeadingPid, ZieglerNicholsGains, ziegler_nichols
from .planner import plan_heading
from .version import __version__

__all__ = [
    "__version__",
    "PROBES",
    "THRUSTER_SIGNS",
    "AllocatorConfig",
    "ConfigError",
    "ControllerConfig",
    "EventError",
    "HeadingController",
    "HeadingPid",
    "HeadingPlan",
    "PidConfig",
    "PidTerms",
    "PlanStatus",
    "PlannerConfig",
    "SonarFrame",
    "SonarFrameAssembler",
    "ThrustAllocator",
    "ThrusterCommand",
    "UuvlabError",
    "YawControl",
    "ZieglerNicholsGains",
    "allocate_thrust",
    "b_matrix",
    "plan_heading",
    "pseudo_inverse",
    "wrap180",
    "wrap360",
    "wrench",
    "ziegler_nichols",
]

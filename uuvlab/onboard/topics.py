"""The vehicle's default topic names (DESIGN 4): the one place they are spelt.

They live in the onboard package because the vehicle's node needs them and
imports nothing else of uuvlab; the log layer's contract re-exports them.
"""

from __future__ import annotations

from typing import Dict, Tuple

from .messages import PROBES

SONAR_TOPICS: Dict[str, str] = {probe: "/sonar/" + probe for probe in PROBES}
COMPASS_TOPIC = "/compass/heading"
TARGET_TOPIC = "/heading/target"
#: every topic the heading node subscribes to (what `uuvlab play` can publish)
INPUT_TOPICS: Tuple[str, ...] = (*SONAR_TOPICS.values(), COMPASS_TOPIC, TARGET_TOPIC)
PLAN_TOPIC = "/heading/plan"
CONTROL_TOPIC = "/heading/control"
THRUSTER_TOPIC = "/thrusters/command"
GROUND_TRUTH_TOPIC = "/sim/ground_truth"
#: Simulated vehicle only: the thrust the drive board applied (zero after its watchdog fired).
THRUST_APPLIED_TOPIC = "/sim/thrust_applied"
CONFIG_TOPIC = "/uuvlab/config"

"""Column names of the MissionLog signal tables: the contract between the
readers (which fill them), and replay, metrics and the dashboard (which read them).

Every table has the common columns first: ``t_s`` (float seconds of the
message's header stamp from the log's start), ``stamp_ns`` (int64 header
stamp), ``log_time_ns`` (int64 time the recorder stored it) and ``seq`` (int64
position of the message in the file's log-time order over all topics, ties in
file order: replay sorts on it).

The /uuvlab/config JSON is ``{"software_version": str, "controller":
ControllerConfig.to_dict(), ...}``; further keys (a simulator scenario, say)
may follow.
"""

from __future__ import annotations

from uuvlab.onboard import PROBES

COMMON: tuple[str, ...] = ("t_s", "stamp_ns", "log_time_ns", "seq")

RANGES = COMMON + ("probe", "range_m", "min_range_m", "max_range_m")
HEADING = COMMON + ("heading_deg",)
TARGET = COMMON + ("heading_deg",)
PLAN = COMMON + (
    "heading_stamp_ns",
    *(f"{p}_stamp_ns" for p in PROBES),
    *(f"{p}_range_m" for p in PROBES),
    "alpha1_deg",
    "alpha2_deg",
    "alpha3_deg",
    "desired_heading_deg",
    "target_heading_deg",
    "lateral_offset_m",
    "status",
)
CONTROL = COMMON + (
    "plan_stamp_ns",
    "desired_heading_deg",
    "error_deg",
    "yaw_moment_nm",
    "surge_force_n",
    "sway_force_n",
    "p_term",
    "i_term",
    "d_term",
)
THRUSTERS = COMMON + ("t1_n", "t2_n", "t3_n", "t4_n", "scale", "saturated", "yaw_saturated")
GROUND_TRUTH = COMMON + (
    "x_m",
    "y_m",
    "heading_deg",
    "lateral_offset_m",
    "station_m",
    "surge_mps",
    "sway_mps",
    "yaw_rate_dps",
)

#: MissionLog attribute name -> its columns.
TABLES: dict[str, tuple[str, ...]] = {
    "ranges": RANGES,
    "heading": HEADING,
    "target": TARGET,
    "plan": PLAN,
    "control": CONTROL,
    "thrusters": THRUSTERS,
    "ground_truth": GROUND_TRUTH,
}

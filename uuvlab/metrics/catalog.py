"""The catalog of a score's flat figures: names and DuckDB column types, in report order.

Apart from ``score`` (which fills them) so that what only needs the names (the
campaign store's schema, the CLI registrar, the docs) imports neither numpy nor
pandas.
"""

from __future__ import annotations

from uuvlab.onboard import PROBES

#: Flat scalar figures of a RunScore, with their DuckDB column types, in report order.
FIGURES: tuple[tuple[str, str], ...] = (
    ("max_abs_deviation_deg", "DOUBLE"),
    ("mean_deviation_deg", "DOUBLE"),
    ("std_deviation_deg", "DOUBLE"),
    ("settling_time_s", "DOUBLE"),
    ("overshoot_deg", "DOUBLE"),
    ("rms_deviation_deg", "DOUBLE"),
    ("iae_deg_s", "DOUBLE"),
    ("within_2deg_share", "DOUBLE"),
    ("within_5deg_share", "DOUBLE"),
    ("window_start_s", "DOUBLE"),
    ("window_end_s", "DOUBLE"),
    ("window_samples", "BIGINT"),
    ("window_duration_s", "DOUBLE"),
    ("engaged_samples", "BIGINT"),
    ("excluded_spans", "VARCHAR"),
    ("window_note", "VARCHAR"),
    ("heading_samples", "BIGINT"),
    ("nan_samples", "BIGINT"),
    ("untargeted_samples", "BIGINT"),
    ("gap_count", "BIGINT"),
    ("longest_gap_s", "DOUBLE"),
    ("target_source", "VARCHAR"),
    ("target_changes", "BIGINT"),
    ("alpha3_initial_deg", "DOUBLE"),
    ("alpha3_settle_time_s", "DOUBLE"),
    ("alpha3_samples", "BIGINT"),
    ("rerun_alpha3_initial_deg", "DOUBLE"),
    ("rerun_alpha3_settle_time_s", "DOUBLE"),
    ("replay_verdict", "VARCHAR"),
    ("lateral_mean_m", "DOUBLE"),
    ("lateral_std_m", "DOUBLE"),
    ("lateral_max_abs_m", "DOUBLE"),
    ("lateral_within_band_share", "DOUBLE"),
    ("lateral_final_m", "DOUBLE"),
    ("lateral_samples", "BIGINT"),
    ("gt_lateral_mean_m", "DOUBLE"),
    ("gt_lateral_std_m", "DOUBLE"),
    ("gt_lateral_max_abs_m", "DOUBLE"),
    ("gt_lateral_within_band_share", "DOUBLE"),
    ("gt_lateral_final_m", "DOUBLE"),
    ("gt_lateral_samples", "BIGINT"),
    ("saturation_share", "DOUBLE"),
    ("yaw_saturation_share", "DOUBLE"),
    ("thruster_samples", "BIGINT"),
    *((f"sonar_valid_share_{p}", "DOUBLE") for p in PROBES),
    ("duration_s", "DOUBLE"),
    ("evaluated", "BOOLEAN"),
    ("not_evaluated_reason", "VARCHAR"),
    ("passed", "BOOLEAN"),
)
FIGURE_NAMES: tuple[str, ...] = tuple(name for name, _ in FIGURES)

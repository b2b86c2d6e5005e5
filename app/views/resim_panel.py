"""The closed-loop what-if panel of the Replay page: ``render_resim(entry, overrides)``.

The log is re-simulated in its own world (``uuvlab.resim``): the credibility verdict
comes first (how far to trust what follows, why not CLOSE, and the mode of a log another
controller flew), then the three Table 6 rows, the what-if's effect with its band, the
identified model when the world was reconstructed, and recorded / baseline / what-if
overlaid; an ensemble gives the band. A refusal (``UnusableLogError``) is its one line.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

import appkit
import pandas as pd
import streamlit as st

from uuvlab.errors import UuvlabError
from uuvlab.metrics.format import fmt_value
from uuvlab.plots import resim as figs

if TYPE_CHECKING:
    from uuvlab.resim.result import ResimResult
    from uuvlab.workspace import LogEntry

_VERDICT_TEXT = {
    "EXACT": "the baseline reproduces the recording bit for bit: the what-if is what this world would have done",
    "CLOSE": "the reconstructed world reproduces the recording within the stated bounds: read the estimate",
    "POOR": "the re-simulated world does not reproduce the recording: do not trust this what-if",
}


@st.cache_resource(show_spinner="Re-simulating in closed loop...", max_entries=8)
def _resim(path: str, sha: str, overrides_json: str, ensemble: int) -> ResimResult:
    from uuvlab.logs import open_log
    from uuvlab.resim.api import resim

    overrides = json.loads(overrides_json) or None
    return resim(open_log(path), overrides, ensemble=ensemble, settings=appkit.default_settings(path))


def credibility_ui(result: ResimResult) -> None:
    """The verdict, with what it rests on, before any number."""
    c = result.credibility
    text = f"Credibility: **{c.verdict}**: {_VERDICT_TEXT[c.verdict]}."
    {"EXACT": st.success, "CLOSE": st.warning}.get(c.verdict, st.error)(text)
    if result.world.controller == "foreign":
        from uuvlab.resim.world import FOREIGN_MODE

        st.info(f"Mode: {FOREIGN_MODE} (another controller flew this log: not a re-run of it).")
    if c.reasons:
        st.markdown("Why not CLOSE:\n" + "\n".join(f"- {r}" for r in c.reasons))
    d = c.table6_diff
    st.caption(
        f"World: {result.world.describe()[:400]}. Baseline - recorded: max |e| {fmt_value(d['max_abs_deviation_deg'])}, "
        f"mean {fmt_value(d['mean_deviation_deg'])}, std {fmt_value(d['std_deviation_deg'])} deg; heading RMS "
        f"{fmt_value(c.heading_rms_deg)} deg; commands {c.replay_verdict} ({c.signals_identical} of "
        f"{c.signals_compared} signals identical). CLOSE bounds: "
        + ", ".join(f"{k} {v:g}" for k, v in c.bounds.items())
    )


def render_resim(entry: LogEntry, overrides: dict[str, Any]) -> None:
    """The closed-loop what-if of ``overrides`` on a library log."""
    st.markdown(
        "**Closed-loop what-if**: the vehicle re-simulated with the changed setting, so that its heading "
        "responds (the replay above is open-loop: the recorded inputs through the changed controller)"
    )
    if overrides and all(k.startswith("pid.") for k in overrides):
        st.info(
            "PID gains cannot change the planner's commanded heading in the open-loop replay above (the "
            "recorded sonar frames still drive the planner); in the re-simulation below the vehicle responds."
        )
    ensemble = int(
        st.number_input(
            "Ensemble runs (the band)", min_value=0, max_value=10, value=0, step=1, key=f"resim_ensemble_{entry.sha256}"
        )
    )
    try:
        result = _resim(entry.path, entry.sha256, json.dumps(overrides, sort_keys=True), ensemble)
    except UuvlabError as err:  # a refusal (a vehicle that cannot be identified, no newtons): its reason
        st.error(f"No closed-loop what-if: {err}")
        return
    credibility_ui(result)
    table = figs.table6_frame(result)
    numeric = list(figs.TABLE6_COLUMNS.values())
    st.dataframe(table.style.format(fmt_value, subset=pd.Index(numeric)), hide_index=True, width="stretch")
    st.markdown("**Effect of the what-if** (what-if - baseline, with its band)")
    effect = figs.effect_frame(result)
    st.dataframe(
        effect.style.format(fmt_value, subset=pd.Index(["effect (deg)", "band low", "band high"])),
        hide_index=True,
        width="stretch",
    )
    model = figs.model_frame(result)
    if len(model):
        st.markdown("**Identified yaw model** (95 % intervals)")
        st.dataframe(
            model.style.format(fmt_value, subset=pd.Index(["value", "ci95 low", "ci95 high"])), hide_index=True
        )
    cols = st.columns(2)
    for i, signal in enumerate(figs.SIGNALS):
        with cols[i % 2]:
            st.plotly_chart(figs.overlay_figure(result, signal), key=f"resim_{signal}_{entry.sha256}")
    st.plotly_chart(figs.path_figure(result), key=f"resim_path_{entry.sha256}")

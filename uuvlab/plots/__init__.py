"""Plotly figure builders for the dashboard (the app only renders what these return).

* ``layout``: the layout every figure shares (``BASE_LAYOUT``, ``apply_layout``).
* ``downsample``: min-max and LTTB downsampling of the visible window.
* ``mission``: one run's deviation dashboard (Figs. 4, 12, 15, 16, 17 of the paper).
* ``replay``: recorded vs re-run overlays with residuals, config side by side.
* ``campaign``: Table 6 distributions across the runs of a campaign.
"""

"""uuvlab: log replay and post-mission analysis for tunnel-inspection UUVs.

This module stays import-free so that ``uuvlab.onboard`` can be imported on the
vehicle without pulling in anything else of the platform.
"""

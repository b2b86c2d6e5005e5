"""Closed-loop what-if: re-simulate a recorded mission with other settings (issue 13).

The world comes from the log (its recorded scenario, or one reconstructed from its
own data with a yaw model identified from it); the recorded config is run first
(the baseline, which says how far to trust the rest), then the what-if, both
through the real ``uuvlab.onboard`` controller in the simulator's closed loop.
"""

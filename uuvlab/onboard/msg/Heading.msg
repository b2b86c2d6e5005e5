# A compass heading (or a target heading on /heading/target).
# Degrees, 0 = north, clockwise positive, in [0, 360).
std_msgs/Header header
float64 heading_deg

# Thrusts T1..T4 after heading-priority allocation (header.stamp = its YawControl's).
std_msgs/Header header
float64[4] thrust_n
# Factor applied to surge and sway; saturated whenever anything was scaled.
float64 scale
bool saturated
bool yaw_saturated

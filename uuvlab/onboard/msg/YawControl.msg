# The heading PID's output for one compass reading (header.stamp = that reading).
std_msgs/Header header
# Stamp of the plan whose desired heading was used, in ns (0 = none yet: the target).
int64 plan_stamp_ns
float64 desired_heading_deg
float64 error_deg
float64 yaw_moment_nm
float64 surge_force_n
float64 sway_force_n
float64 p_term
float64 i_term
float64 d_term
# Stamp of the target heading consumed before this compass reading, in ns (0 = none received).
int64 target_stamp_ns

# Simulated runs only: the vehicle's true state.
std_msgs/Header header
float64 x_m
float64 y_m
float64 heading_deg
# Signed distance from the tunnel centreline, + right.
float64 lateral_offset_m
# Distance along the centreline.
float64 station_m
float64 surge_mps
float64 sway_mps
float64 yaw_rate_dps

# The heading planner's output for one sonar frame (uuvlab DESIGN 3.1).
# header.stamp is the sonar frame's stamp (the newest of its four readings).
std_msgs/Header header
# Stamp of the compass reading the plan used, in ns (0 = none).
int64 heading_stamp_ns
# The frame's four readings, probe order bow_right, stern_right, bow_left, stern_left.
int64[4] range_stamps_ns
float64[4] ranges_m
# alpha1 > 0: bow points left of the axis; alpha3 > 0: turn right.
float64 alpha1_deg
float64 alpha2_deg
float64 alpha3_deg
float64 desired_heading_deg
float64 target_heading_deg
# Lateral position of the bow, + right of the tunnel axis.
float64 lateral_offset_m
# OK, ONE_SIDE, NO_WALLS or NO_HEADING
string status
# Stamp of the target heading the plan used, in ns (0 = none received).
int64 target_stamp_ns
# The probes (digits 0-3, probe order above) of the range readings consumed since the
# previous plan, in consumption order; the last one completed this frame.
string range_order

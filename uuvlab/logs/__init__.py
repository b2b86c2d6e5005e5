"""Reading and writing ROS 1 / ROS 2 / MCAP logs (DESIGN 4)."""

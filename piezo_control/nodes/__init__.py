"""ROS 2 nodes: thin shells around the pure-Python core (piezo_sim, piezo_control)."""

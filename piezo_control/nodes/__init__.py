"""ROS 2 nodes: thin shells around the core (piezo_sim, piezo_control)."""

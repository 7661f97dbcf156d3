"""rosbag2 bags (MCAP storage) without rclpy.

cdr: the CDR wire format, its rules once, and the loop's messages packed and parsed by them;
layout: the numbers of a whole topic of one message layout at once, as numpy;
definitions: the message definitions a bag stores; writer: ``BagWriter`` and metadata.yaml;
reader: a bag's messages, and the loop's topics as numpy columns; repair: bags left by a killed
writer; runs: an offline ``Run`` as a bag and back.
"""

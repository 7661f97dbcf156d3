"""A second controller on one stage, as the graph shows it: a second publisher of
voltage_command makes the controller's /diagnostics status ERROR while it lasts."""

from __future__ import annotations


def test_a_second_voltage_command_publisher_is_an_error(ros_env, ros_client):
    from std_msgs.msg import Float64

    from piezo_control.params.interface import VOLTAGE_COMMAND
    from piezo_control.ros.nodes.controller import ControllerNode
    from piezo_control.safety.diagnostics import ERROR

    controller = ControllerNode()
    try:
        assert controller._report().level != ERROR  # waiting for displacement: WARN
        assert controller._report().values["publishers_voltage_command"] == "1"
        second = ros_client.node.create_publisher(Float64, f"/{VOLTAGE_COMMAND}", 1)
        assert ros_client.spin_until(
            lambda: controller.count_publishers(f"/{VOLTAGE_COMMAND}") == 2, 10.0)
        report = controller._report()
        assert report.level == ERROR
        assert report.message == ("2 publishers of voltage_command: a second controller"
                                  " drives the same stage")
        ros_client.node.destroy_publisher(second)
        assert ros_client.spin_until(
            lambda: controller.count_publishers(f"/{VOLTAGE_COMMAND}") == 1, 10.0)
        assert controller._report().level != ERROR
    finally:
        controller.destroy_node()

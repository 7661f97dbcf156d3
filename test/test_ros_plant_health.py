"""A second controller on one stage, as the plant sees it on the graph: a second publisher of
voltage_command makes the plant's /diagnostics status ERROR while it lasts."""

from __future__ import annotations


def test_a_second_voltage_command_publisher_is_an_error(ros_env, ros_client):
    from std_msgs.msg import Float64

    from piezo_control.params.interface import VOLTAGE_COMMAND
    from piezo_control.ros.nodes.plant import PlantNode
    from piezo_control.safety.diagnostics import ERROR

    plant = PlantNode()
    topic = f"/{VOLTAGE_COMMAND}"
    try:
        assert plant._report().values["publishers_voltage_command"] == "0"
        first = ros_client.node.create_publisher(Float64, topic, 1)
        assert ros_client.spin_until(lambda: plant.count_publishers(topic) == 1, 10.0)
        assert plant._report().level != ERROR
        assert plant._report().values["publishers_voltage_command"] == "1"
        second = ros_client.node.create_publisher(Float64, topic, 1)
        assert ros_client.spin_until(lambda: plant.count_publishers(topic) == 2, 10.0)
        report = plant._report()
        assert report.level == ERROR
        assert report.message == ("2 publishers of voltage_command: a second controller"
                                  " drives the same stage")
        ros_client.node.destroy_publisher(second)
        assert ros_client.spin_until(lambda: plant.count_publishers(topic) == 1, 10.0)
        assert plant._report().level != ERROR
        ros_client.node.destroy_publisher(first)
    finally:
        plant.destroy_node()

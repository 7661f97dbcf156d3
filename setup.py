"""ament_python package piezo_control: ROS 2 nodes over a ROS-free core, compiled by numba."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "piezo_control"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    package_data={f"{PACKAGE}.ros": ["fastdds_localhost_udp.xml", "fastdds_hosts.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    python_requires=">=3.10",
    # numba compiles the core (piezo_control.numerics.jit); PyYAML reads parameter files; mcap and
    # rosbags write and read the bags (the recorder, analyze, identify, reproduce); matplotlib draws
    # the figures, scipy filters for identify. The same as package.xml's exec_depends. rclpy and the
    # message packages come from the ROS install (or requirements-ros.txt / the 'ros' extra
    # without one), never as a hard pip dependency: wheels would shadow /opt/ros.
    install_requires=["numpy", "numba", "PyYAML", "mcap", "rosbags", "matplotlib", "scipy"],
    extras_require={
        "ros": ["ros-jazzy-rclpy[fastrtps]", "ros-jazzy-common-interfaces"],
        "test": ["pytest", "pytest-xdist", "hypothesis", "ruff", "colcon-common-extensions"],
    },
    zip_safe=False,  # numba's cache locator reads each source file (numerics/numba_adapter.py)
    maintainer="piezo_control maintainers",
    maintainer_email="piezo_control@example.com",
    description="Simulation and adaptive displacement control of a piezo nanopositioning stage",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant = piezo_control.ros.nodes.plant:main",
            "controller = piezo_control.ros.nodes.controller:main",
            "plant_managed = piezo_control.ros.nodes.plant_managed:main",
            "controller_managed = piezo_control.ros.nodes.controller_managed:main",
            "reference_generator = piezo_control.ros.nodes.reference_generator:main",
            "recorder = piezo_control.ros.nodes.recorder:main",
            "lockstep_loop = piezo_control.ros.nodes.lockstep_loop:main",
            "loop = piezo_control.ros.nodes.loop:main",
            "excitation = piezo_control.ros.nodes.excitation:main",
            "piezo = piezo_control.cli.main:main",
        ],
    },
)

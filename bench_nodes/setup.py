"""ament_python build of bench_nodes (a lab ROS install builds it with `colcon build` in ros_ws)."""

from setuptools import find_packages, setup

package_name = "bench_nodes"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    install_requires=["setuptools", "fosusp_core", "numpy", "PyYAML"],
    package_data={package_name: ["fastdds_profiles.xml"]},
    zip_safe=False,
    maintainer="fosusp maintainers",
    description="fosusp bench graph nodes and hardware backends",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim_rig_node = bench_nodes.sim_rig_node:main",
            "daq_node = bench_nodes.daq_node:main",
            "circuit_model_node = bench_nodes.circuit_model_node:main",
            "actuator_node = bench_nodes.actuator_node:main",
        ]
    },
)

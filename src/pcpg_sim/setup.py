from setuptools import find_packages, setup

package_name = "pcpg_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools", "numpy", "matplotlib", "pcpg_planner"],
    zip_safe=True,
    maintainer="PCPG developers",
    maintainer_email="pcpg@example.com",
    description="Scenario worlds, the simulator node and the pcpg command line.",
    license="BSD-3-Clause",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            "pcpg = pcpg_sim.cli:main",
            "pcpg-sim = pcpg_sim.nodes.sim_node:main",
        ],
    },
)

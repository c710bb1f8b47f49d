from setuptools import find_packages, setup

package_name = "pcpg_planner"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools", "numpy", "casadi", "pyyaml", "threadpoolctl"],
    zip_safe=True,
    maintainer="PCPG developers",
    maintainer_email="pcpg@example.com",
    description="Predictor-corrector potential game planner (core and nodes).",
    license="BSD-3-Clause",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            "pcpg-predictor = pcpg_planner.nodes.predictor_node:main",
            "pcpg-corrector = pcpg_planner.nodes.corrector_node:main",
        ],
    },
)

"""ament_python build of the PCPG message layer."""

from setuptools import find_packages, setup

PACKAGE = "pcpg_msgs_py"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    python_requires=">=3.10",
    install_requires=["setuptools", "numpy", "pyyaml", "rosbags>=0.11", "mcap>=1.1"],
    extras_require={"test": ["pytest", "hypothesis", "mcap-ros2-support"]},
    zip_safe=True,
    maintainer="PCPG maintainers",
    maintainer_email="pcpg@example.com",
    description="PCPG message layer: topics, QoS, conversions, validation, snapshots, bags.",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)

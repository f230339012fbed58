import os  # noqa: F401  (used by data_files globs)
from glob import glob  # noqa: F401

from setuptools import find_packages, setup

package_name = "gso_controller"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="GSO team",
    maintainer_email="gso@example.org",
    description=open("package.xml").read().split("<description>")[1].split("</description>")[0],
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "homeokinetic = gso_controller.controller_node:main",
            "teacher = gso_controller.teacher_nodes:main",
        ],
    },
)

import os  # noqa: F401  (used by data_files globs)
from glob import glob  # noqa: F401

from setuptools import find_packages, setup

package_name = "gso_experiments"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ('share/' + package_name + '/launch', glob('launch/*.launch.yaml')),
        ('share/' + package_name + '/params', glob('params/*.yaml')),
        ('share/' + package_name + '/params/robots', glob('params/robots/*.yaml')),
        ('share/' + package_name + '/params/variants', glob('params/variants/*.yaml')),
    ],
    package_data={package_name: ["models/*.xml"]},
    install_requires=["setuptools"],
    tests_require=["pytest"],
    zip_safe=False,
    maintainer="GSO team",
    maintainer_email="gso@example.org",
    description=open("package.xml").read().split("<description>")[1].split("</description>")[0],
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "experiment = gso_experiments.cli:experiment_main",
            "sweep = gso_experiments.cli:sweep_main",
            "stack = gso_experiments.stack:main",
        ],
    },
)

"""Build of the pac2002_ros ament_python package (the layout of ros2/demos demo_nodes_py).

The version is read from package.xml, the one place it is written. The same setup.py serves
colcon (ament_python) and pip; pip installs get no ament index, so the default tire and the
config files also ship inside the Python package (see pac2002_ros/resources.py).
"""

from glob import glob
import os
from xml.etree import ElementTree

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py

package_name = 'pac2002_ros'
here = os.path.dirname(os.path.abspath(__file__))


def read_version() -> str:
    """Return the <version> of package.xml."""
    root = ElementTree.parse(os.path.join(here, 'package.xml')).getroot()
    return root.findtext('version', '').strip()


def relative_glob(pattern: str) -> list[str]:
    """Return the files matching `pattern` below setup.py, as sorted relative paths."""
    return sorted(os.path.relpath(p, here) for p in glob(os.path.join(here, pattern)))


CONFIG_FILES = relative_glob('config/*.yaml')
TIR_FILES = [*relative_glob(f'{package_name}/data/*.tir'), f'{package_name}/data/TIRES.md']
TEST_REQUIRES = [
    'pytest', 'pytest-timeout', 'hypothesis', 'ruff>=0.17,<0.18', 'scipy', 'matplotlib',
]


class BuildPyWithConfig(build_py):
    """Also copy config/*.yaml into the built package as pac2002_ros/data/config/."""

    def run(self) -> None:
        """Build the package, then add the config copies."""
        super().run()
        target = os.path.join(self.build_lib, package_name, 'data', 'config')
        self.mkpath(target)
        for path in CONFIG_FILES:
            self.copy_file(os.path.join(here, path), target)


setup(
    name=package_name,
    version=read_version(),
    description='PAC2002 Magic Formula tire model and ROS 2 tire-force node',
    license='Apache-2.0',
    python_requires='>=3.10',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    package_data={package_name: ['py.typed', 'data/*.tir', 'data/TIRES.md', 'data/config/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{package_name}']),
        (f'share/{package_name}', ['package.xml']),
        (f'share/{package_name}/config', CONFIG_FILES),
        (f'share/{package_name}/tir', TIR_FILES),
    ],
    install_requires=['numpy'],
    extras_require={
        'fit': ['scipy'],
        'plot': ['matplotlib'],
        # ROS 2 Jazzy from its PyPI wheels; on a ROS install these come from the distribution.
        'ros': [
            'ros-jazzy-rclpy[fastrtps]==7.1.6',
            'ros-jazzy-std-msgs==5.3.6',
            'ros-jazzy-geometry-msgs==5.3.6',
            'ros-jazzy-rosgraph-msgs==2.0.3',
            'ros-jazzy-nav-msgs==5.3.6',
            'ros-jazzy-diagnostic-msgs==5.3.6',
        ],
        # the closed-loop reference vehicle (vehicle_sim, test/vehicle)
        'sim': ['mujoco>=3.2', 'pyyaml'],
        # Compiled (numba) per-step and batch kernels; without it the pure-Python path runs.
        'fast': ['numba>=0.59'],
        'test': TEST_REQUIRES,
        'dev': TEST_REQUIRES,
    },
    cmdclass={'build_py': BuildPyWithConfig},
    zip_safe=False,
    entry_points={
        'console_scripts': [
            'pac2002 = pac2002_ros.cli:main',
            'tire_node = pac2002_ros.node:main',
            'tire_demo = pac2002_ros.demo:main',
            'vehicle_sim = pac2002_ros.vehicle_sim:main',
        ],
    },
)

from glob import glob

from setuptools import find_packages
from setuptools import setup

package_name = 'cpg_gait'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages',
            ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/robots', glob('config/robots/*.yaml')),
        ('share/' + package_name + '/config/controllers', glob('config/controllers/*.yaml')),
        ('share/' + package_name + '/config/urdf', glob('config/urdf/*.urdf')),
        ('share/' + package_name + '/config', glob('config/*.rviz')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    # Only the PyPI-installable dependencies: the ROS ones (rclpy, messages,
    # ament_index_python) come from the system ROS or from requirements-ros.txt.
    install_requires=['setuptools', 'numpy', 'scipy', 'PyYAML', 'matplotlib'],
    zip_safe=True,
    maintainer='cpg_gait developers',
    maintainer_email='dev@cpg-gait.local',
    keywords=['ROS'],
    classifiers=[
        'Intended Audience :: Developers',
        'License :: OSI Approved :: Apache Software License',
        'Programming Language :: Python',
        'Topic :: Software Development',
    ],
    description=(
        'Central pattern generator of coupled Rayleigh oscillators '
        '(Pina Filho & Dutra) publishing hip and knee joint references'
    ),
    license='Apache-2.0',
    # setuptools on Python 3.12 ignores tests_require: declare test deps here.
    extras_require={
        'test': ['pytest', 'hypothesis'],
        # The physical client (cpg_sim walk, walker_sim): never imported by cpg_node.
        'walker': ['mujoco', 'dm-control'],
        # rosbag2 (MCAP) recordings of cpg_sim simulate/walk --bag: pure Python, no rclpy.
        'bag': ['rosbags'],
        # cpg_sim tune: the search of the free walker's settings.
        'tune': ['optuna', 'cmaes'],
    },
    entry_points={
        'console_scripts': [
            'cpg_node = cpg_gait.ros.node:main',
            'cpg_sim = cpg_gait.cli.cpg_sim:main',
            'walker_sim = cpg_gait.ros.walker_sim:main',
            'cpg_demo = cpg_gait.ros.demo:main',
        ],
    },
)

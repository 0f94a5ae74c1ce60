from glob import glob

from setuptools import find_packages, setup

package_name = 'hydraulic_axis'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'bench']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')
         + glob('config/*.urdf') + glob('config/*.json')),
        ('share/' + package_name + '/config/measurements', glob('config/measurements/*')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='hydraulic_axis maintainers',
    maintainer_email='hydraulic-axis@example.com',
    description='Simulated laboratory hydraulic servo axis for ROS 2 (Gregov and Siminiati 2010)',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'plant_node = hydraulic_axis.plant_node:main',
            'valve_command_node = hydraulic_axis.valve_command_node:main',
            'recorder_node = hydraulic_axis.recorder_node:main',
            'plant_with_recorder = hydraulic_axis.composed:console',
            'position_controller_node = hydraulic_axis.position_controller_node:main',
            'hydraulic-axis = hydraulic_axis.cli:console',
        ],
    },
)

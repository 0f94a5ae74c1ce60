# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
from glob import glob
import logging
import os
import shutil
import subprocess
import sys

from setuptools import Command, find_packages, setup
from setuptools.command.develop import develop
from setuptools.command.install import install

package_name = 'hydraulic_axis'
HERE = os.path.dirname(os.path.abspath(__file__))


def compile_kernels(site, announce):
    """Fill numba's cache for the copy of the package under ``site`` (a fresh process).

    colcon installs a fresh copy of the files; numba's cache is per copy, so without this the
    first start of the plant after every build compiled its kernels (~40 s). See
    hydraulic_axis/model/warm.py. A build where that fails (numba missing) still succeeds:
    the first start compiles instead, and says so.
    """
    if os.environ.get('HYDRAULIC_AXIS_NO_PRECOMPILE'):
        return
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([site, *filter(None, [env.get('PYTHONPATH')])])
    announce(f'compiling the model kernels for {site} (numba cache; ~40 s where it has none)',
             logging.INFO)
    result = subprocess.run([sys.executable, '-m', 'hydraulic_axis.model.warm'], env=env,
                            cwd=site, capture_output=True, text=True)
    text = (result.stdout + result.stderr).strip()
    if result.returncode:
        announce(f'warning: the model kernels were not compiled ({text.splitlines()[-1:]}); '
                 'the first start of the plant compiles them', logging.WARNING)
    else:
        announce(text, logging.INFO)


class install_kernels(Command):
    """``install`` sub-command: compile the kernels of the installed files."""

    description = "fill numba's cache for the installed package"
    user_options = []

    def initialize_options(self):
        self.install_dir = None
        self.outputs = []

    def finalize_options(self):
        self.set_undefined_options('install_lib', ('install_dir', 'install_dir'))

    def run(self):
        cache = os.path.join(self.install_dir, package_name, 'model', '__pycache__')
        # numba's entries of the source tree, if any, are valid for the installed copy when
        # the files are the same (numba checks their content hash): loaded, not compiled
        source = os.path.join(HERE, package_name, 'model', '__pycache__')
        if os.path.isdir(source) and os.path.realpath(source) != os.path.realpath(cache):
            os.makedirs(cache, exist_ok=True)
            for name in os.listdir(source):
                if name.endswith(('.nbi', '.nbc')):
                    shutil.copy2(os.path.join(source, name), os.path.join(cache, name))
        compile_kernels(self.install_dir, self.announce)
        if os.path.isdir(cache):   # recorded (install --record), so that an uninstall removes them
            self.outputs = [os.path.join(cache, name) for name in sorted(os.listdir(cache))
                            if name.endswith(('.nbi', '.nbc'))]

    def get_outputs(self):
        return self.outputs


class install_with_kernels(install):
    sub_commands = install.sub_commands + [('install_kernels', None)]


class develop_with_kernels(develop):
    """``develop`` (colcon build --symlink-install): compile the kernels of the linked files."""

    def run(self):
        super().run()
        if not getattr(self, 'uninstall', False):
            compile_kernels(HERE, self.announce)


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
    cmdclass={'install': install_with_kernels, 'install_kernels': install_kernels,
              'develop': develop_with_kernels},
    zip_safe=True,
    maintainer='hydraulic_axis maintainers',
    maintainer_email='hydraulic-axis@example.com',
    description='Simulated laboratory hydraulic servo axis for ROS 2 (Gregov and Siminiati 2010)',
    license='Apache-2.0',
    # colcon's pytest step runs when the package has a pytest test dependency: extras_require's
    # 'test' (setuptools >= 72 dropped tests_require, so colcon saw none and ran no test)
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            # hydraulic_axis.ros.startup: SIGINT / SIGTERM honoured and a word said from the start
            'plant_node = hydraulic_axis.ros.startup:plant_node',
            'valve_command_node = hydraulic_axis.ros.startup:valve_command_node',
            'recorder_node = hydraulic_axis.ros.startup:recorder_node',
            'plant_with_recorder = hydraulic_axis.ros.startup:plant_with_recorder',
            'position_controller_node = hydraulic_axis.ros.startup:position_controller_node',
            'hydraulic-axis = hydraulic_axis.commands.dispatch:console',
        ],
    },
)

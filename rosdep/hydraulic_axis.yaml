# rosdep rules for the keys of hydraulic_axis/package.xml that the public rosdistro database
# (rosdep/base.yaml, rosdep/python.yaml) does not have, in python.yaml's format: each as a pull
# request to ros/rosdistro would add it (keys sorted, Debian and Ubuntu given, pip keys named
# python3-PACKAGENAME-pip). Used by adding one line to a rosdep sources list, before
# `rosdep update` (README.md, "Installing in a ROS 2 workspace"):
#   yaml file:///ABSOLUTE/PATH/TO/src/hydraulic_axis/rosdep/hydraulic_axis.yaml
# pip keys install with pip (rosdep -> sudo pip install -U NAME); on Ubuntu 24.04 pip refuses
# the system Python without PIP_BREAK_SYSTEM_PACKAGES=1 (PEP 668). doc/release.md says why a
# package with pip keys cannot be released by bloom and what would change that.
python3-cloudpickle-pip:
  debian:
    pip:
      packages: [cloudpickle]
  ubuntu:
    pip:
      packages: [cloudpickle]
python3-dask-pip:
  debian:
    pip:
      packages: [dask]
  ubuntu:
    pip:
      packages: [dask]
python3-distributed-pip:
  debian:
    pip:
      packages: [distributed]
  ubuntu:
    pip:
      packages: [distributed]
python3-lz4-pip:
  debian:
    pip:
      packages: [lz4]
  ubuntu:
    pip:
      packages: [lz4]
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-pyarrow-pip:
  debian:
    pip:
      packages: [pyarrow]
  ubuntu:
    pip:
      packages: [pyarrow]
python3-zstandard-pip:
  debian:
    pip:
      packages: [zstandard]
  ubuntu:
    pip:
      packages: [zstandard]

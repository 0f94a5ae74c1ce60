# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Topic-level tests against the simulated axis: real processes over real DDS in a private domain.

``observer`` (:class:`Observer`, a node that collects topics and calls services; helpers for
the plant's messages), the executables as child processes (:mod:`hydraulic_axis.ros.processes`:
``isolated_domain``, ``NodeProcess``, ``executable``), ``traffic`` (a deterministic load
publisher, ``python -m hydraulic_axis.testing.traffic``). Import from here::

    from hydraulic_axis.testing import isolated_domain, Observer, start_plant
"""

from hydraulic_axis.ros.processes import executable, isolated_domain, NodeProcess
from hydraulic_axis.testing.observer import (gauge_pressure, Observer, plant_topics, Received,
                                             stamp_ns, start_plant, wait_for)

__all__ = ['NodeProcess', 'Observer', 'Received', 'executable', 'gauge_pressure',
           'isolated_domain', 'plant_topics', 'stamp_ns', 'start_plant', 'wait_for']

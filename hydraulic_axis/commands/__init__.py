# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The ``hydraulic-axis`` command: ``dispatch`` (the subcommands, exit statuses, crash logs) and
one module per verb (``run``, ``servo``, ``simulate``, ``compare``, ``fit``, ``sweep``,
``info``, ``reindex``, ``replay``); a verb parses its arguments and calls the libraries."""

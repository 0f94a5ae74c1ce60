# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The bag library's error type."""

from hydraulic_axis.errors import UserError


class BagError(UserError):
    """A bag cannot be written or read; the message names the path and what went wrong.

    ``errno`` is set (e.g. ``errno.ENOSPC``) when the cause was an operating-system error while
    writing, else None.
    """

    errno = None

# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""argparse types shared by the commands: a bad value is one line that names the option."""

import argparse
import math


def float_in(noun, accept, expected):
    """An argparse type: a finite float for which ``accept(value)`` holds.

    The errors say ``expected <noun>`` (not a number) or ``expected <expected>`` (out of range),
    with the text given; argparse prefixes the option's name.
    """
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected {noun}, got {text!r}') from None
        if not (math.isfinite(value) and accept(value)):
            raise argparse.ArgumentTypeError(f'expected {expected}, got {text!r}')
        return value
    return parse

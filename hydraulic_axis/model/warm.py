# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Compile the model's kernels ahead of use, so that numba's on-disk cache is warm.

Every compiled function of the model is ``njit(cache=True)``; numba compiles it on its first
call in a process whose cache has no entry for it, ~35-40 s for the plant's step on the 2-core
test machine, and loads it from the cache in ~0.3 s otherwise. Where numba keeps the cache and
when an entry is valid (numba 0.68, ``numba.core.caching``):

- ``NUMBA_CACHE_DIR`` set: under that directory, in a subdirectory named after the source
  file's directory (its absolute path hashed), so one cache directory serves every copy;
- otherwise ``__pycache__`` beside the source file when that directory is writable, else the
  user-wide cache (``~/.cache/numba``), again per source directory;
- an entry is used when the source file's content hash (numba 0.68; older releases: its
  modification time and size), the function's bytecode, the Python version and the CPU (name
  and features) match.

So the cache belongs to the installed copy of the files: ``colcon build`` installs a fresh
copy, whose first start would compile. ``setup.py`` therefore runs :func:`compile_kernels`
(``python -m hydraulic_axis.model.warm``) against the installed files at the end of ``install``
and ``develop`` (what colcon runs, without and with ``--symlink-install``), and a node's first
start after the build loads the kernels like any later one. :func:`compile_kernels` is also
what a node calls before it announces itself ready: afterwards no kernel is compiled or loaded
in its step loop.
"""

import sys
import time

from hydraulic_axis.errors import EXIT_USAGE

#: the entry points each user needs: the plant nodes step one sample at a time, ``simulate``
#: (hydraulic-axis run / compare / fit) runs the compiled offline loop
KINDS = ('plant', 'simulate')


def compile_kernels(kinds=KINDS):
    """Compile or load every kernel entry point ``kinds`` need; seconds taken per kind."""
    from hydraulic_axis.model import Params
    from hydraulic_axis.model.plant import Plant, simulate

    params = Params()
    taken = {}
    for kind in kinds:
        t0 = time.monotonic()
        if kind == 'plant':
            plant = Plant(params)
            for u in (0.0, 1.0, -1.0):   # the same code for every value; a few steps in
                plant.step(u)
            plant.sample()
            plant.reset()
        elif kind == 'simulate':
            simulate(params, lambda t: 1.0 if t > 0.005 else 0.0, 0.01)
        else:
            raise ValueError(f'kind: expected one of {", ".join(KINDS)}, got {kind!r}')
        taken[kind] = time.monotonic() - t0
    return taken


def fill_friction_cache():
    """The presets' fitted friction weightings into their disk cache (model/zielke.py), so that
    no plant start imports scipy for them; a preset that cannot be read is passed over."""
    from hydraulic_axis.model import list_presets, load_preset

    try:
        names = list_presets()
    except Exception:  # noqa: B902 - the build goes on; a plant start fits what is missing
        return
    for name in names:
        try:
            load_preset(name).to_array()
        except Exception:  # noqa: B902 - as above
            continue


def dispatchers():
    """The model's compiled functions (numba dispatchers) in the modules loaded so far."""
    out = []
    for name in ('hydraulic_axis.model.kernel', 'hydraulic_axis.model.valve'):
        module = sys.modules.get(name)
        if module is None:
            continue
        out += [f for f in vars(module).values() if hasattr(f, 'overloads')
                and hasattr(f, 'py_func')]
    return out


def loaded_overloads() -> int:
    """How many compiled versions of the model's functions this process holds so far.

    Every compilation and every load from numba's cache adds one; the plant compares the
    count at "plant ready" with the count at its end (``jit_after_ready`` in its statistics).
    """
    return sum(len(f.overloads) for f in dispatchers())


def main(argv=None):
    """``python -m hydraulic_axis.model.warm [KIND ...]``: fill numba's cache; status 0."""
    kinds = tuple(argv if argv is not None else sys.argv[1:]) or KINDS
    from hydraulic_axis.model.jit import without_blas

    without_blas()
    t0 = time.monotonic()
    try:
        taken = compile_kernels(kinds)
    except ValueError as exc:
        print(f'hydraulic_axis.model.warm: {exc}', file=sys.stderr)
        return EXIT_USAGE
    fill_friction_cache()
    where = dispatchers()[0].stats.cache_path if dispatchers() else '?'
    print(f"hydraulic_axis: model kernels ready in numba's cache {where} ("
          + ', '.join(f'{k} {v:.1f} s' for k, v in taken.items())
          + f'; {time.monotonic() - t0:.1f} s)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())

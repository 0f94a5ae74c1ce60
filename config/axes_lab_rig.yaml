# Two axes of the laboratory rig (config/lab_rig.yaml) on the rig's one power unit: its fixed
# pump (15.77 l/min), 210 bar relief valve and supply volume. Each axis has its own valve, lines,
# cylinder and load. Axis 1 extends from 0.5 s; axis 2 from 1.0 s, while axis 1 is still moving:
# from then on they share the pump's flow, the supply pressure sags and both move slower than
# either would alone.
#
#   hydraulic-axis simulate --axes config/axes_lab_rig.yaml
#
# Keys: supply (the power unit: the supply.* and fluid.* of a preset or params file, with
# optional `set`; default the first axis's), axes (a list of name, preset or params, set,
# program with the fields of the valve node's program: start_delay, on_time, pause,
# repetitions, amplitude, direction, ramp_time). params files are relative to this file.
supply:
  preset: lab_rig
axes:
  - name: axis_1
    preset: lab_rig
    program: {start_delay: 0.5, on_time: 3.0, repetitions: 1}
  - name: axis_2
    preset: lab_rig
    program: {start_delay: 1.0, on_time: 3.0, repetitions: 1}
